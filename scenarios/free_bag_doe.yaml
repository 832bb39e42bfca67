# 2³ full factorial of the study's three bag factors (docs/study.md §4) on the free (unobstructed)
# deployment: `oopdrake doe scenarios/free_bag_doe.yaml --out results/free_bag_doe`.
# Used by the tests and as an example of a design file (oopdrake/doe/design.py, batch.py).
design: full_factorial
seed: 2013                      # randomised run order (recorded in runs.csv as run_order)
factors:
  A: {field: airbag.mass_flow_scale, low: 1.4, high: 9.0, name: mass flow rate scale}
  B: {field: airbag.strap_length_m, low: 0.14, high: 0.50, name: strap length, unit: m}
  C: {field: airbag.fabric_permeability, low: 0.0, high: 0.01, name: fabric permeability}
# Relative paths: the current directory first, then this file's folder.
configurations: [free_deployment.yaml]
# Scenario overrides applied to every run before the factor levels (batch only). 30 ms covers
# the fill (full at ~20 ms for the nominal bag) and keeps each run to a fraction of a second.
overrides: ["duration_s=0.03"]
