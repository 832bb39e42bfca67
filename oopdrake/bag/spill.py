"""Side-wall spill: a blocked bag spreads sideways, between its mount and the obstacle.

The panel column (``oopdrake.bag.layout``) has side walls of fabric one strap length L high
between the module's footprint edge and the face edge. Where the face edge is held at a depth
q < L by an obstacle, L − q of that wall is slack, and the gas pushes it out sideways into a
lobe lying flat on the mount behind and on the obstacle in front, closed by a round rim: a
"stadium" q thick, its flat part f wide and its rim a half circle of diameter q. The fabric
fixes the open lobe: 2·f + π·q/2 = L (out along the obstacle, round the rim, back along the
mount), so per unit length of footprint edge an open lobe holds

    g(q) = q·L/2 − π·q²/8          (q ≤ q* = 2L/π, where the flat part has run out),

and g'(q) = f: the gas pushes the obstacle with Δp times the flat part, the lobe's contact.
Past q* the wall is less than a half circle; g falls to 0 at q = L along a parabola with
g'(q*) = 0 (an assumption in place of the circular segment, whose slope is unbounded at L).
The strap length thus sets how far a blocked bag spreads round the occupant, and with it the
volume and the pressure.

One lobe per boundary edge of each boundary panel (a segment), open by a fraction φ ∈ [0, c].
The cap c is the share of the segment's edge that an obstacle holds back: the edge is tested
at points 2 mm apart along the footprint edge, at the face (its edge panel's depth q), and a
point is held once the obstacle in front of it comes within a gate W of the face edge along
the deployment axis (``HOLD_GATE_M``): the fabric there is about to be stopped short of its
strap, so its side wall goes slack. The test is each point's own, whatever the panel grid: a
coarse edge panel touched at one end does not open its whole edge, and a body that stands in
front of the edge beyond where a coarse panel first touches it opens the lobe there too. A
free bag never spills (nothing comes within W of its face), and a held point stays held (an
open lobe is a pressurised volume until the fabric draws it shut, q → L, whether or not the
obstacle still holds it); the calibrated form, the 3.44 L column, holds until the bag meets
an obstacle.

A held point's lobe lies in the gap from the mount to the obstacle in front of it (d, cast
along the axis from the footprint edge): it is t = min(d, q*) thick, but holds no more than
its face edge's stadium allows, g_k = min(g(t), g(q)), so it still shuts as the edge reaches
its strap. A segment's lobe is V = l·φ·ḡ, ḡ the mean of g_k over its held points. Its
pressure loads are those of the volume it encloses (virtual work), so the gas energy balance
holds: Δp·l·ḡ on φ; where g(t) limits a point, Δp·∂V/∂d on the obstacle's body at the point's
foot, along the axis (the lobe lying flat on the body pushes it there, with its flat part);
where g(q) limits it, Δp·∂V/∂q on the edge panel's travel, which the edge panel's contact
carries into the obstacle. dV/dt holds the feet's axial velocities as well as the panels'.
The lobe's moving fabric is its side-wall strip, μ·l·L, swinging out over L/2. Assumptions
and their reasons are in ``models/README.md`` (section "Airbag: side-wall spill").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Box, Capsule, Ellipsoid, QueryObject, Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialForce, SpatialVelocity
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import (
    BasicVector,
    Context,
    EventStatus,
    LeafSystem,
    ValueProducer,
)

from oopdrake.bag.layout import BagLayout
from oopdrake.bag.raycast import (
    box_entry,
    box_hits,
    capsule_entry,
    capsule_hits,
    ellipsoid_entry,
    ellipsoid_hits,
)
from oopdrake.errors import UserError

#: Default spacing of the points along the footprint edge at which the spill tests whether an
#: obstacle holds the edge, m (numerical choice: 2 mm, a tenth of the smallest body radius the
#: bag meets; independent of the panel grid; 1 and 4 mm move the 3yo's metrics by < 0.6 %).
EDGE_SAMPLE_SPACING_M = 0.002
#: A ray from an edge point is held when it comes this close to an obstacle, m. Rays are cast
#: in closed form on boxes, capsules, ellipsoids and spheres (:mod:`oopdrake.bag.raycast`).
RAY_HIT_TOLERANCE_M = 0.5e-3
#: An edge point is held once the obstacle in front of it is this close to the face edge, m
#: (see the module docstring and ``models/README.md``).
HOLD_GATE_M = 0.01


def obstacle_primitive(shape) -> tuple | None:
    """(closed-form ray test, its shape parameters, the radius m of a sphere round the shape's
    origin that holds it grown by the ray hit tolerance, with as much again for margin) for a
    shape :mod:`oopdrake.bag.raycast` handles, else None."""
    margin = 2.0 * RAY_HIT_TOLERANCE_M
    if isinstance(shape, Capsule):
        return (capsule_hits, (shape.radius(), 0.5 * shape.length()),
                shape.radius() + 0.5 * shape.length() + margin)
    if isinstance(shape, Box):
        half = 0.5 * np.array([shape.width(), shape.depth(), shape.height()])
        return box_hits, (half,), float(np.linalg.norm(half)) + margin
    if isinstance(shape, Ellipsoid):
        axes = np.array([shape.a(), shape.b(), shape.c()])
        return ellipsoid_hits, (axes,), float(axes.max()) + margin
    if isinstance(shape, Sphere):
        return ellipsoid_hits, (np.full(3, shape.radius()),), shape.radius() + margin
    return None


def lobe_area_m2_per_m(q_m: np.ndarray, strap_length_m: float) -> np.ndarray:
    """Cross-section g(q) of an open lobe per unit edge length, m² / m (see module docstring)."""
    big_l = strap_length_m
    q_star = 2.0 * big_l / math.pi
    q = np.clip(np.asarray(q_m, dtype=float), 0.0, big_l)
    stadium = 0.5 * q * big_l - math.pi * q * q / 8.0
    g_star = big_l * big_l / (2.0 * math.pi)
    past = g_star * (1.0 - ((q - q_star) / (big_l - q_star)) ** 2)
    return np.where(q <= q_star, stadium, past)


def lobe_contact_width_m(q_m: np.ndarray, strap_length_m: float) -> np.ndarray:
    """g'(q), m: the flat part of an open lobe below q* (its contact), negative past q*."""
    big_l = strap_length_m
    q_star = 2.0 * big_l / math.pi
    q_raw = np.asarray(q_m, dtype=float)
    q = np.clip(q_raw, 0.0, big_l)
    stadium = 0.5 * big_l - 0.25 * math.pi * q
    g_star = big_l * big_l / (2.0 * math.pi)
    past = -2.0 * g_star * (q - q_star) / (big_l - q_star) ** 2
    slope = np.where(q <= q_star, stadium, past)
    return np.where((q_raw < 0.0) | (q_raw > big_l), 0.0, slope)


