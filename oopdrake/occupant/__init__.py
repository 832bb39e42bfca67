"""The occupant: the dummy models, their placement in the plant, their sensors and end stops,
and the injury criteria from their channels.

* :mod:`~oopdrake.occupant.dummies`: the registry of dummy models (tables → SDF) and their
  Part 572 qualification;
* :mod:`~oopdrake.occupant.placement`: parse a dummy into the plant at the scenario's pose
  (before Finalize), then add its end stops and sensors (after);
* :mod:`~oopdrake.occupant.sensors`, :mod:`~oopdrake.occupant.joint_stops`: those systems;
* :mod:`~oopdrake.occupant.criteria`: the logged channels and the injury criteria of a run.
"""
