# The study (docs/study.md §1, §4, §5): a single-replicate 2³ full factorial over the three bag
# factors for each of the three TWG out-of-position configurations (24 runs), as the study
# built with MADYMO and Design-Expert. Main job:
#   oopdrake doe scenarios/paper_doe.yaml --out results/paper
design: full_factorial          # 2^k; centre points optional
seed: 2013                      # randomised run order, recorded in runs.csv
factors:
  A: {field: airbag.mass_flow_scale,     low: 1.4,  high: 9.0,  name: mass flow rate scale}
  B: {field: airbag.strap_length_m,      low: 0.14, high: 0.50, name: strap length, unit: m}
  C: {field: airbag.fabric_permeability, low: 0.0,  high: 0.01, name: fabric permeability}
configurations: [scenarios/twg_3_3_3_2_hiii3yo.yaml, scenarios/twg_3_3_3_5_hiii6yo.yaml, scenarios/twg_3_3_3_6_sid2s.yaml]
