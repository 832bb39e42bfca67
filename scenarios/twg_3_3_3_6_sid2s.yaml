# TWG 3.3.3.6 (docs/study.md §5): SID-IIs small female, inboard facing with her back to the door,
# pelvis against the door trim, the arm on the bag side stretched out of the bag's path, first
# thoracic rib level with the top edge of the bag module. The bag (seat-back outboard bolster,
# deploying forward) strikes her right side. She settles for 0.1 s before the inflator fires.
dummy: sid2s
duration_s: 0.2
plant: {time_step: 5.0e-5}
directives:
- add_directives: {file: package://oopdrake/directives/vehicle_interior.dmd.yaml}
# An 8 cm positioning spacer on the cushion raises her until her first thoracic rib is level
# with the module's top edge (z 0.78): the bare cushion puts it 8 cm low.
- add_model: {name: spacer, file: package://oopdrake/sdf/positioning_spacer.sdf}
- add_weld:
    parent: vehicle::seat
    child: spacer::spacer
    X_PC: {translation: [0.21, 0.11, 0.30]}
occupant:
  # Facing −y (inboard): yaw −90°. H-point 0.433 m above the floor (pelvis flesh on the
  # spacer, top 0.38 m), pelvis 5 mm from the door trim (y = 0.36), right ribs 7 cm from the
  # seat back; upper rib centre at z 0.787.
  pose: {xyz_m: [0.21, 0.268, 0.433], rpy_deg: [0, 0, -90]}
  joint_positions_deg:
    # Right arm (bag side) stretched forward, above the module, out of the bag's path. The
    # limb joints hold the posture they are set in (oopdrake.occupant.dummies.posture_held).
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
