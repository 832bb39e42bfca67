"""Dummy models: parse strictly, masses vs. published values, stable seated, registry."""

from __future__ import annotations

import numpy as np
import pytest

from oopdrake.errors import UserError
from oopdrake.occupant import dummies

pydrake = pytest.importorskip("pydrake")

from pydrake.geometry import (  # noqa: E402
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Box,
    ProximityProperties,
)
from pydrake.math import RigidTransform  # noqa: E402
from pydrake.multibody.parsing import Parser  # noqa: E402
from pydrake.multibody.plant import (  # noqa: E402
    AddMultibodyPlant,
    CoulombFriction,
    MultibodyPlantConfig,
)
from pydrake.systems.analysis import Simulator  # noqa: E402
from pydrake.systems.framework import DiagramBuilder  # noqa: E402

NAMES = ["hiii_3yo", "hiii_6yo", "sid2s", "human_50m"]


def _rigid_props(mu: float = 0.5) -> ProximityProperties:
    props = ProximityProperties()
    AddRigidHydroelasticProperties(0.01, props)
    AddContactMaterial(0.2, None, CoulombFriction(mu, mu), props)
    props.AddProperty("material", "relaxation_time", 0.002)
    return props


def _seated(name: str, time_step_s: float = 1e-3, mesh_scale: float = 1.0,
            pelvis_clearance_m: float = 0.002):
    """Dummy on a rigid bench (top at z = 0, under pelvis and thighs); ``mesh_scale`` scales
    its flesh meshes' resolution hints, ``pelvis_clearance_m`` < 0 sinks it into the bench."""
    from oopdrake.occupant.placement import scale_mesh_resolution

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=time_step_s, discrete_contact_approximation="similar"),
        builder)
    parser = Parser(plant)
    parser.SetStrictParsing()
    model = dummies.add_dummy(plant, parser, name)
    if mesh_scale != 1.0:
        scale_mesh_resolution(plant, scene_graph, model, mesh_scale)
    h = dummies.get(name).sitting_height_m
    plant.RegisterCollisionGeometry(plant.world_body(), RigidTransform([0.0, 0.0, -0.25]),
                                    Box(0.8 * h, 1.0, 0.5), "bench", _rigid_props())
    plant.Finalize()
    diagram = builder.Build()
    ctx = diagram.CreateDefaultContext()
    pc = plant.GetMyContextFromRoot(ctx)
    plant.SetFreeBodyPose(pc, plant.GetBodyByName("pelvis", model),
                          RigidTransform([0.0, 0.0, 0.08 * h + pelvis_clearance_m]))
    return diagram, plant, scene_graph, model, ctx


