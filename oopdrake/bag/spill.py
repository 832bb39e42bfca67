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

One lobe per boundary edge of each boundary panel (a segment), open by a fraction φ ∈ [0, c]:
V = Σ l·φ·g(q). The cap c is the share of the segment's edge that an obstacle holds back: the
edge is tested at points 2 mm apart along the footprint edge, at the face (its edge panel's
depth q), and a point is held once a ray from it along the deployment axis meets an obstacle
within the strap length (the fabric there cannot reach its strap: its side wall is slack).
A lobe thus forms along the stretch of edge in front of the obstacle, whatever the panel grid:
a coarse edge panel touched at one end does not open its whole edge, and a body that holds the
edge beyond where a coarse panel first touches it opens the lobe there too. Its pressure
loads are those of the volume it encloses (virtual work), so the gas energy balance holds:
Δp·l·g(q) on φ, and Δp·l·φ·g'(q) on the edge panel's travel, which the edge panel's contact
carries into the obstacle. The lobe's moving fabric is its side-wall
strip, μ·l·L, swinging out over L/2. A free bag never spills: an edge is tested only while its
edge panel touches something, and a held point stays held (an open lobe is a pressurised volume
until the fabric draws it shut, q → L, whether or not the obstacle still holds it); the calibrated
form, the 3.44 L column, holds until the bag meets an obstacle. Assumptions and their reasons
are in ``models/README.md`` (section "Airbag: side-wall spill").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Box, Capsule, Ellipsoid, QueryObject, Sphere
from pydrake.math import RigidTransform
from pydrake.systems.framework import BasicVector, Context, EventStatus, LeafSystem

from oopdrake.bag.layout import BagLayout
from oopdrake.bag.raycast import box_hits, capsule_hits, ellipsoid_hits

#: Default spacing of the points along the footprint edge at which the spill tests whether an
#: obstacle holds the edge, m (numerical choice: 2 mm, a tenth of the smallest body radius the
#: bag meets; independent of the panel grid; 1 and 4 mm move the 3yo's metrics by < 0.6 %).
EDGE_SAMPLE_SPACING_M = 0.002
#: A ray from an edge point is held when it comes this close to an obstacle, m. Rays are cast
#: in closed form on boxes, capsules, ellipsoids and spheres (:mod:`oopdrake.bag.raycast`); a
#: scene with any other obstacle shape is sphere-traced on the scene graph's point query, which
#: gives up after so many steps (a grazing ray), counting the point as free.
RAY_HIT_TOLERANCE_M = 0.5e-3
RAY_MAX_STEPS = 24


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
                   np.concatenate(xy), np.concatenate(seg), enabled)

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

    def volume_m3(self, state: np.ndarray, q_m: np.ndarray) -> float:
        """Gas volume of all lobes, Σ l·φ·g(q), m³."""
        phi, _ = self.split(state)
        return float(np.sum(self.edge_m * phi * self._g(q_m)))

    def mean_width_m(self, state: np.ndarray, q_m: np.ndarray) -> np.ndarray:
        """Each lobe's cross-section over its thickness, φ·g(q)/q, m (0 where shut)."""
        phi, _ = self.split(state)
        q = q_m[self.panel]
        return np.where(q > 0.0, phi * self._g(q_m) / np.maximum(q, 1e-9), 0.0)

    def contact_area_m2(self, state: np.ndarray, q_m: np.ndarray) -> float:
        """Flat parts of the lobes, Σ l·φ·f, m²: where they press the obstacle and the mount."""
        phi, _ = self.split(state)
        return float(np.sum(self.edge_m * phi * np.maximum(self._dg(q_m), 0.0)))

    def dvdt_m3_per_s(self, state: np.ndarray, q_m: np.ndarray, v_mps: np.ndarray) -> float:
        """Rate of the lobes' volume, m³/s: Σ l·(φ̇·g + φ·g'·q̇)."""
        phi, rate = self.split(state)
        return float(np.sum(self.edge_m * (rate * self._g(q_m)
                                           + phi * self._dg(q_m) * v_mps[self.panel])))

    def volume_gradient_m2(self, state: np.ndarray, q_m: np.ndarray) -> np.ndarray:
        """∂V/∂q of the lobes for each panel's travel, m² (× gauge pressure = the load)."""
        phi, _ = self.split(state)
        out = np.zeros(self.n_panels)
        np.add.at(out, self.panel, self.edge_m * phi * self._dg(q_m))
        return out

    def step(self, state: np.ndarray, q_m: np.ndarray, held_now: np.ndarray,
             gauge_pa: float, dt_s: float) -> np.ndarray:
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
        drive = gauge_pa * self.edge_m * self._g(q_m)
        rate = np.where(gate, rate + dt_s * drive / inertia, 0.0)
        phi_next = phi + dt_s * rate
        stopped = (phi_next >= cap) | (phi_next <= 0.0)
        return np.concatenate([np.clip(phi_next, 0.0, cap), np.where(stopped, 0.0, rate), cap,
                               held.astype(float)])


