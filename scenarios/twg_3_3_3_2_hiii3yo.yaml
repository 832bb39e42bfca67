# TWG 3.3.3.2 (docs/study.md §5): Hybrid III 3-year-old, rearward facing, kneeling on the seat
# cushion, sternum at the leading edge of the seat back and against it, head between the seat
# back and the side trim. The bag (seat-back outboard bolster, deploying forward) strikes the
# front of the torso. The child settles for 0.1 s before the inflator fires.
dummy: hiii_3yo
duration_s: 0.2
plant: {time_step: 5.0e-5}
directives:
- add_directives: {file: package://oopdrake/directives/vehicle_interior.dmd.yaml}
occupant:
  # Facing −x (yaw 180°), 2 cm inboard of the bag centre (the right arm clears the door trim),
  # kneeling upright on the cushion (thighs down, lower legs along it), face 3 mm and sternum
  # 3.5 cm from the seat back (the head juts 3 cm ahead of the chest). The sternum spans
  # z 0.68 … 0.80 and the module z 0.62 … 0.78: the bag strikes the chest.
  pose: {xyz_m: [0.104, 0.20, 0.527], rpy_deg: [0, 0, 180]}
  joint_positions_deg:
    hip_flex_joint_l: 88
    hip_flex_joint_r: 88
    # Arms down at the sides, forearms down, clear of the seat back.
    elbow_joint_l: -74
    elbow_joint_r: -74
  struck_side: front
airbag:
  mass_flow_scale: 5.2
  strap_length_m: 0.18
  fabric_permeability: 0.005
  fire_time_s: 0.1
  mount_frame: vehicle::bag_mount
