# The study's future work (docs/study.md §8): the response surfaces of its three bag factors for
# each of the three TWG out-of-position configurations, on a face-centred central composite
# design. Its cube is the study's 2³ (scenarios/paper_doe.yaml): run into the same folder and
# the 24 finished corner runs are reused, only the 6 axial points and the centre point of each
# configuration (21 runs) are new:
#   oopdrake doe scenarios/rsm_doe.yaml --out results/paper
# The report then fits, per response, the model its fit summary suggests (linear, 2FI or
# quadratic, smallest PRESS) and prints the quadratic equations with their squares.
# The optimised bag (the goals below) with its confirmation runs:
#   oopdrake optimize scenarios/rsm_doe.yaml --out results/paper
design: face_centered_ccd       # the 2^k cube + 2k axial points on the faces + 1 centre point
seed: 2013
factors:
  A: {field: airbag.mass_flow_scale,     low: 1.4,  high: 9.0,  name: mass flow rate scale}
  B: {field: airbag.strap_length_m,      low: 0.14, high: 0.50, name: strap length, unit: m}
  C: {field: airbag.fabric_permeability, low: 0.0,  high: 0.01, name: fabric permeability}
configurations: [scenarios/twg_3_3_3_2_hiii3yo.yaml, scenarios/twg_3_3_3_5_hiii6yo.yaml, scenarios/twg_3_3_3_6_sid2s.yaml]
# The study's question turned round: the bag that hurts the worst-off occupant least (the
# largest %IARV of the three configurations), while it still deploys within the study's
# 20-35 ms in every configuration (a bag in place in time to restrain: the weakest inflator
# alone is not an answer). Known gap: bag_time_to_deployed_s is the time to 95 % of the run's
# own largest volume, which a weak bag that never unfolds meets early, so this goal still
# finds the weakest inflator (README, "oopdrake optimize"); a measure of the bag in place by
# 35 ms is the missing metric.
goals:
  - {response: max_iarv_pct, goal: minimize, over: worst}
  - {response: bag_time_to_deployed_s, goal: in_range, low: 0.020, high: 0.035, over: each}
