"""Elastic end stops of the neck and the thorax's deflection channels: inside the range nothing,
past it a spring that only pushes back."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    ExternallyAppliedSpatialForce,
    MultibodyPlantConfig,
)
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource

from oopdrake.occupant import dummies
from oopdrake.occupant.dummies.tables import TABLES
from oopdrake.occupant.joint_stops import add_joint_end_stops, end_stop_torques_nm
from oopdrake.occupant.sensors import add_dummy_sensors

NAME = "hiii_6yo"


def _welded_dummy(name: str, step_s: float):
    """A dummy with its pelvis welded to the world, no gravity, its end stops wired (the
    diagram not yet built): builder, plant, model instance, spec."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=step_s, discrete_contact_approximation="similar"),
        builder)
    instance = dummies.add_dummy(plant, Parser(plant), name)
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("pelvis", instance))
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    plant.Finalize()
    spec = dummies.get(name)
    add_joint_end_stops(builder, plant, spec, instance)
    return builder, plant, instance, spec


def _lock_all_but(plant, plant_context, instance, free: set[str]) -> None:
    """Lock every one-degree-of-freedom joint of the instance but those named in ``free``."""
    for j in plant.GetJointIndices(instance):
        joint = plant.get_joint(j)
        if joint.num_velocities() == 1 and joint.name() not in free:
            joint.Lock(plant_context)


def _head_under_torque(torque_nm: float, duration_s: float = 1.0):
    """6yo with every joint locked but the upper neck; a constant torque about y on the head.

    Returns (final upper-neck angle rad, the spec, the sensor channels at the end).
    """
    builder, plant, instance, spec = _welded_dummy(NAME, 1e-3)
    sensors = add_dummy_sensors(builder, plant, spec, instance)
    push = ExternallyAppliedSpatialForce()
    push.body_index = plant.GetBodyByName("head", instance).index()
    push.p_BoBq_B = np.zeros(3)
    push.F_Bq_W = SpatialForce([0.0, torque_nm, 0.0], [0.0, 0.0, 0.0])
    source = builder.AddSystem(ConstantValueSource(AbstractValue.Make([push])))
    builder.Connect(source.get_output_port(), plant.get_applied_spatial_force_input_port())
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyContextFromRoot(context)
    _lock_all_but(plant, plant_context, instance, {"upper_neck_joint"})
    Simulator(diagram, context).AdvanceTo(duration_s)
    angle = plant.GetJointByName("upper_neck_joint", instance).get_angle(plant_context)
    _, data = sensors.data(context)
    return angle, spec, {k: v[-1] for k, v in data.items()}


def test_every_dummy_neck_and_deflection_channel_has_elastic_stops_inside_its_hard_limits():
    """The neck joints stop past their range of motion, each deflection channel at its
    deflection limit; the rigid SDF limits lie further out, as backstops."""
    necks = {"lower_neck_joint", "upper_neck_joint", "lower_neck_lat_joint",
             "upper_neck_lat_joint"}
    for name in dummies.NAMES:
        spec = dummies.get(name)
        channels = set(spec.deflection_joints.values())
        assert set(spec.end_stops) == necks | channels
        builder = DiagramBuilder()
        plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
        instance = dummies.add_dummy(plant, Parser(plant), name)
        for joint, (reach, k, c, ramp) in spec.end_stops.items():
            assert k > 0.0 and c > 0.0 and 0.0 < ramp < reach
            hard = plant.GetJointByName(joint, instance).position_upper_limits()[0]
            assert hard > reach
            if joint in necks:
                assert reach < np.pi / 2
            else:
                assert reach == TABLES[name].rib_max_deflection_m


