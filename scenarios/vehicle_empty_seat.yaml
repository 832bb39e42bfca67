# The study's bag deploying in the vehicle with nobody in the seat (docs/study.md §3: in the
# vehicle the bag deployed fully in 20–35 ms). Same interior and seat-back module as the three
# TWG configurations; the panels unfold to their straps or onto the interior's trim. It is the
# deployment half of the optimisation goal in scenarios/rsm_doe.yaml: an out-of-position
# occupant blocks the bag at once, so whether a bag design is in place in time to restrain
# is judged here, in the seat it would restrain an occupant from.
duration_s: 0.06
plant: {time_step: 5.0e-5}
directives:
- add_directives: {file: package://oopdrake/directives/vehicle_interior.dmd.yaml}
airbag:
  mass_flow_scale: 5.2          # factor A, nominal
  strap_length_m: 0.18          # factor B, nominal
  fabric_permeability: 0.005    # factor C, nominal
  mount_frame: vehicle::bag_mount