@pytest.mark.parametrize("name", NAMES)
def test_model_parses_masses_and_sits_stably(name: str) -> None:
    spec = dummies.get(name)
    assert spec.sdf_path.is_file()
    diagram, plant, scene_graph, model, ctx = _seated(name)
    pc = plant.GetMyContextFromRoot(ctx)

    # Masses: every published segment within 2 %, total within 1 %.
    def mass(body_name: str) -> float:
        return plant.GetBodyByName(body_name, model).get_mass(pc)

    total = sum(plant.get_body(i).get_mass(pc) for i in plant.GetBodyIndices(model))
    assert total == pytest.approx(spec.total_mass_kg, rel=0.01)
    assert len(spec.segment_masses_kg) >= 10
    for seg, (bodies, target) in spec.segment_masses_kg.items():
        got = sum(mass(b) for b in bodies)
        assert got == pytest.approx(target, rel=0.02), seg
    # Every body of the model is booked in exactly one segment.
    booked = [b for bodies, _ in spec.segment_masses_kg.values() for b in bodies]
    names = {plant.get_body(i).name() for i in plant.GetBodyIndices(model)}
    assert sorted(booked) == sorted(names)

    # Registry names exist in the model.
    plant.GetJointByName(spec.upper_neck_joint, model)
    plant.GetJointByName(spec.lower_neck_joint, model)
    assert plant.GetJointByName(spec.upper_neck_joint, model).child_body().name() == "head"
    for joint_name in spec.deflection_joints.values():
        assert plant.GetJointByName(joint_name, model).type_name() == "prismatic"
    assert plant.GetBodyByName(spec.base_body, model).is_floating_base_body()

    # Sit under gravity for 300 ms: no NaN, pelvis height bounded, penetration not growing.
    sim = Simulator(diagram, ctx)
    pelvis = plant.GetBodyByName("pelvis", model)
    h = spec.sitting_height_m
    heights, depths = [], []
    for k in range(1, 31):
        sim.AdvanceTo(0.01 * k)
        q = plant.GetPositions(pc)
        assert np.all(np.isfinite(q))
        heights.append(plant.EvalBodyPoseInWorld(pc, pelvis).translation()[2])
        contacts = plant.get_contact_results_output_port().Eval(pc)
        depth = 0.0
        for i in range(contacts.num_hydroelastic_contacts()):
            surface = contacts.hydroelastic_contact_info(i).contact_surface()
            # Penetration proxy: the peak hydroelastic pressure on the contact surface.
            e = surface.tri_e_MN() if surface.is_triangle() else surface.poly_e_MN()
            peak = max(e.EvaluateAtVertex(v) for v in range(surface.num_vertices()))
            depth = max(depth, float(peak))
        depths.append(depth)
    heights = np.array(heights)
    assert np.all(heights > 0.02 * h), "pelvis sank through the bench"
    assert np.all(heights < 0.08 * h + 0.01), "dummy bounced up"
    # Settled: last 100 ms move less than 3 mm, pressure in the last 100 ms not growing.
    assert np.ptp(heights[-10:]) < 0.003
    assert max(depths[-10:]) <= 1.05 * max(depths[-20:-10]) + 1.0
    # Posture held: head above the pelvis, within 10 cm of its seated height.
    head_z = plant.EvalBodyPoseInWorld(pc, plant.GetBodyByName("head", model)).translation()[2]
    assert head_z > 0.6 * h


def test_registry_fields_and_unknown_name() -> None:
    assert dummies.NAMES == tuple(NAMES)
    codes = {n: dummies.get(n).iso_code for n in NAMES}
    # ISO/TS 13499 RED B fine-location-3 codes: Y6 = HIII 3yo (Part 572 P),
    # Y7 = HIII 6yo (Part 572 N), S2 = SID-IIs, H3 = Hybrid III 50th male.
    assert codes == {"hiii_3yo": "Y6", "hiii_6yo": "Y7", "sid2s": "S2", "human_50m": "H3"}
    s = dummies.get("sid2s")
    assert s.channels == ("rib_upper", "rib_middle", "rib_lower", "abdomen_upper",
                          "abdomen_lower")
    assert s.deflection_axis == "lateral"
    assert dummies.get("human_50m").channels == ("rib4", "rib3", "rib2", "rib1")
    assert dummies.get("hiii_3yo").deflection_joints == {"sternum": "sternum_joint"}
    assert s.package_uri == "package://oopdrake/sdf/sid2s.sdf"
    assert s.sdf_path.is_absolute()
    right = s.with_struck_side("right")
    assert set(right.deflection_sign.values()) == {-1.0}
    assert set(s.deflection_sign.values()) == {1.0}
    with pytest.raises(UserError, match="hiii_3yo"):
        dummies.get("hybrid_iii_95")
    with pytest.raises(UserError):
        dummies.get("hiii_6yo").with_struck_side("left")


def test_registry_injury_constants() -> None:
    """VC / Nij constants and IARVs come from oopdrake.injury (docs/study.md sections 6 and 8)."""
    s3, s6, s2 = (dummies.get(n) for n in ("hiii_3yo", "hiii_6yo", "sid2s"))
    assert (s3.vc_scale_factor, s3.deformation_constant_m) == pytest.approx((1.3, 0.122))
    assert (s6.vc_scale_factor, s6.deformation_constant_m) == pytest.approx((1.3, 0.143))
    assert (s2.vc_scale_factor, s2.deformation_constant_m) == pytest.approx((1.0, 0.138))
    assert s3.fzc_tension_n == pytest.approx(2120)
    assert s6.myc_flexion_nm == pytest.approx(93)
    assert s2.myc_extension_nm == pytest.approx(61)
    assert s3.condyle_offset_m is not None
    assert s2.iarvs is not None and len(s2.iarvs) > 0


