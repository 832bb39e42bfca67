"""Meshcat view of the side-wall lobes: one box per open lobe, in the live view and the replay.

The lobes are gas volume, not bodies, so the scene graph does not draw them. Each is shown as a
box on the mount beyond its footprint edge: as thick as its edge panel's depth q, as long as
its edge, and as wide as its cross-section over q (φ·ḡ/q, ḡ its mean section), so its volume is
the lobe's.
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import Box, Meshcat, Rgba
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import Context, EventStatus, LeafSystem

from oopdrake.bag.layout import BagLayout
from oopdrake.bag.spill import SpillGeometry

LOBE_COLOR = Rgba(0.95, 0.85, 0.6, 0.9)
PREFIX = "/lobes"


def segment_edges(layout: BagLayout) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Midpoint (n, 2) m of each boundary segment's footprint edge, its length (n) m and its
    outward normal (n, 2), in the module x–y plane."""
    panel, edge, normal = layout.boundary_segments()
    half = 0.5 * np.array([layout.panel_width_m, layout.panel_height_m])
    return layout.panel_centres_m()[panel] + normal * half, edge, normal


def lobe_boxes(edges: tuple[np.ndarray, np.ndarray, np.ndarray], spill: SpillGeometry,
               state: np.ndarray, q_m: np.ndarray, section: np.ndarray | None = None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each lobe's box in the module frame, from :func:`segment_edges`: centre (n, 3) m, size
    (n, 3) m as (outward width, edge length, depth), outward normal (n, 2); shut lobes have
    zero width. ``section``: the spill's section output (every lobe its edge's stadium
    without it)."""
    edge_mid, edge, normal = edges
    width = spill.mean_width_m(state, q_m, section)
    depth = np.maximum(q_m[spill.panel], 0.0)
    centre = np.column_stack([edge_mid + 0.5 * width[:, None] * normal, 0.5 * depth])
    return centre, np.column_stack([width, edge, depth]), normal


class LobeView(LeafSystem):
    """Publishes the lobes' boxes to Meshcat every ``period_s`` (recorded when recording).

    Inputs: ``panel_state`` (2n), ``spill_state``, ``spill_section`` (the lobes' sections).
    ``X_WM``: the module frame in the world.
    """

    def __init__(self, meshcat: Meshcat, layout: BagLayout, spill: SpillGeometry,
                 X_WM: RigidTransform, period_s: float) -> None:
        super().__init__()
        self._meshcat = meshcat
        self._n_panels = layout.n_panels
        self._edges = segment_edges(layout)  # fixed: the footprint does not move in M
        self._spill = spill
        self._X_WM = X_WM
        self._panels = self.DeclareVectorInputPort("panel_state", 2 * layout.n_panels)
        self._lobes = self.DeclareVectorInputPort("spill_state", spill.state_size)
        self._section = self.DeclareVectorInputPort("spill_section", 3 * spill.n_samples)
        for k in range(spill.n):
            # The pose goes on the node, the size on its child (a node's pose would reset the
            # scale of its own object).
            meshcat.SetObject(f"{PREFIX}/{k}/box", Box(1.0, 1.0, 1.0), LOBE_COLOR)
            meshcat.SetProperty(f"{PREFIX}/{k}", "visible", False)
        self.DeclarePeriodicPublishEvent(period_s, 0.0, self._publish)
        self.DeclareForcedPublishEvent(self._publish)

    def _publish(self, context: Context) -> EventStatus:
        q = self._panels.Eval(context)[: self._n_panels]
        section = self._section.Eval(context) if self._section.HasValue(context) else None
        centres, sizes, normals = lobe_boxes(self._edges, self._spill,
                                             self._lobes.Eval(context), q, section)
        t = context.get_time()
        for k, (centre, size, (nx, ny)) in enumerate(zip(centres, sizes, normals, strict=True)):
            path = f"{PREFIX}/{k}"
            shown = bool(size[0] > 1e-4 and size[2] > 1e-4)
            self._meshcat.SetProperty(path, "visible", shown, t)
            if not shown:
                continue
            # Box axes: x outward, y along the edge, z the deployment axis.
            R = RotationMatrix(np.array([[nx, -ny, 0.0], [ny, nx, 0.0], [0.0, 0.0, 1.0]]))
            self._meshcat.SetTransform(path, self._X_WM @ RigidTransform(R, centre), t)
            self._meshcat.SetProperty(f"{path}/box", "scale", [float(x) for x in size], t)
        return EventStatus.Succeeded()
