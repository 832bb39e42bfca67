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
# largest %IARV of the three configurations), while it is still in place in time to restrain
# in every configuration: 95 % of its face panels out to their straps or on the occupant
# 35 ms after firing (the study's latest full deployment in the vehicle, docs/study.md §3;
# bag_in_place_fraction_35ms, fully desirable from 0.95, not at all below 0.90). A weak
# inflator that leaves the bag part-way out is therefore not an answer; the volume-based
# bag_time_to_deployed_s could not say so (a stalled bag reaches 95 % of its own largest
# volume early).
goals:
  - {response: max_iarv_pct, goal: minimize, over: worst}
  - {response: bag_in_place_fraction_35ms, goal: maximize, low: 0.90, high: 0.95, over: each}
