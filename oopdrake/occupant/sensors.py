"""Dummy sensors as Drake systems: head-CG acceleration, neck load cells, rib deflections.

One :class:`DummySensorSystem` per dummy reads the plant's output ports and writes one vector
output port ``channels`` (SI units except head acceleration in g; SAE J211 signs). A
``VectorLogSink`` records it every plant step. Channel order (``DummySensors.channel_names``):

- ``head_ax_g``, ``head_ay_g``, ``head_az_g``: head CG acceleration in the head's J211 axes
  (x forward, y right, z down). Kinematic acceleration (gravity not included), i.e. what a
  head accelerometer zeroed at rest reads.
- ``upper_neck_{fx,fy,fz}_n``, ``upper_neck_{mx,my,mz}_nm``: the wrench the neck applies to the
  head at the upper neck load cell (the ``upper_neck_joint`` frame), in the head's J211 axes.
  With z down, a neck pulling the head down (the head pulled away from the torso) gives
  Fz > 0 = tension; the head's weight at rest gives Fz = -m_head g (compression); a neck
  resisting flexion (chin towards chest) applies an extension moment to the head, which is
  My > 0 = flexion in J211 axes. The occipital-condyle moment is MOCy = My - D Fx.
- ``lower_neck_*``: the same for the wrench the torso applies to the neck at the lower neck
  load cell (``lower_neck_joint``), in J211 axes of the torso (the load cell is fixed to the
  thoracic spine).
- ``<channel>_deflection_m`` and ``<channel>_deflection_velocity_mps`` for every deflection
  channel of the spec: ``spec.deflection_sign[ch] * q`` and its rate (positive = compression
  for a blow to the struck side / front).

Drake's reaction-force port gives the wrench on each joint's child body at the joint's child
frame Jc, expressed in Jc; our link frames are parallel to the model frame (x forward, y left,
z up), so the J211 axes are R = diag(1, -1, -1) of them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialAcceleration, SpatialForce, SpatialVelocity
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import BasicVector, Context, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import VectorLogSink

from oopdrake.injury.constants import STANDARD_GRAVITY_MPS2 as G_MPS2
from oopdrake.occupant.dummies import DummySpec
from oopdrake.vector import cross3

#: Rotation from a Drake link frame (x fwd, y left, z up) to SAE J211 axes (x fwd, y right, z down).
_J211 = np.array([1.0, -1.0, -1.0])
_NECK = ("fx_n", "fy_n", "fz_n", "mx_nm", "my_nm", "mz_nm")


def channel_names(spec: DummySpec) -> tuple[str, ...]:
    """The sensor channel names of ``spec`` in output order."""
    names = ["head_ax_g", "head_ay_g", "head_az_g"]
    names += [f"upper_neck_{s}" for s in _NECK]
    names += [f"lower_neck_{s}" for s in _NECK]
    for ch in spec.channels:
        names += [f"{ch}_deflection_m", f"{ch}_deflection_velocity_mps"]
    return tuple(names)


class DummySensorSystem(LeafSystem):
    """Plant outputs -> dummy injury channels (one vector output port ``channels``).

    Inputs (connect to the plant ports of the same name): ``body_poses``,
    ``body_spatial_velocities``, ``body_spatial_accelerations``, ``reaction_forces``, ``state``
    (the full plant state [q; v]).
    """

    def __init__(self, plant: MultibodyPlant, spec: DummySpec, model_instance: ModelInstanceIndex):
        super().__init__()
        self.names = channel_names(spec)
        head = plant.GetBodyByName(spec.head_body, model_instance)
        self._head = int(head.index())
        self._p_BoCg_B = np.asarray(spec.head_cg_offset_m, dtype=float)
        self._upper = int(plant.GetJointByName(spec.upper_neck_joint, model_instance).index())
        lower = plant.GetJointByName(spec.lower_neck_joint, model_instance)
        self._lower = int(lower.index())
        self._lower_q = lower.position_start()
        self._lower_axis = np.asarray(lower.revolute_axis(), dtype=float)
        nq = plant.num_positions()
        rows = []
        for ch in spec.channels:
            joint = plant.GetJointByName(spec.deflection_joints[ch], model_instance)
            rows.append((joint.position_start(), nq + joint.velocity_start(),
                         float(spec.deflection_sign[ch])))
        self._q_idx = np.array([r[0] for r in rows], dtype=int)
        self._v_idx = np.array([r[1] for r in rows], dtype=int)
        self._signs = np.array([r[2] for r in rows], dtype=float)
        self._out = np.zeros(len(self.names))
        self._poses = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()]))
        self._vels = self.DeclareAbstractInputPort(
            "body_spatial_velocities", AbstractValue.Make([SpatialVelocity()]))
        self._accs = self.DeclareAbstractInputPort(
            "body_spatial_accelerations", AbstractValue.Make([SpatialAcceleration()]))
        self._forces = self.DeclareAbstractInputPort(
            "reaction_forces", AbstractValue.Make([SpatialForce()]))
        self._state = self.DeclareVectorInputPort("state", plant.num_multibody_states())
        self.DeclareVectorOutputPort("channels", len(self.names), self._calc)

    def _calc(self, context: Context, output: BasicVector) -> None:
        out = self._out
        h = self._head
        R_WB = self._poses.Eval(context)[h].rotation().matrix()
        A = self._accs.Eval(context)[h]
        a_W = A.translational()
        if self._p_BoCg_B.any():
            w_W = self._vels.Eval(context)[h].rotational()
            r_W = R_WB @ self._p_BoCg_B
            a_W = a_W + cross3(A.rotational(), r_W) + cross3(w_W, cross3(w_W, r_W))
        out[0:3] = _J211 * (R_WB.T @ a_W) / G_MPS2
        forces = self._forces.Eval(context)
        F = forces[self._upper]
        out[3:6] = _J211 * F.translational()
        out[6:9] = _J211 * F.rotational()
        state = self._state.Eval(context)
        # Lower neck: re-express from the child frame (rotated by q about the joint axis)
        # into the parent (thoracic spine) frame, where the load cell is mounted.
        F = forces[self._lower]
        R = _axis_rotation(self._lower_axis, state[self._lower_q])
        out[9:12] = _J211 * (R @ F.translational())
        out[12:15] = _J211 * (R @ F.rotational())
        n = len(self._signs)
        out[15:15 + 2 * n:2] = self._signs * state[self._q_idx]
        out[16:16 + 2 * n:2] = self._signs * state[self._v_idx]
        output.SetFromVector(out)


def _axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix for ``angle`` about the unit ``axis`` (Rodrigues)."""
    c, s = np.cos(angle), np.sin(angle)
    x, y, z = axis
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