_ENTRY = {capsule_hits: capsule_entry, box_hits: box_entry, ellipsoid_hits: ellipsoid_entry}


def entry_primitives(primitives, body_of_geometry: dict) -> list:
    """The spill's (geometry id, hit test, parameters, radius) with entry functions and the
    body index of each geometry."""
    return [(gid, _ENTRY[test], params, radius, int(body_of_geometry[gid]))
            for gid, test, params, radius in primitives]


def rays_in_obstacle_frames(query: QueryObject, starts_W: np.ndarray, ends_W: np.ndarray,
                            axis_W: np.ndarray, prims, cull: bool = True):
    """For each obstacle of ``prims`` (tuples of geometry id first, bounding radius m fourth)
    whose bounding sphere reaches the box round the rays' segments (every one without
    ``cull``): its index in ``prims``, the rays' starts and the axis in its frame."""
    lo = np.minimum(starts_W.min(axis=0, initial=np.inf), ends_W.min(axis=0, initial=np.inf))
    hi = np.maximum(starts_W.max(axis=0, initial=-np.inf), ends_W.max(axis=0, initial=-np.inf))
    for k, prim in enumerate(prims):
        X_WG = query.GetPoseInWorld(prim[0])
        p_WG = X_WG.translation()
        if cull and np.linalg.norm(p_WG - np.clip(p_WG, lo, hi)) > prim[3]:
            continue
        R = X_WG.rotation().matrix()
        yield k, (starts_W - p_WG[None, :]) @ R, R.T @ axis_W  # rows: R_GW·(p − p_WG)


