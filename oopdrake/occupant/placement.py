"""Place the dummy of a scenario in the plant (before Finalize) and add its systems (after)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from oopdrake.errors import UserError
from oopdrake.occupant import dummies
from oopdrake.scenario import pose_to_transform


@dataclass
class Occupant:
    """A dummy placed in a plant: its spec (struck side applied) and model instance."""

    spec: dummies.DummySpec
    instance: object
    sensors: object | None = None


def add_occupant(plant, scene_graph, parser, config, where: str = "occupant") -> Occupant:
    """Parse the dummy into the plant at the configured pose, joint angles and flesh mesh
    resolution (before Finalize)."""
    from pydrake.multibody.tree import RevoluteJoint

    spec = dummies.get(config.dummy)
    if config.occupant.struck_side:
        spec = spec.with_struck_side(config.occupant.struck_side)
    posture = {name: math.radians(deg) for name, deg in config.occupant.joint_positions_deg.items()}
    instance = dummies.add_dummy(plant, parser, config.dummy, posture_rad=posture)
    base = plant.GetBodyByName(spec.base_body, instance)
    plant.SetDefaultFloatingBaseBodyPose(base, pose_to_transform(config.occupant.pose))
    for name, degrees in config.occupant.joint_positions_deg.items():
        if not plant.HasJointNamed(name, instance):
            raise UserError(f"{where}.joint_positions_deg: dummy {config.dummy} has no joint "
                            f"{name!r}")
        joint = plant.GetJointByName(name, instance)
        if not isinstance(joint, RevoluteJoint):
            raise UserError(f"{where}.joint_positions_deg: {name!r} is not a revolute joint")
        angle = math.radians(degrees)
        low, high = joint.position_lower_limits()[0], joint.position_upper_limits()[0]
        if not low - 1e-9 <= angle <= high + 1e-9:
            raise UserError(f"{where}.joint_positions_deg.{name} = {degrees} is outside the "
                            f"joint's limits [{math.degrees(low):.1f}, {math.degrees(high):.1f}]")
        joint.set_default_angle(angle)
    if config.occupant.mesh_resolution_scale != 1.0:
        scale_mesh_resolution(plant, scene_graph, instance, config.occupant.mesh_resolution_scale)
    return Occupant(spec, instance)


def scale_mesh_resolution(plant, scene_graph, instance, scale: float) -> None:
    """Multiply the hydroelastic mesh resolution hint of every collision geometry of a model
    instance by ``scale`` (before Finalize; Drake meshes the geometry again)."""
    from pydrake.geometry import ProximityProperties, RoleAssign

    inspector = scene_graph.model_inspector()
    for index in plant.GetBodyIndices(instance):
        for geometry_id in plant.GetCollisionGeometriesForBody(plant.get_body(index)):
            props = inspector.GetProximityProperties(geometry_id)
            if not props.HasProperty("hydroelastic", "resolution_hint"):
                continue
            new = ProximityProperties(props)
            new.UpdateProperty("hydroelastic", "resolution_hint",
                               scale * props.GetProperty("hydroelastic", "resolution_hint"))
            scene_graph.AssignRole(plant.get_source_id(), geometry_id, new, RoleAssign.kReplace)


def add_occupant_systems(builder, plant, occupant: Occupant) -> None:
    """Add the dummy's elastic joint end stops, its sensor system and its every-step logger
    (after Finalize)."""
    from oopdrake.occupant.joint_stops import add_joint_end_stops
    from oopdrake.occupant.sensors import add_dummy_sensors

    add_joint_end_stops(builder, plant, occupant.spec, occupant.instance)
    occupant.sensors = add_dummy_sensors(builder, plant, occupant.spec, occupant.instance)
