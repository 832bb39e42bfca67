"""Elastic end stops for dummy joints: a progressive torque (or force) past the range of motion.

A rigid joint limit stops a swinging head within one time step, and the impulse shows up in the
neck load cell as a one-sample moment spike that inflates Nij (measured: 563 N·m in one step on
the HIII 6-year-old, Nij 12). A Hybrid III neck is a rubber column that stiffens at the end of
its travel instead. Past ``range_rad`` each joint with a stop in ``DummySpec.end_stops`` gets

    τ = −sign(q) · k · δ − c · min(δ / δ_ramp, 1) · q̇,   δ = |q| − range > 0,

never pulling the joint further out, applied through the plant's generalized-force input. The
damping grows over the first δ_ramp of the stop (as Hunt–Crossley contact damping grows with
penetration): a damper switched on in full at the range would step the torque by c·q̇ in one
sample, 108 N·m for the 6yo's neck at 29 rad/s. The SDF limit stays as a backstop
``NECK_STOP_TRAVEL_RAD`` further out. The thorax's deflection channels (prismatic) bottom out
on the same kind of stop at their deflection limit, in N/m and N s/m, their damping ramped in
over δ_ramp in m. Parameters: ``oopdrake/occupant/dummies/layout.py``.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Context, DiagramBuilder, LeafSystem

from oopdrake.occupant.dummies import DummySpec
from oopdrake.occupant.dummies.layout import NECK_STOP_DAMPING_RAMP_RAD


def end_stop_torques_nm(q_rad: np.ndarray, v_radps: np.ndarray, range_rad: np.ndarray,
                        stiffness_nm_per_rad: np.ndarray, damping_nms_per_rad: np.ndarray,
                        damping_ramp: np.ndarray | float = NECK_STOP_DAMPING_RAMP_RAD,
                        ) -> np.ndarray:
    """Stop torque on each joint (N·m; N for a prismatic one): zero inside ±range, a
    spring-damper past it that only pushes back, its damping ramped in over
    ``damping_ramp``."""
    over = np.abs(q_rad) - range_rad
    side = np.sign(q_rad)
    ramp = np.clip(over / damping_ramp, 0.0, 1.0)
    tau = -side * stiffness_nm_per_rad * over - damping_nms_per_rad * ramp * v_radps
    tau = np.where(tau * side > 0.0, 0.0, tau)  # a stop pushes back, it never pulls
    return np.where(over > 0.0, tau, 0.0)


class JointEndStops(LeafSystem):
    """Plant state → generalized forces of the elastic end stops (zero inside the ranges)."""

    def __init__(self, plant: MultibodyPlant, spec: DummySpec, instance) -> None:
        super().__init__()
        joints = [plant.GetJointByName(name, instance) for name in spec.end_stops]
        self._nq = plant.num_positions()
        self._nv = plant.num_velocities()
        self._q = np.array([j.position_start() for j in joints], dtype=int)
        self._v = np.array([j.velocity_start() for j in joints], dtype=int)
        stops = np.array([spec.end_stops[j.name()] for j in joints], dtype=float).reshape(-1, 4)
        self._range, self._k, self._c, self._ramp = stops.T
        self._state = self.DeclareVectorInputPort("state", self._nq + self._nv)
        self.DeclareVectorOutputPort("generalized_force", self._nv, self._calc)

    def _calc(self, context: Context, output) -> None:
        x = self._state.Eval(context)
        out = np.zeros(self._nv)
        out[self._v] = end_stop_torques_nm(x[self._q], x[self._nq + self._v], self._range,
                                           self._k, self._c, self._ramp)
        output.SetFromVector(out)


def add_joint_end_stops(builder: DiagramBuilder, plant: MultibodyPlant, spec: DummySpec,
                        instance) -> JointEndStops | None:
    """Wire the end stops of a dummy into the plant's generalized-force input (None if the
    dummy has none)."""
    if not spec.end_stops:
        return None
    stops = builder.AddNamedSystem("joint_end_stops", JointEndStops(plant, spec, instance))
    builder.Connect(plant.get_state_output_port(), stops.get_input_port())
    builder.Connect(stops.get_output_port(), plant.get_applied_generalized_force_input_port())
    return stops