def test_stop_torque_is_zero_inside_the_range_and_only_pushes_back():
    def torques(q, v):
        return end_stop_torques_nm(np.array(q), np.array(v), np.full(2, 0.9), np.full(2, 800.0),
                                   np.full(2, 4.0))

    assert np.all(torques([0.5, -0.89], [10.0, -10.0]) == 0.0)
    # 0.1 rad past the range, at rest: −k·0.1 on either side.
    assert torques([1.0, -1.0], [0.0, 0.0]) == pytest.approx([-80.0, 80.0])
    # Still moving out: the damping adds to the spring.
    assert torques([1.0, -1.0], [5.0, -5.0]) == pytest.approx([-100.0, 100.0])
    # Entering the stop at 30 rad/s: the damping starts from zero (c·v would be 120 N·m).
    assert torques([0.9001, -0.9001], [30.0, -30.0]) == pytest.approx([0.0, 0.0], abs=0.5)
    # Moving back fast: the damping would pull outwards, so the stop lets go instead.
    assert np.all(torques([1.0, -1.0], [-50.0, 50.0]) == 0.0)


def test_head_pushed_past_the_range_settles_where_spring_and_stop_balance():
    """Static equilibrium T = k_spring·q + k_stop·(q − range), and the upper neck load cell
    reads the whole moment T (J211: a torque +y on the head is extension, My < 0)."""
    spec = dummies.get(NAME)
    range_rad, k_stop, _, _ = spec.end_stops["upper_neck_joint"]
    k_spring = 2 * TABLES[NAME].neck_flexion_nm_per_rad  # per joint, two in series
    torque = k_spring * (range_rad + 0.2) + k_stop * 0.2  # settles 0.2 rad past the range
    angle, _, ch = _head_under_torque(torque)
    expected = (torque + k_stop * range_rad) / (k_spring + k_stop)
    assert expected == pytest.approx(range_rad + 0.2)
    assert angle == pytest.approx(expected, abs=2e-3)
    assert abs(ch["upper_neck_my_nm"]) == pytest.approx(torque, rel=0.02)


def _sternum_into_its_stop(step_s: float, speed_mps: float) -> float:
    """3yo, pelvis welded, every joint locked but the sternum's (and its damping node's); the
    sternum starts at its deflection limit moving inward at ``speed_mps``. Returns its largest
    travel past the limit, m, sampled every step."""
    name = "hiii_3yo"
    builder, plant, instance, _ = _welded_dummy(name, step_s)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyContextFromRoot(context)
    free = {"sternum_joint", "sternum_damping_joint"}
    _lock_all_but(plant, plant_context, instance, free)
    limit = TABLES[name].rib_max_deflection_m
    for joint_name in free:
        plant.GetJointByName(joint_name, instance).set_translation(plant_context, limit)
    plant.GetJointByName("sternum_joint", instance).set_translation_rate(plant_context,
                                                                       speed_mps)
    sternum = plant.GetJointByName("sternum_joint", instance)
    simulator = Simulator(diagram, context)
    deepest = 0.0
    for k in range(1, int(round(0.004 / step_s)) + 1):
        simulator.AdvanceTo(k * step_s)
        deepest = max(deepest, sternum.get_translation(plant_context) - limit)
    return deepest


def test_a_fast_sternum_bottoms_out_over_several_steps_whatever_the_step():
    """The sternum arriving at its limit at 12.7 m/s (the 3yo's fastest in the study) is
    stopped by the elastic stop within about v/ω, ω = √(k_stop / m): less than the undamped
    reach, more than 0.6 of it (the stop's damping ratio of 0.3 in full from the start would
    leave 0.672; the damping material's Maxwell arm takes a little more, measured 0.63), and
    by the same travel within 5 % at 1e-4 s as at 2.5e-5 s (3.15 / 3.27 mm; a rigid limit
    stops it in one step)."""
    name = "hiii_3yo"
    reach, k_stop, _, _ = dummies.get(name).end_stops["sternum_joint"]
    mass = next(c.mass_kg for c in TABLES[name].channels if c.channel == "sternum")
    speed = 12.7
    undamped = speed * np.sqrt(mass / k_stop)
    coarse, fine = _sternum_into_its_stop(1e-4, speed), _sternum_into_its_stop(2.5e-5, speed)
    assert 0.6 * undamped < fine < undamped
    assert coarse == pytest.approx(fine, rel=0.05)
