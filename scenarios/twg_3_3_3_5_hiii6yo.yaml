# TWG 3.3.3.5 (docs/study.md §5): Hybrid III 6-year-old, forward facing on a booster cushion,
# pelvis and thorax at the leading edge of the seat back, left arm resting against the side
# (door) panel, torso in the bag's path: the bag (seat-back outboard bolster, deploying
# forward) strikes the child's back and left flank. The child settles for 0.1 s before the
# inflator fires.
dummy: hiii_6yo
duration_s: 0.2
plant: {time_step: 5.0e-5}
directives:
- add_directives: {file: package://oopdrake/directives/vehicle_interior.dmd.yaml}
- add_model: {name: booster, file: package://oopdrake/sdf/booster_cushion.sdf}
- add_weld:
    parent: vehicle::seat
    child: booster::booster
    X_PC: {translation: [0.175, 0.18, 0.30]}
occupant:
  # Facing +x, on the booster (top 0.40 m), back 5 mm from the seat back, centred 5 cm inboard
  # of the bag centre so the left arm (shoulder 0.145 m from the centreline) hangs 1 cm from
  # the door trim, in the bag's path.
  pose: {xyz_m: [0.075, 0.17, 0.447], rpy_deg: [0, 0, 0]}
  joint_positions_deg:
    # Knees bent 80°: the thighs lie on the booster, the lower legs hang against the front of
    # the seat cushion (a child's legs on a booster).
    knee_joint_l: -80
    knee_joint_r: -80
  struck_side: front
airbag:
  mass_flow_scale: 5.2
  strap_length_m: 0.18
  fabric_permeability: 0.005
  fire_time_s: 0.1
  mount_frame: vehicle::bag_mount