def cast_rays(query: QueryObject, starts_W: np.ndarray, axis_W: np.ndarray, reach_m: float,
              prims) -> tuple[np.ndarray, np.ndarray]:
    """(entry distance m, inf for none within ``reach_m``; body index int, −1 for none) of
    rays from ``starts_W`` along ``axis_W`` on the obstacles ``prims`` (geometry id, entry
    function, parameters, bounding radius, body index)."""
    best = np.full(len(starts_W), np.inf)
    body = np.full(len(starts_W), -1)
    if len(starts_W) == 0:
        return best, body
    for k, p_G, d_G in rays_in_obstacle_frames(query, starts_W, starts_W + reach_m * axis_W,
                                               axis_W, prims):
        _, entry, params, _, b = prims[k]
        t = entry(p_G, d_G, *params, 0.0)
        closer = t < best
        best = np.where(closer, t, best)
        body = np.where(closer, b, body)
    best = np.where(best <= reach_m, best, np.inf)
    return best, np.where(np.isfinite(best), body, -1)


def forces_on_bodies(body_index: dict, bodies: np.ndarray, points_W: np.ndarray,
                     push_n: np.ndarray, axis_W: np.ndarray, poses) -> list:
    """One ExternallyAppliedSpatialForce per body: pushes ``push_n`` along the axis at
    ``points_W`` on ``bodies`` (int indices), summed about each body's origin."""
    forces = []
    for i in np.unique(bodies):
        sel = bodies == i
        f = push_n[sel].sum() * axis_W
        r = points_W[sel] - poses[int(i)].translation()[None, :]
        tau = np.cross(r, push_n[sel][:, None] * axis_W[None, :]).sum(axis=0)
        force = ExternallyAppliedSpatialForce()
        force.body_index = body_index[int(i)]
        force.p_BoBq_B = np.zeros(3)
        force.F_Bq_W = SpatialForce(tau, f)
        forces.append(force)
    return forces


