"""The bag's load on each body region of the occupant (oopdrake.bag.occupant_load)."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce

from oopdrake.bag.panel_contacts import Patches
from oopdrake.occupant.dummies.regions import REGIONS
from oopdrake.scenario import load_scenario
from oopdrake.simulate import build_diagram


def _push(body, force_W: np.ndarray, torque_W: np.ndarray) -> ExternallyAppliedSpatialForce:
    out = ExternallyAppliedSpatialForce()
    out.body_index = body.index()
    out.p_BoBq_B = np.zeros(3)
    out.F_Bq_W = SpatialForce(torque_W, force_W)
    return out


def test_the_lobes_push_counts_in_the_region_of_the_body_it_pushes():
    """The side-wall lobes push the occupant's bodies directly (not through contact): each
    push counts, along the deployment axis, in its body's region; a push on a body that is
    not the occupant's (the seat, the world) and the part across the axis count nowhere."""
    built = build_diagram(load_scenario("scenarios/twg_3_3_3_6_sid2s.yaml"))
    plant, instance = built.plant, built.occupant.instance
    sensor = built.diagram.GetSubsystemByName("bag_load_on_occupant")
    context = sensor.CreateDefaultContext()
    axis = built.airbag.axis_W
    across = np.cross(axis, [0.0, 0.0, 1.0])
    across /= np.linalg.norm(across)
    rib = plant.GetBodyByName("rib_upper", instance)
    abdomen = next(plant.get_body(i) for i in plant.GetBodyIndices(instance)
                   if plant.get_body(i).name().startswith("abdomen"))
    pushes = [_push(rib, 120.0 * axis + 30.0 * across, np.array([1.0, 2.0, 3.0])),
              _push(rib, 15.0 * axis, np.zeros(3)),
              _push(abdomen, 40.0 * axis, np.zeros(3)),
              _push(plant.world_body(), 500.0 * axis, np.zeros(3))]
    sensor.GetInputPort("panel_contacts").FixValue(context, Patches())
    sensor.GetInputPort("lobe_forces").FixValue(context, pushes)
    loads = sensor.GetOutputPort("loads_n").Eval(context)
    expected = np.zeros(len(REGIONS))
    expected[REGIONS.index("thorax")] = 135.0
    expected[REGIONS.index("abdomen")] = 40.0
    assert loads == pytest.approx(expected, abs=1e-9)
