# Free (unobstructed) deployment of the study's bag on a rigid wall (docs/study.md §3).
# Calibration targets: full (95 % of 3.44 L) at 20 ± 2 ms, peak pressure 168 ± 10 kPa absolute.
duration_s: 0.06
plant: {time_step: 5.0e-5}
directives:
- add_directives:
    file: package://oopdrake/directives/free_deployment.dmd.yaml
airbag:
  mass_flow_scale: 5.2          # factor A, nominal
  strap_length_m: 0.18          # factor B, nominal
  fabric_permeability: 0.005    # factor C, nominal
  mount_frame: wall::bag_mount
