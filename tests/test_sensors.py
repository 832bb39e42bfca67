"""Sensor signs and magnitudes (SAE J211) and the Part 572 thorax pendulum comparison."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pydrake")

from pydrake.common.value import AbstractValue  # noqa: E402
from pydrake.math import RigidTransform, RollPitchYaw  # noqa: E402
from pydrake.multibody.math import SpatialForce  # noqa: E402
from pydrake.multibody.parsing import Parser  # noqa: E402
from pydrake.multibody.plant import (  # noqa: E402
    AddMultibodyPlant,
    ExternallyAppliedSpatialForce,
    MultibodyPlantConfig,
)
from pydrake.systems.analysis import Simulator  # noqa: E402
from pydrake.systems.framework import DiagramBuilder  # noqa: E402
from pydrake.systems.primitives import ConstantValueSource  # noqa: E402

from oopdrake.occupant import dummies  # noqa: E402
from oopdrake.occupant.dummies.qualification import (  # noqa: E402
    ABDOMEN_CORRIDORS,
    CORRIDORS,
    run_thorax_pendulum,
)
from oopdrake.occupant.sensors import add_dummy_sensors, channel_names  # noqa: E402

G = 9.80665


def _rig(name, forces=(), weld_pelvis=True, gravity=True, free_joints=(), struck_side=None,
         pelvis_rpy=(0.0, 0.0, 0.0)):
    """Dummy with all 1-dof joints locked except ``free_joints``; external forces on bodies.

    ``forces``: (body name, force_W [N], torque_W [N m]) applied at the body's origin (CoM).
    Returns (sensor channels at the end, plant, model, spec).
    """
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=1e-3, discrete_contact_approximation="similar"), builder)
    model = dummies.add_dummy(plant, Parser(plant), name)
    spec = dummies.get(name)
    if struck_side is not None:
        spec = spec.with_struck_side(struck_side)
    if weld_pelvis:
        plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("pelvis", model))
    if not gravity:
        plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    plant.Finalize()
    sensors = add_dummy_sensors(builder, plant, spec, model)
    applied = []
    for body_name, f, tau in forces:
        e = ExternallyAppliedSpatialForce()
        e.body_index = plant.GetBodyByName(body_name, model).index()
        e.p_BoBq_B = np.zeros(3)
        e.F_Bq_W = SpatialForce(np.asarray(tau, float), np.asarray(f, float))
        applied.append(e)
    if applied:
        src = builder.AddSystem(ConstantValueSource(AbstractValue.Make(applied)))
        builder.Connect(src.get_output_port(), plant.get_applied_spatial_force_input_port())
    diagram = builder.Build()
    ctx = diagram.CreateDefaultContext()
    pc = plant.GetMyContextFromRoot(ctx)
    if not weld_pelvis:
        plant.SetFreeBodyPose(pc, plant.GetBodyByName("pelvis", model),
                              RigidTransform(RollPitchYaw(pelvis_rpy), [0.0, 0.0, 1.0]))
    for j in plant.GetJointIndices(model):
        joint = plant.get_joint(j)
        if joint.num_velocities() == 1 and joint.name() not in free_joints:
            joint.Lock(pc)
    # Long enough for the lightest-damped rib (human_50m, ζ ≈ 0.07) to settle to 0.1 %.
    Simulator(diagram, ctx).AdvanceTo(1.0 if free_joints else 0.02)
    _, data = sensors.data(ctx)
    return {k: v[-1] for k, v in data.items()}, plant, model, spec


def _mass(plant, model, *bodies):
    return sum(plant.GetBodyByName(b, model).default_mass() for b in bodies)


def test_channel_names_order() -> None:
    names = channel_names(dummies.get("sid2s"))
    assert names[:3] == ("head_ax_g", "head_ay_g", "head_az_g")
    assert names[3:9] == tuple(f"upper_neck_{s}" for s in
                               ("fx_n", "fy_n", "fz_n", "mx_nm", "my_nm", "mz_nm"))
    assert names[9] == "lower_neck_fx_n"
    assert names[15:17] == ("rib_upper_deflection_m", "rib_upper_deflection_velocity_mps")
    assert len(names) == 15 + 2 * 5


def test_head_weight_is_upper_neck_compression() -> None:
    ch, plant, model, _ = _rig("hiii_3yo")
    m_head = _mass(plant, model, "head")
    m_above_lower = _mass(plant, model, "head", "neck", "upper_neck_link")
    assert ch["upper_neck_fz_n"] == pytest.approx(-m_head * G, rel=0.01)  # compression < 0
    assert ch["lower_neck_fz_n"] == pytest.approx(-m_above_lower * G, rel=0.01)
    assert abs(ch["upper_neck_fx_n"]) < 0.01 * m_head * G
    assert abs(ch["head_ax_g"]) < 1e-3 and abs(ch["head_az_g"]) < 1e-3


def test_pulling_head_up_is_tension() -> None:
    pull_n = 300.0
    ch, plant, model, _ = _rig("hiii_6yo", forces=[("head", (0, 0, pull_n), (0, 0, 0))])
    m_head = _mass(plant, model, "head")
    assert ch["upper_neck_fz_n"] == pytest.approx(pull_n - m_head * G, rel=0.01)  # tension > 0
    assert ch["lower_neck_fz_n"] > 0


def test_flexion_torque_is_positive_my() -> None:
    flex_nm = 10.0
    # +y torque in the model frame (y left) pitches the head nose-down = flexion.
    ch, plant, model, _ = _rig("hiii_6yo", forces=[("head", (0, 0, 0), (0, flex_nm, 0))])
    # The head CG sits forward of the load cell: its weight adds a small flexion moment.
    spec = dummies.get("hiii_6yo")
    joint = plant.GetJointByName(spec.upper_neck_joint, model)
    ctx = plant.CreateDefaultContext()
    p_cell = joint.frame_on_child().CalcPoseInWorld(ctx).translation()
    p_cg = plant.GetBodyByName("head", model).EvalPoseInWorld(ctx).translation()
    weight_nm = (p_cg[0] - p_cell[0]) * _mass(plant, model, "head") * G
    assert ch["upper_neck_my_nm"] == pytest.approx(flex_nm + weight_nm, rel=0.01)
    assert ch["lower_neck_my_nm"] > flex_nm


@pytest.mark.parametrize(
    "rpy, channel, value",
    [
        ((0.0, 0.0, 0.0), "head_az_g", 1.0),  # upright, falling = moving down = +z (J211)
        ((0.0, np.pi / 2, 0.0), "head_ax_g", 1.0),  # face down: falling forward = +x
        ((-np.pi / 2, 0.0, 0.0), "head_ay_g", -1.0),  # left side down: falling left = -y
    ],
)
def test_head_acceleration_axes_in_free_fall(rpy, channel, value) -> None:
    ch, *_ = _rig("hiii_3yo", weld_pelvis=False, pelvis_rpy=rpy)
    assert ch[channel] == pytest.approx(value, abs=1e-3)
    for other in ("head_ax_g", "head_ay_g", "head_az_g"):
        if other != channel:
            assert abs(ch[other]) < 1e-3


@pytest.mark.parametrize(
    "name, channel, force, side",
    [
        ("hiii_3yo", "sternum", (-100.0, 0, 0), None),  # pushed from the front
        ("sid2s", "rib_middle", (0, -100.0, 0), "left"),  # pushed from the left side
        ("sid2s", "rib_middle", (0, 100.0, 0), "right"),  # pushed from the right side
        ("human_50m", "rib2", (0, -100.0, 0), "left"),
    ],
)
def test_pushing_a_rib_inward_gives_positive_deflection(name, channel, force, side) -> None:
    spec = dummies.get(name)
    ch, *_ = _rig(name, forces=[(channel, force, (0, 0, 0))], gravity=False,
                  free_joints=(*spec.deflection_joints.values(), *spec.damping_joints),
                  struck_side=side)
    expected = 100.0 / spec.rib_stiffness_n_per_m[channel]
    assert ch[f"{channel}_deflection_m"] == pytest.approx(expected, rel=0.03)
    assert abs(ch[f"{channel}_deflection_velocity_mps"]) < 1e-3
    for other in spec.channels:
        if other != channel:
            assert abs(ch[f"{other}_deflection_m"]) < 1e-6


@pytest.fixture(scope="module")
def child_pendulums() -> dict:
    """The Part 572 thorax pendulum of each HIII child, run once."""
    return {name: run_thorax_pendulum(name) for name in ("hiii_3yo", "hiii_6yo")}


@pytest.mark.parametrize("name", ["hiii_3yo", "hiii_6yo"])
def test_thorax_pendulum_deflection_and_hysteresis_inside_part572(child_pendulums, name):
    """49 CFR 572.144(b) / 572.124(b): peak sternum deflection in its corridor and the
    hysteresis of the force–deflection loop in 65–85 %. The probe starts clear of the jacket,
    so the force rises from zero (a probe started inside the flesh gave a 1.0 / 2.0 kN spike at
    t = 0, which the peak force had been read from)."""
    r, c = child_pendulums[name], CORRIDORS[name]
    print(f"{name}: probe force within the deflection corridor {r.corridor_force_n:.0f} N "
          f"(corridor {c.force_n}), peak sternum deflection {1e3 * r.peak_deflection_m:.1f} mm"
          f" (corridor {c.deflection_m}), hysteresis {r.hysteresis:.2f} (65-85 %) [{c.source}]")
    assert r.force_n[0] < 0.05 * c.force_n[0]
    assert c.deflection_m[0] <= r.peak_deflection_m <= c.deflection_m[1]
    assert 0.65 <= r.hysteresis <= 0.85


@pytest.mark.parametrize("name", ["hiii_3yo", "hiii_6yo"])
def test_thorax_pendulum_force_inside_part572(child_pendulums, name):
    """The probe force while the sternum deflection is inside its corridor ("within this
    specified compression corridor, the peak force ... shall be"), in the force corridor."""
    r, c = child_pendulums[name], CORRIDORS[name]
    assert c.force_n[0] <= r.corridor_force_n <= c.force_n[1]


@pytest.mark.parametrize("corridor", [CORRIDORS["sid2s"], ABDOMEN_CORRIDORS["sid2s"]],
                         ids=["thorax_572_196", "abdomen_572_197"])
def test_sid2s_without_arm_inside_its_572_corridors(corridor) -> None:
    """49 CFR 572.196: 13.97 kg probe at 4.3 m/s on the middle rib, probe deceleration 14-18 g
    and every thoracic rib's peak deflection in its corridor; 572.197: the same probe
    (Ø 76.2 mm) on the abdominal ribs, 12-16 g and both abdominal ribs in their corridors.
    The struck-side arm is raised in both."""
    c = corridor
    r = run_thorax_pendulum("sid2s", corridor=c)
    print(f"sid2s {c.channel}: peak probe force {r.peak_force_n:.0f} N (corridor {c.force_n}), "
          f"{c.channel} {1e3 * r.peak_deflection_m:.1f} mm, others "
          f"{ {k: round(1e3 * v, 1) for k, v in r.other_peak_deflections_m.items()} }")
    assert c.force_n[0] <= r.peak_force_n <= c.force_n[1]
    assert c.deflection_m[0] <= r.peak_deflection_m <= c.deflection_m[1]
    for channel, (low, high) in c.other_deflections_m:
        assert low <= r.other_peak_deflections_m[channel] <= high, channel


@pytest.mark.parametrize(("name", "duration_s"), [("sid2s", 0.035), ("human_50m", 0.06)])
def test_lateral_pendulum_response_is_physical(name: str, duration_s: float) -> None:
    """No sourced corridor (see models/README.md): physical-plausibility checks only. Each
    window holds the loop's unloading: the 50th male's softer ribs are still at their peak
    deflection at 35 ms (a loop without its unloading branch reads 1.0), the SID-IIs probe
    has left the ribs well before."""
    r = run_thorax_pendulum(name, time_step_s=4e-4, duration_s=duration_s)
    spec = dummies.get(name)
    print(f"{name}: peak probe force {r.peak_force_n:.0f} N, peak {r.corridor.channel} "
          f"deflection {1e3 * r.peak_deflection_m:.1f} mm, hysteresis {r.hysteresis:.2f}")
    assert np.all(np.isfinite(r.force_n))
    assert 0.01 < r.peak_deflection_m < 0.9 * dummies.tables.TABLES[name].rib_max_deflection_m
    assert 500.0 < r.peak_force_n < 10000.0
    assert 0.3 < r.hysteresis < 1.0
    assert spec.deflection_axis == "lateral"