@dataclass(frozen=True)
class SpillGeometry:
    """The lobes of a layout: edge panel, edge length and moving mass of each segment."""

    #: Index of the boundary panel each segment belongs to.
    panel: np.ndarray
    #: Length l of the footprint edge the segment covers, m.
    edge_m: np.ndarray
    #: Moving fabric mass of each lobe, kg (its side-wall strip, areal density · l · L).
    mass_kg: np.ndarray
    #: Strap length L = the side walls' height, m.
    strap_length_m: float
    #: Number of panels of the layout (the length of a per-panel vector).
    n_panels: int
    #: Points along the footprint edge (S, 2), m in the module x–y plane, at which an
    #: obstacle's cover of the edge is tested, and the segment each belongs to (S).
    sample_xy_m: np.ndarray
    sample_segment: np.ndarray
    #: Outward unit normal (n, 2) of each segment's footprint edge in the module x–y plane:
    #: the direction a lobe's flat part runs out from its edge.
    segment_normal_xy: np.ndarray
    #: Whether lobes may open at all (False keeps the plain column).
    enabled: bool = True

    @classmethod
    def of(cls, layout: BagLayout, areal_density_kg_per_m2: float, enabled: bool = True,
           edge_spacing_m: float = EDGE_SAMPLE_SPACING_M) -> SpillGeometry:
        """The segments of a layout's footprint boundary, with edge points at most
        ``edge_spacing_m`` apart."""
        panel, edge, normal = layout.boundary_segments()
        mass = areal_density_kg_per_m2 * edge * layout.strap_length_m
        half = 0.5 * np.array([layout.panel_width_m, layout.panel_height_m])
        mid = layout.panel_centres_m()[panel] + normal * half
        tangent = np.column_stack([-normal[:, 1], normal[:, 0]])
        xy, seg = [], []
        for k in range(len(panel)):
            m = max(1, math.ceil(edge[k] / edge_spacing_m - 1e-9))
            s = ((np.arange(m) + 0.5) / m - 0.5) * edge[k]
            xy.append(mid[k] + s[:, None] * tangent[k])
            seg.append(np.full(m, k))
        return cls(panel, edge, mass, layout.strap_length_m, layout.n_panels,
                   np.concatenate(xy), np.concatenate(seg), normal, enabled)

    def sample_share(self, inside: np.ndarray) -> np.ndarray:
        """Share of each segment's sample points flagged in ``inside`` (S), –."""
        hits = np.bincount(self.sample_segment, weights=inside.astype(float), minlength=self.n)
        return hits / np.bincount(self.sample_segment, minlength=self.n)

    @property
    def n(self) -> int:
        """Number of segments."""
        return len(self.panel)

    @property
    def n_samples(self) -> int:
        """Number of edge sample points."""
        return len(self.sample_segment)

    @property
    def state_size(self) -> int:
        """Length of the state vector: opening φ, its rate and its cap c per segment, then
        whether each edge sample point has been held back (0 or 1)."""
        return 3 * self.n + self.n_samples

    def split(self, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The state vector's opening φ (–) and its rate (1/s) per segment."""
        return state[: self.n], state[self.n: 2 * self.n]

    def cap(self, state: np.ndarray) -> np.ndarray:
        """The largest opening each lobe may reach, c ∈ [0, 1] (see the module docstring)."""
        return state[2 * self.n: 3 * self.n]

    def held(self, state: np.ndarray) -> np.ndarray:
        """Whether each edge sample point has been held back by an obstacle (S, bool)."""
        return state[3 * self.n:] > 0.5

    def _g(self, q_m: np.ndarray) -> np.ndarray:
        return lobe_area_m2_per_m(q_m[self.panel], self.strap_length_m)

    def _dg(self, q_m: np.ndarray) -> np.ndarray:
        return lobe_contact_width_m(q_m[self.panel], self.strap_length_m)

    def sections(self, state: np.ndarray, q_m: np.ndarray, gap_m: np.ndarray | None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Per segment the mean cross-section ḡ over its held points (m²/m); per edge point
        its weight 1/n_held (0 where not held), whether its lobe is body-limited, and its
        thickness t = min(gap, q*) (m).

        With ``gap_m`` (the distance from the mount to the obstacle in front of each edge
        point along the axis, inf for none) a held point's lobe fills the gap it lies in,
        g(min(gap, q*)), but no more than its face edge's stadium g(q) allows (so it still
        shuts as the edge reaches its strap); without it every lobe is g(q) (body-limited
        nowhere).
        """
        g_edge = self._g(q_m)
        if gap_m is None:
            none = np.zeros(self.n_samples)
            return g_edge, none, none.astype(bool), none
        held = self.held(state)
        n_held = np.bincount(self.sample_segment, weights=held.astype(float), minlength=self.n)
        weight = np.where(held, 1.0 / np.maximum(n_held[self.sample_segment], 1.0), 0.0)
        q_star = 2.0 * self.strap_length_m / math.pi
        t = np.minimum(gap_m, q_star)
        g_body = lobe_area_m2_per_m(t, self.strap_length_m)
        g_edge_k = g_edge[self.sample_segment]
        body = held & (g_body < g_edge_k)
        g_k = np.where(body, g_body, g_edge_k)
        mean = np.bincount(self.sample_segment, weights=weight * g_k, minlength=self.n)
        return np.where(n_held > 0, mean, g_edge), weight, body, t

    def volume_m3(self, state: np.ndarray, q_m: np.ndarray,
                  gap_m: np.ndarray | None = None) -> float:
        """Gas volume of all lobes, Σ l·φ·ḡ, m³ (ḡ = g(q) without ``gap_m``)."""
        phi, _ = self.split(state)
        g_bar, _, _, _ = self.sections(state, q_m, gap_m)
        return float(np.sum(self.edge_m * phi * g_bar))

    def foot_push_m2(self, state: np.ndarray, q_m: np.ndarray, gap_m: np.ndarray
                     ) -> np.ndarray:
        """∂V/∂gap at each edge point, m² (× gauge pressure = the lobe's push on the obstacle
        at the point's foot, along the axis); 0 where the lobe is edge-limited."""
        _, weight, body, t = self.sections(state, q_m, gap_m)
        return self._foot_push(self.split(state)[0], weight, body, t)

    def _foot_push(self, phi: np.ndarray, weight: np.ndarray, body: np.ndarray,
                   t: np.ndarray) -> np.ndarray:
        """:meth:`foot_push_m2` from the openings and :meth:`sections`' per-point terms."""
        dg = lobe_contact_width_m(t, self.strap_length_m)
        seg = self.sample_segment
        return np.where(body, (self.edge_m * phi)[seg] * weight * np.maximum(dg, 0.0), 0.0)

    def mean_width_m(self, state: np.ndarray, q_m: np.ndarray) -> np.ndarray:
        """Each lobe's cross-section over its thickness, φ·g(q)/q, m (0 where shut)."""
        phi, _ = self.split(state)
        q = q_m[self.panel]
        return np.where(q > 0.0, phi * self._g(q_m) / np.maximum(q, 1e-9), 0.0)

    def _edge_share(self, weight: np.ndarray, body: np.ndarray) -> np.ndarray:
        """Per segment the share of its held points whose lobe is edge-limited, from
        :meth:`sections`' weights and body-limited flags (1 where none is held, as without
        gaps)."""
        share = np.bincount(self.sample_segment, weights=weight * ~body, minlength=self.n)
        any_held = np.bincount(self.sample_segment, weights=weight > 0.0, minlength=self.n)
        return np.where(any_held > 0, share, 1.0)

    def contact_area_m2(self, state: np.ndarray, q_m: np.ndarray,
                        gap_m: np.ndarray | None = None) -> float:
        """Flat parts of the lobes, Σ l·φ·f, m²: where they press the obstacle and the mount."""
        phi, _ = self.split(state)
        _, weight, body, t = self.sections(state, q_m, gap_m)
        edge = np.sum(self.edge_m * phi * self._edge_share(weight, body)
                      * np.maximum(self._dg(q_m), 0.0))
        foot = 0.0 if gap_m is None else float(self._foot_push(phi, weight, body, t).sum())
        return float(edge) + foot

    def dvdt_m3_per_s(self, state: np.ndarray, q_m: np.ndarray, v_mps: np.ndarray,
                      gap_m: np.ndarray | None = None,
                      foot_rate_mps: np.ndarray | None = None) -> float:
        """Rate of the lobes' volume, m³/s: Σ l·(φ̇·ḡ + φ·∂ḡ/∂q·q̇) + Σ ∂V/∂gap·ġap."""
        phi, rate = self.split(state)
        g_bar, weight, body, t = self.sections(state, q_m, gap_m)
        share = self._edge_share(weight, body)
        out = float(np.sum(self.edge_m * (rate * g_bar
                                          + phi * share * self._dg(q_m) * v_mps[self.panel])))
        if gap_m is not None and foot_rate_mps is not None:
            out += float(self._foot_push(phi, weight, body, t) @ foot_rate_mps)
        return out

    def volume_gradient_m2(self, state: np.ndarray, q_m: np.ndarray,
                           gap_m: np.ndarray | None = None) -> np.ndarray:
        """∂V/∂q of the lobes for each panel's travel, m² (× gauge pressure = the load)."""
        phi, _ = self.split(state)
        out = np.zeros(self.n_panels)
        _, weight, body, _ = self.sections(state, q_m, gap_m)
        np.add.at(out, self.panel,
                  self.edge_m * phi * self._edge_share(weight, body) * self._dg(q_m))
        return out

    def step(self, state: np.ndarray, q_m: np.ndarray, held_now: np.ndarray,
             gauge_pa: float, dt_s: float, gap_m: np.ndarray | None = None) -> np.ndarray:
        """The state one period on (semi-implicit Euler, inelastic at shut and at the cap).

        ``held_now``: the edge sample points an obstacle holds back now (S, bool); once held a
        point stays held, and the share of its segment's points held is the cap.
        """
        phi, rate = self.split(state)
        held = self.held(state)
        if self.enabled:
            held = held | np.asarray(held_now, dtype=bool)
        cap = self.sample_share(held)
        gate = cap > 0.0
        # Generalised force on φ over the lobe's inertia m·(L/2)² (it swings out over L/2).
        inertia = self.mass_kg * (0.5 * self.strap_length_m) ** 2
        drive = gauge_pa * self.edge_m * self.sections(state, q_m, gap_m)[0]
        rate = np.where(gate, rate + dt_s * drive / inertia, 0.0)
        phi_next = phi + dt_s * rate
        stopped = (phi_next >= cap) | (phi_next <= 0.0)
        return np.concatenate([np.clip(phi_next, 0.0, cap), np.where(stopped, 0.0, rate), cap,
                               held.astype(float)])


class SideWallSpill(LeafSystem):
    """The lobes' state, advanced once per plant step, and their push on the obstacles (see
    the module docstring).

    Inputs: ``pressure_pa`` (absolute), ``panel_state`` (2n), ``geometry_query`` (the scene
    graph's query object), ``body_poses`` and ``body_spatial_velocities`` (the plant's).
    Outputs: ``state`` (per segment the opening φ, its rate 1/s and its cap, then per edge
    point whether it is held: :attr:`SpillGeometry.state_size`), ``gap_m`` (per edge point
    the distance from the mount to the obstacle in front, inf where not held or clear) and
    ``foot_rate_mps`` (its rate) for :class:`oopdrake.bag.membrane.BagGeometry` and
    :class:`oopdrake.bag.membrane.MembraneLoad`; ``lobe_forces`` (the lobes' push on the
    obstacles' bodies) for the plant's applied spatial force input.

    ``X_WM``: the module frame in the world (fixed). Each edge point not yet held is tested
    every period at the face (its edge panel's depth q): it is held once a ray from it along
    the deployment axis comes within ``gate_m`` of an obstacle (any geometry but
    ``ignored_geometry_ids``, the bag's panels and its mount). ``obstacles`` ({geometry id:
    shape} of the scene's other proximity geometries, every one a box, capsule, ellipsoid or
    sphere, so that rays are cast in closed form) and ``body_of_geometry`` ({geometry id: body
    index}) name what the lobes meet and push.
    """

    def __init__(self, geometry: SpillGeometry, X_WM: RigidTransform, ignored_geometry_ids,
                 ambient_pressure_pa: float, period_s: float, obstacles: dict,
                 body_of_geometry: dict, gate_m: float = HOLD_GATE_M) -> None:
        super().__init__()
        self.geometry = geometry
        self._X_WM = X_WM
        self._axis = X_WM.rotation().col(2).copy()
        self._ignored = set(ignored_geometry_ids)
        self._gate = gate_m
        primitives = {gid: obstacle_primitive(shape) for gid, shape in obstacles.items()
                      if gid not in self._ignored}
        unsupported = sorted(str(type(obstacles[g]).__name__)
                             for g, test in primitives.items() if test is None)
        if unsupported:
            raise UserError(f"the bag's side-wall spill casts rays only on boxes, capsules, "
                            f"ellipsoids and spheres; the scene has {', '.join(unsupported)} "
                            "(set airbag.spill: none, or use those shapes)")
        #: (geometry id, ray test, parameters, bounding radius m) of every obstacle.
        self._primitives = [(gid, *test) for gid, test in primitives.items()]
        self._entry_prims = entry_primitives(self._primitives, body_of_geometry)
        self._body_index = {int(b): b for b in body_of_geometry.values()}
        self._starts_W = X_WM.multiply(np.column_stack(
            [geometry.sample_xy_m, np.zeros(geometry.n_samples)]).T).T
        self._p_amb = ambient_pressure_pa
        self._period = period_s
        n_panels = geometry.n_panels
        self._index = self.DeclareDiscreteState(BasicVector(np.zeros(geometry.state_size)))
        self.DeclarePeriodicDiscreteUpdateEvent(period_s, 0.0, self._update)
        self._pressure = self.DeclareVectorInputPort("pressure_pa", 1)
        self._panels = self.DeclareVectorInputPort("panel_state", 2 * n_panels)
        self._query = self.DeclareAbstractInputPort("geometry_query",
                                                    AbstractValue.Make(QueryObject()))
        self._poses = self.DeclareAbstractInputPort("body_poses",
                                                    AbstractValue.Make([RigidTransform()]))
        self._vels = self.DeclareAbstractInputPort("body_spatial_velocities",
                                                   AbstractValue.Make([SpatialVelocity()]))
        self.DeclareStateOutputPort("state", self._index)
        xd = {self.discrete_state_ticket(self._index)}
        query = {self.input_port_ticket(self._query.get_index())}
        self._gaps = self.DeclareCacheEntry(
            "gaps", ValueProducer(allocate=AbstractValue.Make((np.zeros(0), np.zeros(0))).Clone,
                                  calc=self._calc_gaps), prerequisites_of_calc=xd | query)
        self.DeclareVectorOutputPort(
            "gap_m", geometry.n_samples,
            lambda context, out: out.SetFromVector(self._gaps.Eval(context)[0]),
            prerequisites_of_calc=xd | query)
        kin = xd | query | {self.input_port_ticket(p.get_index())
                            for p in (self._poses, self._vels)}
        self.DeclareVectorOutputPort("foot_rate_mps", geometry.n_samples,
                                     self._calc_foot_rate, prerequisites_of_calc=kin)
        self.DeclareAbstractOutputPort(
            "lobe_forces", lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._calc_lobe_forces)

    def _calc_gaps(self, context: Context, value) -> None:
        """(gap m from the mount to the first obstacle in front of each held edge point, inf
        for none or not held; that obstacle's body index, −1 for none)."""
        g = self.geometry
        x = context.get_discrete_state(self._index).get_value()
        held = np.flatnonzero(g.held(x))
        gap = np.full(g.n_samples, np.inf)
        body = np.full(g.n_samples, -1)
        if len(held):
            t, b = cast_rays(self._query.Eval(context), self._starts_W[held], self._axis,
                             g.strap_length_m, self._entry_prims)
            gap[held], body[held] = t, b
        value.set_value((gap, body))

    def _feet(self, context: Context):
        gap, body = self._gaps.Eval(context)
        hit = np.flatnonzero(body >= 0)
        return gap, body, hit, self._starts_W[hit] + gap[hit, None] * self._axis[None, :]

    def _calc_foot_rate(self, context: Context, output) -> None:
        """Rate of each held point's gap: the obstacle's foot point velocity along the axis."""
        _, body, hit, feet = self._feet(context)
        out = np.zeros(self.geometry.n_samples)
        if len(hit):
            poses, vels = self._poses.Eval(context), self._vels.Eval(context)
            for i in np.unique(body[hit]):
                sel = body[hit] == i
                V = vels[int(i)]
                r = feet[sel] - poses[int(i)].translation()[None, :]
                v = V.translational()[None, :] + np.cross(V.rotational()[None, :], r)
                out[hit[sel]] = v @ self._axis
        output.SetFromVector(out)

    def _calc_lobe_forces(self, context: Context, output) -> None:
        """Δp·∂V/∂gap of each body-limited lobe point, along the axis at its foot."""
        g = self.geometry
        gap, body, hit, feet = self._feet(context)
        gauge = float(self._pressure.Eval(context)[0]) - self._p_amb
        forces = []
        if gauge > 0.0 and len(hit):
            x = context.get_discrete_state(self._index).get_value()
            q = self._panels.Eval(context)[: g.n_panels]
            push = gauge * g.foot_push_m2(x, q, gap)[hit]
            on = push > 0.0
            if on.any():
                forces = forces_on_bodies(self._body_index, body[hit][on], feet[on], push[on],
                                          self._axis, self._poses.Eval(context))
        output.set_value(forces)

    def flat_strips(self, context: Context, strips: int = 12, tolerance_m: float = 5e-3):
        """Where the body-limited lobes' flat parts lie (a diagnostic, not part of the model).

        For each held edge point whose lobe pushes a body at its foot (``body``, ``push_n``,
        its flat part ``flat_m``), ``strips`` rays cast along the axis from the mount at
        even steps over [0, f] out from the footprint edge: per strip, the obstacle's body
        (−1 for none), where the ray meets it (world, m) and whether it lies there, within
        the lobe's thickness t + ``tolerance_m``. The model puts the whole push on the body
        at the foot; the strips say where the flat part lies.
        """
        g = self.geometry
        gap, body, hit, _ = self._feet(context)
        gauge = float(self._pressure.Eval(context)[0]) - self._p_amb
        x = context.get_discrete_state(self._index).get_value()
        q = self._panels.Eval(context)[: g.n_panels]
        push = gauge * g.foot_push_m2(x, q, gap)[hit] if gauge > 0.0 else np.zeros(len(hit))
        idx = hit[push > 0.0]
        t = g.sections(x, q, gap)[3][idx]
        flat = np.maximum(lobe_contact_width_m(t, g.strap_length_m), 0.0)
        normal = g.segment_normal_xy[g.sample_segment[idx]]
        query = self._query.Eval(context)
        strip_body, strip_point, strip_lies = [], [], []
        for j in range(strips if len(idx) else 0):
            xy = g.sample_xy_m[idx] + ((j + 0.5) / strips * flat)[:, None] * normal
            starts = self._X_WM.multiply(np.column_stack([xy, np.zeros(len(idx))]).T).T
            d, b = cast_rays(query, starts, self._axis, g.strap_length_m, self._entry_prims)
            strip_body.append(b)
            strip_point.append(starts + np.where(np.isfinite(d), d, 0.0)[:, None] * self._axis)
            strip_lies.append((d <= t + tolerance_m) & (b >= 0))
        shape = (strips, len(idx))
        return {"body": body[idx], "push_n": push[push > 0.0], "flat_m": flat,
                "strip_body": np.array(strip_body, dtype=int).reshape(shape),
                "strip_point_W": np.array(strip_point).reshape(*shape, 3),
                "strip_lies": np.array(strip_lies, dtype=bool).reshape(shape)}

    def flat_cover(self, context: Context, strips: int = 12,
                   tolerance_m: float = 5e-3) -> dict[str, np.ndarray]:
        """:meth:`flat_strips` summed per pushing point: the shares of its flat part lying on
        the pushed body (``same_body_share``) and on any obstacle (``any_obstacle_share``)."""
        c = self.flat_strips(context, strips, tolerance_m)
        lies = c["strip_lies"]  # (strips, points): a mean over the strips, empty for none
        return {"body": c["body"], "push_n": c["push_n"], "flat_m": c["flat_m"],
                "same_body_share": (lies & (c["strip_body"] == c["body"][None, :])).mean(axis=0),
                "any_obstacle_share": lies.mean(axis=0)}

    def pushes_where_the_flat_lies(self, context: Context, strips: int = 8,
                                   tolerance_m: float = 5e-3) -> list:
        """A sensitivity experiment, not the model (``tools/lobe_cover.py
        --push-where-it-lies``): each pushing lobe's push split evenly over the strips of its
        flat part (:meth:`flat_strips`), each strip pushing the obstacle it lies on where the
        ray meets it and the strips past every outline pushing nothing. It is not the work
        of the lobes' volume (which still grows with the foot's gap under the strips that
        push nothing), so it says how far the answers move if the push lands where the flat
        part lies, not what a sound lobe gives."""
        c = self.flat_strips(context, strips, tolerance_m)
        lies = c["strip_lies"]
        if not lies.any():
            return []
        share = np.broadcast_to(c["push_n"][None, :] / strips, lies.shape)
        return forces_on_bodies(self._body_index, c["strip_body"][lies],
                                c["strip_point_W"][lies], share[lies], self._axis,
                                self._poses.Eval(context))

    def held_now(self, context: Context, q_m: np.ndarray, held: np.ndarray) -> np.ndarray:
        """The edge sample points an obstacle holds back now (S, bool; see the class)."""
        g = self.geometry
        held_now = np.zeros(g.n_samples, dtype=bool)
        tested = np.flatnonzero(~held)
        if not g.enabled or len(tested) == 0:
            return held_now
        query = self._query.Eval(context)
        q = q_m[g.panel[g.sample_segment[tested]]]
        starts = self._X_WM.multiply(np.column_stack([g.sample_xy_m[tested], q]).T).T
        held_now[tested] = self.rays_hit(query, starts,
                                         np.minimum(g.strap_length_m - q, self._gate))
        return held_now

    def rays_hit(self, query: QueryObject, starts_W: np.ndarray,
                 reach_m: np.ndarray, cull: bool = True) -> np.ndarray:
        """Whether each ray from ``starts_W`` along the deployment axis comes within
        ``RAY_HIT_TOLERANCE_M`` of an obstacle within ``reach_m``, in closed form.

        ``cull``: skip the obstacles whose bounding sphere lies clear of the box round the
        rays' segments (most of the occupant); the answer is the same.
        """
        tol = RAY_HIT_TOLERANCE_M
        length = np.maximum(reach_m, 0.0)
        hit = np.zeros(len(starts_W), dtype=bool)
        ends = starts_W + length[:, None] * self._axis[None, :]
        for k, p_G, d_G in rays_in_obstacle_frames(query, starts_W, ends, self._axis,
                                                   self._primitives, cull):
            _, test, params, _ = self._primitives[k]
            hit |= test(p_G, d_G, length, *params, tol)
        return hit & (reach_m > -tol)

    def _update(self, context: Context, discrete_state) -> EventStatus:
        x = context.get_discrete_state(self._index).get_value()
        q = self._panels.Eval(context)[: self.geometry.n_panels]
        gauge = float(self._pressure.Eval(context)[0]) - self._p_amb
        held_now = self.held_now(context, q, self.geometry.held(x))
        gap = self._gaps.Eval(context)[0]
        x_next = self.geometry.step(x, q, held_now, gauge, self._period, gap)
        discrete_state.get_mutable_vector(self._index).SetFromVector(x_next)
        return EventStatus.Succeeded()
