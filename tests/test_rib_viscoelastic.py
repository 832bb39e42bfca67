"""The viscoelastic (Maxwell) arm of the HIII children's rib cage against its analytic law."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from oopdrake.occupant.dummies import add_dummy, get

X0_M = 0.02


def _held_sternum(name: str):
    """The dummy without gravity, every joint locked except the damping node's; the sternum
    is then driven by hand (set, held)."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=5e-5), builder)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    instance = add_dummy(plant, Parser(plant), name)
    plant.Finalize()
    simulator = Simulator(builder.Build())
    context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    (node_name,) = get(name).damping_joints
    node = plant.GetJointByName(node_name, instance)
    for index in plant.GetJointIndices(instance):
        joint = plant.get_joint(index)
        if joint.num_velocities() > 0 and joint.index() != node.index():
            joint.Lock(context)
    simulator.Initialize()
    return simulator, context, plant.GetJointByName("sternum_joint", instance), node


def _set_held(joint, context, x_m: float) -> None:
    joint.Unlock(context)
    joint.set_translation(context, x_m)
    joint.set_translation_rate(context, 0.0)
    joint.Lock(context)


@pytest.mark.parametrize("name", ["hiii_3yo", "hiii_6yo"])
def test_held_sternum_relaxes_with_the_maxwell_law(name):
    """A sternum pushed in by x0 and held there: the dashpot lets the node creep after it,
    y(t) = x0 (1 - exp(-t/τ)), so the arm's force k1 (x0 - y) relaxes as exp(-t/τ)."""
    spec = get(name)
    tau = spec.rib_viscoelastic_relaxation_s
    assert spec.rib_viscoelastic_stiffness_n_per_m > 0.0 and tau >= 20 * 5e-5
    simulator, context, sternum, node = _held_sternum(name)
    _set_held(sternum, context, X0_M)
    for t in (0.5 * tau, tau, 2.0 * tau, 4.0 * tau):
        simulator.AdvanceTo(t)
        stretch = X0_M - node.get_translation(context)
        assert stretch == pytest.approx(X0_M * np.exp(-t / tau), rel=0.02, abs=0.002 * X0_M), t
    assert sternum.get_translation(context) == pytest.approx(X0_M)


def test_ramp_response_is_the_standard_linear_solid_one():
    """Rate dependence: driven along a ramp x = v t to x0, the arm's stretch at the end
    T = x0 / v is v τ (1 - exp(-T/τ)). Fast (T = τ/4) the sternum meets 88 % of the arm's
    stiffness; slow (T = 100 τ) the dashpot gives way and the arm carries 1 %."""
    tau = get("hiii_3yo").rib_viscoelastic_relaxation_s
    for duration in (0.25 * tau, 100.0 * tau):
        simulator, context, sternum, node = _held_sternum("hiii_3yo")
        speed = X0_M / duration
        for t in np.linspace(0.0, duration, 401)[1:]:
            _set_held(sternum, context, speed * t)
            simulator.AdvanceTo(t)
        fraction = (X0_M - node.get_translation(context)) / X0_M
        expected = tau / duration * (1.0 - np.exp(-duration / tau))
        assert fraction == pytest.approx(expected, rel=0.03, abs=0.002), duration
