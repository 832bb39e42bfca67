"""Where the bag pushes the occupant: the panels' contact force on each body region."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ExternallyAppliedSpatialForce, MultibodyPlant
from pydrake.systems.framework import Context, LeafSystem

from oopdrake.bag.membrane import BagHandles
from oopdrake.bag.panel_contacts import Patches
from oopdrake.occupant.dummies.regions import REGIONS, body_region


class BagLoadOnOccupant(LeafSystem):
    """The panels' patches and the lobe forces → the bag's force on each occupant region along
    the deployment axis.

    Inputs: ``panel_contacts`` (:class:`oopdrake.bag.panel_contacts.PanelContacts`), optional
    ``lobe_forces`` (the side-wall lobes' push,
    :class:`oopdrake.bag.spill.SideWallSpill`). Output: ``loads_n`` (one entry per region of
    :data:`oopdrake.occupant.dummies.regions.REGIONS`, N, positive when the bag pushes the
    occupant away from the module), summed over the hydroelastic patches between a panel and
    a body of the occupant's model instance and the lobes' pushes on those bodies.
    """

    CHANNELS = tuple(f"bag_load_{r}_n" for r in REGIONS)

    def __init__(self, plant: MultibodyPlant, handles: BagHandles, occupant_instance,
                 deployment_axis_W: np.ndarray) -> None:
        super().__init__()
        self._axis = np.array(deployment_axis_W, dtype=float)  # copy: may view a temporary
        self._region_of: dict = {}
        self._region_of_body: dict[int, int] = {}
        for index in plant.GetBodyIndices(occupant_instance):
            body = plant.get_body(index)
            slot = REGIONS.index(body_region(body.name()))
            self._region_of_body[int(index)] = slot
            for gid in plant.GetCollisionGeometriesForBody(body):
                self._region_of[gid] = slot
        self._contact = self.DeclareAbstractInputPort("panel_contacts",
                                                      AbstractValue.Make(Patches()))
        self._lobes = self.DeclareAbstractInputPort(
            "lobe_forces", AbstractValue.Make([ExternallyAppliedSpatialForce()]))
        self.DeclareVectorOutputPort("loads_n", len(REGIONS), self._calc)

    def _calc(self, context: Context, output) -> None:
        loads = np.zeros(len(REGIONS))
        if self._contact.HasValue(context):
            patches = self._contact.Eval(context)
            region_of, axis = self._region_of, self._axis
            for other, force in zip(patches.other, patches.force_on_panel_W, strict=True):
                slot = region_of.get(other)
                if slot is not None:  # the panel pushes the occupant with −force
                    loads[slot] -= float(force @ axis)
        if self._lobes.HasValue(context):
            for force in self._lobes.Eval(context):
                slot = self._region_of_body.get(int(force.body_index))
                if slot is not None:
                    loads[slot] += float(force.F_Bq_W.translational() @ self._axis)
        output.SetFromVector(loads)


def load_metrics(channels, fire_time_s: float) -> dict[str, float]:
    """Peak force (N) and impulse (N·s) of the bag on each occupant region after firing."""
    t = channels["time_s"].to_numpy()
    keep = t >= fire_time_s - 1e-12
    if keep.sum() < 2:
        return {}
    dt = float(np.median(np.diff(t[keep])))
    out: dict[str, float] = {}
    for region, name in zip(REGIONS, BagLoadOnOccupant.CHANNELS, strict=True):
        f = np.clip(channels[name].to_numpy()[keep], 0.0, None)
        out[f"bag_peak_load_{region}_n"] = float(f.max())
        out[f"bag_impulse_{region}_ns"] = float(f.sum() * dt)
    return out
