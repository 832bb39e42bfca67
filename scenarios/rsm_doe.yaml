# The study's future work (docs/study.md §8): the response surfaces of its three bag factors for
# each of the three TWG out-of-position configurations, on a face-centred central composite
# design. Its cube is the study's 2³ (scenarios/paper_doe.yaml): run into the same folder and
# the 24 finished corner runs are reused, only the 6 axial points and the centre point of each
# TWG configuration (21 runs) and the 15 short empty-seat runs are new:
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
configurations: [scenarios/twg_3_3_3_2_hiii3yo.yaml, scenarios/twg_3_3_3_5_hiii6yo.yaml, scenarios/twg_3_3_3_6_sid2s.yaml, scenarios/vehicle_empty_seat.yaml]
# The study's question turned round: the bag that hurts the worst-off occupant least (the
# largest %IARV of the three TWG configurations, fitted on its natural log: it spans a factor
# of ten over the design and cannot be negative), while it still deploys in the vehicle in
# time to restrain: with nobody in the seat (scenarios/vehicle_empty_seat.yaml) its volume
# 35 ms after firing, the study's latest full deployment in the vehicle (docs/study.md §3), is
# at least 95 % of its full volume (fully desirable from 0.95, not at all below 0.90). The
# deployment is judged in the empty seat because an out-of-position occupant blocks the bag at
# once: there every panel is "in place" on the occupant, and the weakest inflator, which in
# the empty seat is still part-way out at 35 ms, would pass.
goals:
  - {response: max_iarv_pct, goal: minimize, over: worst, transform: ln,
     configurations: [twg_3_3_3_2_hiii3yo, twg_3_3_3_5_hiii6yo, twg_3_3_3_6_sid2s]}
  - {response: bag_volume_fraction_35ms, goal: maximize, low: 0.90, high: 0.95, over: each,
     configurations: [vehicle_empty_seat]}
