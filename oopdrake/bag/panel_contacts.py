"""The panels' contacts of one step, read out of the plant's contact results once.

Reading a hydroelastic contact from Python costs several microseconds (its info, its surface,
the two geometry ids), and a deployed bag has 100–150 contact surfaces on an occupant. The bag
geometry (blocked fabric) and the occupant load (force per body region) both need the panels'
patches, so :class:`PanelContacts` reads them once a step and hands both the same
:class:`Patches`, in the contact results' order (so their sums are the ones each made before).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import Context, LeafSystem


@dataclass(frozen=True)
class Patches:
    """The panels' hydroelastic patches (one entry each, in the contact results' order) and
    the panels in point contact."""

    #: Panel index of each patch.
    panel: list[int] = field(default_factory=list)
    #: The other geometry of each patch (a GeometryId).
    other: list = field(default_factory=list)
    #: Patch area, m².
    area_m2: list[float] = field(default_factory=list)
    #: Contact force on the panel's body, world frame, N (3-vectors).
    force_on_panel_W: list[np.ndarray] = field(default_factory=list)
    #: Panels in a point contact (a rigid panel on a rigid obstacle: no patch).
    point_panels: list[int] = field(default_factory=list)


class PanelContacts(LeafSystem):
    """Contact results → :class:`Patches` of the bag's panels (abstract output ``patches``;
    none while the input is unconnected)."""

    def __init__(self, geometry_ids, body_indices) -> None:
        """``geometry_ids``, ``body_indices``: each panel's collision geometry and body, in
        panel order."""
        super().__init__()
        self._panel_of_geometry = {gid: i for i, gid in enumerate(geometry_ids)}
        self._panel_of_body = {b: i for i, b in enumerate(body_indices)}
        self._contact = self.DeclareAbstractInputPort("contact_results",
                                                      AbstractValue.Make(ContactResults()))
        self.DeclareAbstractOutputPort("patches", lambda: AbstractValue.Make(Patches()),
                                       self._calc,
                                       prerequisites_of_calc={self.input_port_ticket(
                                           self._contact.get_index())})

    def _calc(self, context: Context, value) -> None:
        if not self._contact.HasValue(context):
            value.set_value(Patches())
            return
        results = self._contact.Eval(context)
        lookup = self._panel_of_geometry
        out = Patches()
        for k in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(k)
            surface = info.contact_surface()
            m, n = surface.id_M(), surface.id_N()
            panel = lookup.get(m)
            if panel is not None:  # F_Ac_W acts on M's body
                other, force = n, info.F_Ac_W().translational()
            else:
                panel = lookup.get(n)
                if panel is None:
                    continue
                other, force = m, -info.F_Ac_W().translational()
            out.panel.append(panel)
            out.other.append(other)
            out.area_m2.append(surface.total_area())
            out.force_on_panel_W.append(force)
        bodies = self._panel_of_body
        for k in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(k)
            panel = bodies.get(info.bodyA_index(), bodies.get(info.bodyB_index()))
            if panel is not None:
                out.point_panels.append(panel)
        value.set_value(out)
