# TWG 3.3.3.6 (STUDY.md §5): SID-IIs small female, inboard facing with her back to the door,
# pelvis against the door trim, the arm on the bag side stretched out of the bag's path, first
# thoracic rib level with the top edge of the bag module. The bag (seat-back outboard bolster,
# deploying forward) strikes her right side. She settles for 0.1 s before the inflator fires.
dummy: sid2s
duration_s: 0.2
time_step_s: 5.0e-5
directives:
- add_directives: {file: package://oopdrake/directives/vehicle_interior.dmd.yaml}
occupant:
  # Facing −y (inboard): yaw −90°. H-point 0.35 m above the floor (pelvis flesh on the 0.30 m
  # cushion), pelvis 5 mm from the door trim (y = 0.36), right ribs 7 cm from the seat back.
  pose: {xyz_m: [0.21, 0.268, 0.353], rpy_deg: [0, 0, -90]}
  joint_positions_deg:
    # Right arm (bag side) stretched forward, above the module, out of the bag's path.
    shoulder_flex_joint_r: -90
    # Legs stretched along the cushion (she sits sideways on it).
    knee_joint_l: -85
    knee_joint_r: -85
  struck_side: right
airbag:
  mass_flow_scale: 5.2
  strap_length_m: 0.18
  fabric_permeability: 0.005
  fire_time_s: 0.1
  mount_frame: vehicle::bag_mount
