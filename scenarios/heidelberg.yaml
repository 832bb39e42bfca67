# Heidelberg stationary test (docs/study.md §1, §5, §7): a seated 50th-percentile male on a
# frictionless rigid seat, arms raised, the bag deploying from the wall at his left into the
# thorax. Gap between chest and wall = −occupant.pose.xyz_m[1] (2 cm here); the sweep in
# scenarios/heidelberg.py moves the occupant away in 2 cm steps.
dummy: human_50m
duration_s: 0.08
plant: {time_step: 5.0e-5}
directives:
- add_model: {name: fixture, file: package://oopdrake/sdf/heidelberg_fixture.sdf}
- add_weld: {parent: world, child: fixture::seat}
occupant:
  # H-point 0.521 m above the floor: the pelvis flesh (0.071 m below the H-point) rests on
  # the 0.45 m seat.
  pose: {xyz_m: [0.0, -0.02, 0.521], rpy_deg: [0, 0, 0]}
  joint_positions_deg:
    # Arms raised above the head, tilted inwards so the shoulders stay clear of the wall.
    shoulder_flex_joint_l: -170
    shoulder_flex_joint_r: -170
    shoulder_abd_joint_l: -15
    shoulder_abd_joint_r: 15
  struck_side: left
airbag:
  mass_flow_scale: 5.2
  strap_length_m: 0.18
  fabric_permeability: 0.005
  # Fires after 20 ms of settling on the seat.
  fire_time_s: 0.02
  mount_frame: fixture::bag_mount
