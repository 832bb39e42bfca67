"""The face tension past the explicit step's limit, as compliant constraints the solver treats
implicitly (issue "Speed", lever 2).

:class:`oopdrake.bag.membrane.MembraneLoad` applies the face's Laplace tension T = Δp·R between
neighbouring panels at the start of each plant step, explicitly; that is stable only up to
:func:`oopdrake.bag.membrane.stable_face_tension_n_per_m` of the step (at 1e-4 s about 270 kPa
gauge with the default grid, at 5e-5 s above 1.2 MPa). Past it the excess T_x goes here: between
each neighbouring pair (i, j) a compliant Drake distance constraint whose two points differ only
along the deployment axis (P on panel i at the middle of the shared edge, Q on panel j at the
same place and ``free_length_m`` further out), so its length is free_length + q_j − q_i at any
travel and its force is exactly the linear spring k·(q_j − q_i) with k = T_x·l / h (l the shared
edge, h the centre distance): the small-slope part of the face's pull T·l·Δq / √(h² + Δq²).
The rest of that pull, T_x·l·Δq·(1/√(h² + Δq²) − 1/h), softens it at large slopes and stays
explicit: its stiffness is never positive and never more than k in size, so the step stays
stable. SAP (Drake's discrete solver for the "sap", "similar" and "lagged" approximations)
treats a compliant constraint implicitly; the stiffness is a parameter of the plant's context,
set between steps by :func:`install_tension_monitor` from the gas pressure the next step's
explicit load also uses.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import (
    DiscreteContactApproximation,
    DistanceConstraintParams,
    MultibodyPlant,
)
from pydrake.systems.framework import Context, EventStatus

from oopdrake.bag.layout import BagLayout

#: Smallest stiffness written, N/m (Drake's parameters must be > 0; an idle constraint is also
#: inactive, out of the solver's problem, once :func:`install_tension_monitor` has run).
_IDLE_STIFFNESS_N_PER_M = 1e-9


def implicit_tension_supported(plant: MultibodyPlant) -> bool:
    """Whether the plant's solver treats compliant constraints implicitly (a discrete SAP-family
    plant)."""
    return plant.time_step() > 0.0 and (plant.get_discrete_contact_approximation()
                                        != DiscreteContactApproximation.kTamsi)


@dataclass
class TensionConstraints:
    """One axial distance constraint per neighbouring panel pair (layout order of
    :meth:`BagLayout.neighbour_pairs`) and what its parameters are made of."""

    ids: list
    params: list[tuple]  # (body index i, p_P, body index j, p_Q) per pair
    stiffness_per_tension_m: np.ndarray  # k / T = l / h per pair (N/m per N/m)
    free_length_m: float

    @classmethod
    def add(cls, plant: MultibodyPlant, layout: BagLayout, bodies: list) -> TensionConstraints:
        """Add the constraints between the layout's panel bodies (before Finalize)."""
        ii, jj, edge = layout.neighbour_pairs()
        centres = layout.panel_centres_m()
        span = np.linalg.norm(centres[jj] - centres[ii], axis=1)
        # Longer than any travel difference, so the constraint's length never goes through 0.
        free = 2.0 * layout.strap_length_m + 0.1
        ids, params = [], []
        for i, j in zip(ii, jj, strict=True):
            mid = 0.5 * (centres[i] + centres[j])
            p_P = np.array([mid[0] - centres[i][0], mid[1] - centres[i][1], 0.0])
            p_Q = np.array([mid[0] - centres[j][0], mid[1] - centres[j][1], free])
            ids.append(plant.AddDistanceConstraint(bodies[i], p_P, bodies[j], p_Q, free,
                                                   _IDLE_STIFFNESS_N_PER_M, 0.0))
            params.append((bodies[i].index(), p_P, bodies[j].index(), p_Q))
        return cls(ids, params, edge / span, free)

    def set_tension(self, plant: MultibodyPlant, context: Context,
                    tension_n_per_m: float) -> None:
        """Write T_x into every constraint's stiffness in the plant's ``context``."""
        for cid, (a, p_P, b, p_Q), k_per_t in zip(self.ids, self.params,
                                                  self.stiffness_per_tension_m, strict=True):
            plant.SetDistanceConstraintParams(
                context, cid, DistanceConstraintParams(
                    a, p_P, b, p_Q, self.free_length_m,
                    max(tension_n_per_m * k_per_t, _IDLE_STIFFNESS_N_PER_M), 0.0))

    def set_active(self, plant: MultibodyPlant, context: Context, active: bool) -> None:
        """Put every constraint into the solver's problem, or take it out (idle)."""
        for cid in self.ids:
            plant.SetConstraintActiveStatus(context, cid, active)


def install_tension_monitor(simulator, plant: MultibodyPlant, constraints: TensionConstraints,
                            gas, load) -> None:
    """Keep the constraints' stiffness at the implicit part of the face tension between steps.

    Drake's monitor runs after every step (and at Initialize) with the diagram's context; the
    gas pressure it reads is the one the next step's explicit load uses
    (:meth:`~oopdrake.bag.membrane.MembraneLoad.implicit_tension_n_per_m`). The parameters
    are written only while that tension is above zero; the constraints enter the solver's
    problem when it rises above zero and leave it when it falls back.
    pydrake hands the monitor the diagram's context itself; its parameters are set through the
    context's own API, which invalidates what depends on them. A caller's own monitor goes
    after it (:func:`oopdrake.simulate.add_monitor`).
    """
    root = simulator.get_context()
    pressure = gas.GetOutputPort("pressure_pa")
    # A fresh context starts with every constraint idle.
    constraints.set_active(plant, plant.GetMyMutableContextFromRoot(root), False)
    state = {"active": False}

    def monitor(context: Context) -> EventStatus:
        tension = load.implicit_tension_n_per_m(float(pressure.Eval(
            gas.GetMyContextFromRoot(context))[0]))
        active = tension > 0.0
        if active or state["active"]:
            plant_context = plant.GetMyMutableContextFromRoot(context)
            if active:
                constraints.set_tension(plant, plant_context, tension)
            if active != state["active"]:
                constraints.set_active(plant, plant_context, active)
                state["active"] = active
        return EventStatus.Succeeded()

    simulator.set_monitor(monitor)