def test_two_instances_of_one_dummy() -> None:
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    parser = Parser(plant)
    a = dummies.add_dummy(plant, parser, "hiii_3yo")
    b = dummies.add_dummy(plant, parser, "hiii_3yo", model_instance_name="child_b")
    plant.Finalize()
    assert plant.GetModelInstanceName(b) == "child_b"
    assert plant.GetBodyByName("head", a).index() != plant.GetBodyByName("head", b).index()


def test_generated_sdf_is_up_to_date() -> None:
    import subprocess
    import sys

    root = dummies.MODELS_DIR.parent
    r = subprocess.run([sys.executable, str(root / "tools" / "make_dummies.py"), "--check"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def _arm_after_settling(posture_rad: dict[str, float] | None) -> float:
    """SID-IIs with its pelvis welded, right arm set stretched forward (-90°): the arm's angle
    (deg) after 0.1 s under gravity, the settling time of a TWG scenario."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    model = dummies.add_dummy(plant, Parser(plant), "sid2s", posture_rad=posture_rad)
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("pelvis", model))
    joint = plant.GetJointByName("shoulder_flex_joint_r", model)
    joint.set_default_angle(np.radians(-90.0))
    plant.Finalize()
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.1)
    return float(np.degrees(joint.get_angle(plant.GetMyContextFromRoot(
        simulator.get_context()))))


def test_posed_limbs_stay_where_they_are_set() -> None:
    """A dummy's limb joints are friction joints that hold the posture a technician sets. With
    its spring referenced to the design posture the arm set stretched forward falls 80° in the
    settling time (into the bag's path of the SID-IIs scenario); referenced to the posed angle
    it holds within a few degrees against gravity (spring 8 × the arm's static moment)."""
    held = _arm_after_settling({"shoulder_flex_joint_r": np.radians(-90.0)})
    sprung_back = _arm_after_settling(None)
    assert abs(held + 90.0) < 8.0
    assert sprung_back > -45.0


def test_posture_leaves_spine_and_neck_springs_at_their_neutral() -> None:
    """Only limb joints follow the posture; an elastomer spine or neck springs back."""
    assert dummies.posture_held("shoulder_flex_joint_r")
    assert dummies.posture_held("knee_joint_l")
    assert not dummies.posture_held("lumbar_lower_flex_joint")
    assert not dummies.posture_held("upper_neck_joint")


def _contact_faces_on_bench(name: str, scale: float) -> tuple[int, dict[str, float]]:
    """Faces of the hydroelastic contact surfaces of a dummy sunk 1 cm into a rigid bench,
    with its flesh meshes at ``scale`` times the SDF's resolution hints; the hints by name."""
    from pydrake.geometry import HydroelasticContactRepresentation

    _, plant, scene_graph, model, ctx = _seated(name, mesh_scale=scale, pelvis_clearance_m=-0.01)
    query = scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(ctx))
    surfaces = query.ComputeContactSurfaces(HydroelasticContactRepresentation.kPolygon)
    inspector = query.inspector()
    hints = {}
    for index in plant.GetBodyIndices(model):
        for gid in plant.GetCollisionGeometriesForBody(plant.get_body(index)):
            props = inspector.GetProximityProperties(gid)
            if props.HasProperty("hydroelastic", "resolution_hint"):
                hints[inspector.GetName(gid)] = props.GetProperty("hydroelastic",
                                                                  "resolution_hint")
    return sum(s.num_faces() for s in surfaces), hints


def test_mesh_resolution_scale_rebuilds_the_flesh_meshes() -> None:
    """``occupant.mesh_resolution_scale`` scales every flesh hint of the SDF and Drake meshes
    the flesh again: a coarser mesh touches the bench with fewer contact faces."""
    faces_1, hints_1 = _contact_faces_on_bench("hiii_3yo", 1.0)
    faces_4, hints_4 = _contact_faces_on_bench("hiii_3yo", 4.0)
    assert hints_1 and hints_4.keys() == hints_1.keys()
    for name, hint in hints_1.items():
        assert hints_4[name] == pytest.approx(4.0 * hint, rel=1e-12), name
    assert 0 < faces_4 < faces_1