@dataclass(frozen=True)
class DummySensors:
    """What :func:`add_dummy_sensors` added: the sensor system, its logger, channel names."""

    system: DummySensorSystem
    logger: VectorLogSink
    channel_names: tuple[str, ...]

    def index(self, name: str) -> int:
        """Row of channel ``name`` in the logged data."""
        return self.channel_names.index(name)

    def data(self, root_context: Context) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """(times, {channel: samples}) logged so far in ``root_context``."""
        log = self.logger.FindLog(root_context)
        values = log.data()
        return log.sample_times(), {n: values[i] for i, n in enumerate(self.channel_names)}


def add_dummy_sensors(
    builder: DiagramBuilder,
    plant: MultibodyPlant,
    spec: DummySpec,
    model_instance: ModelInstanceIndex,
    publish_period_s: float | None = None,
) -> DummySensors:
    """Add the sensor system for one dummy and a logger sampling it every plant step.

    ``publish_period_s`` defaults to the plant's time step (a discrete plant is expected).
    """
    system = builder.AddSystem(DummySensorSystem(plant, spec, model_instance))
    system.set_name(f"{plant.GetModelInstanceName(model_instance)}_sensors")
    builder.Connect(plant.get_body_poses_output_port(), system.GetInputPort("body_poses"))
    builder.Connect(plant.get_body_spatial_velocities_output_port(),
                    system.GetInputPort("body_spatial_velocities"))
    builder.Connect(plant.get_body_spatial_accelerations_output_port(),
                    system.GetInputPort("body_spatial_accelerations"))
    builder.Connect(plant.get_reaction_forces_output_port(), system.GetInputPort("reaction_forces"))
    builder.Connect(plant.get_state_output_port(), system.GetInputPort("state"))
    period = publish_period_s if publish_period_s is not None else plant.time_step()
    if period <= 0:
        raise ValueError("add_dummy_sensors needs publish_period_s for a continuous plant")
    logger = builder.AddSystem(VectorLogSink(len(system.names), period))
    logger.set_name(f"{plant.GetModelInstanceName(model_instance)}_sensor_log")
    builder.Connect(system.get_output_port(0), logger.get_input_port())
    return DummySensors(system, logger, system.names)