class SideWallSpill(LeafSystem):
    """The lobes' state, advanced once per plant step (see the module docstring).

    Inputs: ``pressure_pa`` (absolute), ``panel_state`` (2n), ``blocked_per_panel_m2`` (n,
    contact patch area on each panel face), ``geometry_query`` (the scene graph's query
    object). Output: ``state`` (per segment the opening φ, its rate 1/s and its cap, then
    per edge point whether it is held: :attr:`SpillGeometry.state_size`) for
    :class:`oopdrake.bag.membrane.BagGeometry` and :class:`oopdrake.bag.membrane.MembraneLoad`.

    ``X_WM``: the module frame in the world (fixed). While an edge panel touches something,
    its edge is tested at points ``EDGE_SAMPLE_SPACING_M`` apart along the footprint edge, at
    the face (depth q): a point is held once a ray from it along the deployment axis meets an
    obstacle (any geometry but ``ignored_geometry_ids``, the bag's panels and its mount)
    within the strap length. ``obstacles`` ({geometry id: shape} of the scene's other
    proximity geometries) lets the rays be cast in closed form when every one is a box,
    capsule, ellipsoid or sphere; without it, or with any other shape, they are sphere-traced.
    """

    def __init__(self, geometry: SpillGeometry, X_WM: RigidTransform, ignored_geometry_ids,
                 ambient_pressure_pa: float, period_s: float,
                 obstacles: dict | None = None) -> None:
        super().__init__()
        self.geometry = geometry
        self._X_WM = X_WM
        self._axis = X_WM.rotation().col(2).copy()
        self._ignored = set(ignored_geometry_ids)
        primitives = ({gid: obstacle_primitive(shape) for gid, shape in obstacles.items()
                       if gid not in self._ignored} if obstacles is not None else None)
        #: (geometry id, ray test, parameters, bounding radius m) of every obstacle, or None
        #: to sphere-trace.
        self._primitives = (None if primitives is None or None in primitives.values()
                            else [(gid, *test) for gid, test in primitives.items()])
        self._p_amb = ambient_pressure_pa
        self._period = period_s
        n_panels = geometry.n_panels
        self._index = self.DeclareDiscreteState(BasicVector(np.zeros(geometry.state_size)))
        self.DeclarePeriodicDiscreteUpdateEvent(period_s, 0.0, self._update)
        self._pressure = self.DeclareVectorInputPort("pressure_pa", 1)
        self._panels = self.DeclareVectorInputPort("panel_state", 2 * n_panels)
        self._blocked = self.DeclareVectorInputPort("blocked_per_panel_m2", n_panels)
        self._query = self.DeclareAbstractInputPort("geometry_query",
                                                    AbstractValue.Make(QueryObject()))
        self.DeclareStateOutputPort("state", self._index)

    def held_now(self, context: Context, q_m: np.ndarray, held: np.ndarray) -> np.ndarray:
        """The edge sample points an obstacle holds back now (S, bool; see the class)."""
        g = self.geometry
        held_now = np.zeros(g.n_samples, dtype=bool)
        touching = self._blocked.Eval(context)[g.panel] > 0.0
        tested = np.flatnonzero(touching[g.sample_segment] & ~held)
        if not g.enabled or len(tested) == 0:
            return held_now
        query = self._query.Eval(context)
        q = q_m[g.panel[g.sample_segment[tested]]]
        starts = self._X_WM.multiply(np.column_stack([g.sample_xy_m[tested], q]).T).T
        reach = g.strap_length_m - q
        if self._primitives is None:
            for s, p_W, r in zip(tested, starts, reach, strict=True):
                held_now[s] = self._ray_hits(query, p_W, r)
        else:
            held_now[tested] = self.rays_hit(query, starts, reach)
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
        lo = np.minimum(starts_W.min(axis=0, initial=np.inf), ends.min(axis=0, initial=np.inf))
        hi = np.maximum(starts_W.max(axis=0, initial=-np.inf),
                        ends.max(axis=0, initial=-np.inf))
        for gid, test, params, radius in self._primitives:
            X_WG = query.GetPoseInWorld(gid)
            p_WG = X_WG.translation()
            if cull and np.linalg.norm(p_WG - np.clip(p_WG, lo, hi)) > radius:
                continue
            R = X_WG.rotation().matrix()
            p_G = (starts_W - p_WG[None, :]) @ R  # rows: R_GW·(p − p_WG)
            hit |= test(p_G, R.T @ self._axis, length, *params, tol)
        return hit & (reach_m > -tol)

    def _ray_hits(self, query: QueryObject, p_W: np.ndarray, reach_m: float) -> bool:
        """Whether the ray from p_W along the deployment axis meets an obstacle within
        ``reach_m`` (sphere tracing on the obstacles' signed distance; for scenes with shapes
        the closed form lacks)."""
        t = 0.0
        for _ in range(RAY_MAX_STEPS):
            found = [r.distance for r in
                     query.ComputeSignedDistanceToPoint(p_W + t * self._axis,
                                                        reach_m - t + RAY_HIT_TOLERANCE_M)
                     if r.id_G not in self._ignored]
            if not found:
                return False
            d = min(found)
            if d <= RAY_HIT_TOLERANCE_M:
                return True
            t += d
            if t > reach_m:
                return False
        return False

    def _update(self, context: Context, discrete_state) -> EventStatus:
        x = context.get_discrete_state(self._index).get_value()
        q = self._panels.Eval(context)[: self.geometry.n_panels]
        gauge = float(self._pressure.Eval(context)[0]) - self._p_amb
        held_now = self.held_now(context, q, self.geometry.held(x))
        x_next = self.geometry.step(x, q, held_now, gauge, self._period)
        discrete_state.get_mutable_vector(self._index).SetFromVector(x_next)
        return EventStatus.Succeeded()
