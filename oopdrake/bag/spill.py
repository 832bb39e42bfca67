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
The cap c is the share of the segment's edge that an obstacle holds back: the edge is tested at
points 2 mm apart along the footprint edge, at the face (its edge panel's depth q), and a point
is held once a ray from it along the deployment axis meets an obstacle within the strap length
(the fabric there cannot reach its strap: its side wall is slack). A lobe thus forms along the
stretch of edge in front of the obstacle, whatever the panel grid: a coarse edge panel touched
at one end does not open its whole edge, and a body that holds the edge beyond where a coarse
panel first touches it opens the lobe there too.

The lobe is as thick as the gap between the mount and the obstacle at each held point: its
edge panel's depth q plus the ray's free run to the obstacle, the gap δ, measured again every
step (a held point whose ray no longer finds the obstacle keeps its last gap, its fabric moving
with its panel). A coarse edge panel is stopped where the body first meets any part of it, so
its own depth is shallower than the gap at its edge; the measured gap takes the grid out of
the lobe's thickness (issue 16: with the panel's q instead, the 6yo's lobes pressed 5–14 % more
at 10 × 13 and 6 × 8 than at 14 × 18). Per segment V = l·φ·ḡ, ḡ the mean of g(q + δ) over
its held points. Its pressure loads are those of the volume it encloses (virtual work), so the
gas energy balance holds: Δp·l·ḡ on φ, and Δp·l·φ·mean g'(q + δ) on the edge panel's travel,
which the edge panel's contact carries into the obstacle (an assumption: the lobe presses the
obstacle beside the panel, and its push reaches it through the panel's contact there; the
gas's work on a gap that opens as the obstacle moves relative to the panel, Δp·l·φ·g'·δ̇, is
in dV/dt but not in the panel's load). The lobe's moving fabric is its side-wall strip, μ·l·L,
swinging out over L/2. A free bag never spills: an edge is tested only while its edge panel
touches something, and a held point stays held (an open lobe is a pressurised volume until the
fabric draws it shut, q + δ → L, whether or not the obstacle still holds it); the calibrated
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
from oopdrake.bag.raycast import box_entry, capsule_entry, ellipsoid_entry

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
    """(closed-form ray entry distance, its shape parameters) for a shape
    :mod:`oopdrake.bag.raycast` handles, else None."""
    if isinstance(shape, Capsule):
        return capsule_entry, (shape.radius(), 0.5 * shape.length())
    if isinstance(shape, Box):
        return box_entry, (0.5 * np.array([shape.width(), shape.depth(), shape.height()]),)
    if isinstance(shape, Ellipsoid):
        return ellipsoid_entry, (np.array([shape.a(), shape.b(), shape.c()]),)
    if isinstance(shape, Sphere):
        return capsule_entry, (shape.radius(), 0.0)
    return None


def bounding_radius_m(shape) -> float:
    """Radius of a sphere round a box, capsule, ellipsoid or sphere's origin holding it and
    the ray hit tolerance round it, m."""
    if isinstance(shape, Capsule):
        reach = shape.radius() + 0.5 * shape.length()
    elif isinstance(shape, Box):
        reach = 0.5 * math.sqrt(shape.width() ** 2 + shape.depth() ** 2 + shape.height() ** 2)
    elif isinstance(shape, Ellipsoid):
        reach = max(shape.a(), shape.b(), shape.c())
    else:
        reach = shape.radius()
    return reach + 2.0 * RAY_HIT_TOLERANCE_M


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
    """The lobes of a layout: edge panel, edge length and moving mass of each segment, and the
    edge points at which an obstacle's hold on the edge and its gap to the face are measured."""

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
        """Length of the state vector: per segment the opening φ, its rate and its cap c, then
        per edge point whether it has been held back (0 or 1), its gap (m) and the gap's rate
        (m/s); see :meth:`state_of`."""
        return 3 * self.n + 3 * self.n_samples

    def state_of(self, phi=0.0, rate=0.0, cap=0.0, held=False, gap_m=0.0,
                 gap_rate_mps=0.0) -> np.ndarray:
        """A state vector from its parts (scalars are broadcast): per segment the opening φ
        (–), its rate (1/s) and its cap (–); per edge point whether it is held, the gap between
        the edge panel's face and the obstacle along the deployment axis there (m) and its
        rate (m/s)."""
        n, s = self.n, self.n_samples
        return np.concatenate([np.broadcast_to(np.asarray(x, float), (k,)) for x, k in (
            (phi, n), (rate, n), (cap, n), (np.asarray(held, float), s), (gap_m, s),
            (gap_rate_mps, s))])

    def split(self, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The state vector's opening φ (–) and its rate (1/s) per segment."""
        return state[: self.n], state[self.n: 2 * self.n]

    def cap(self, state: np.ndarray) -> np.ndarray:
        """The largest opening each lobe may reach, c ∈ [0, 1] (see the module docstring)."""
        return state[2 * self.n: 3 * self.n]

    def held(self, state: np.ndarray) -> np.ndarray:
        """Whether each edge sample point has been held back by an obstacle (S, bool)."""
        return state[3 * self.n: 3 * self.n + self.n_samples] > 0.5

    def gap_m(self, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each edge point's gap from its edge panel's face to the obstacle along the
        deployment axis (S, m), and the gap's rate (S, m/s)."""
        s = 3 * self.n + self.n_samples
        return state[s: s + self.n_samples], state[s + self.n_samples:]

    def sample_depth_m(self, state: np.ndarray, q_m: np.ndarray) -> np.ndarray:
        """The lobe's thickness at each edge point (S, m): the edge panel's travel plus the gap,
        i.e. the distance from the mount to the obstacle there."""
        return q_m[self.panel[self.sample_segment]] + self.gap_m(state)[0]

    def _held_mean(self, state: np.ndarray, values: np.ndarray) -> np.ndarray:
        """Per segment, the mean of a per-point quantity over its held points (over all its
        points where none is held yet)."""
        held = self.held(state).astype(float)
        seg = self.sample_segment
        any_held = np.bincount(seg, weights=held, minlength=self.n) > 0.0
        w = np.where(any_held[seg], held, 1.0)
        return (np.bincount(seg, weights=w * values, minlength=self.n)
                / np.bincount(seg, weights=w, minlength=self.n))

    def _g(self, state: np.ndarray, q_m: np.ndarray) -> np.ndarray:
        """Each segment's mean lobe cross-section ḡ over its held stretch, m² / m."""
        depth = self.sample_depth_m(state, q_m)
        return self._held_mean(state, lobe_area_m2_per_m(depth, self.strap_length_m))

    def _dg(self, state: np.ndarray, q_m: np.ndarray, rate_mps: np.ndarray | None = None
            ) -> np.ndarray:
        """Each segment's mean g'(depth) over its held stretch (m), or, with the points' depth
        rates ``rate_mps`` (S), the mean of g'·rate (m²/s per m)."""
        slope = lobe_contact_width_m(self.sample_depth_m(state, q_m), self.strap_length_m)
        return self._held_mean(state, slope if rate_mps is None else slope * rate_mps)

    def volume_m3(self, state: np.ndarray, q_m: np.ndarray) -> float:
        """Gas volume of all lobes, Σ l·φ·ḡ, m³."""
        phi, _ = self.split(state)
        return float(np.sum(self.edge_m * phi * self._g(state, q_m)))

    def mean_depth_m(self, state: np.ndarray, q_m: np.ndarray) -> np.ndarray:
        """Each lobe's mean thickness over its held stretch, m."""
        return self._held_mean(state, self.sample_depth_m(state, q_m))

    def mean_width_m(self, state: np.ndarray, q_m: np.ndarray) -> np.ndarray:
        """Each lobe's cross-section over its mean thickness, φ·ḡ/q̄, m (0 where shut)."""
        phi, _ = self.split(state)
        q = self.mean_depth_m(state, q_m)
        return np.where(q > 0.0, phi * self._g(state, q_m) / np.maximum(q, 1e-9), 0.0)

    def contact_area_m2(self, state: np.ndarray, q_m: np.ndarray) -> float:
        """Flat parts of the lobes, Σ l·φ·f, m²: where they press the obstacle and the mount."""
        phi, _ = self.split(state)
        slope = lobe_contact_width_m(self.sample_depth_m(state, q_m), self.strap_length_m)
        return float(np.sum(self.edge_m * phi * self._held_mean(state, np.maximum(slope, 0.0))))

    def dvdt_m3_per_s(self, state: np.ndarray, q_m: np.ndarray, v_mps: np.ndarray) -> float:
        """Rate of the lobes' volume, m³/s: Σ l·(φ̇·ḡ + φ·mean(g'·(q̇ + gap rate)))."""
        phi, rate = self.split(state)
        depth_rate = v_mps[self.panel[self.sample_segment]] + self.gap_m(state)[1]
        return float(np.sum(self.edge_m * (rate * self._g(state, q_m)
                                           + phi * self._dg(state, q_m, depth_rate))))

    def volume_gradient_m2(self, state: np.ndarray, q_m: np.ndarray) -> np.ndarray:
        """∂V/∂q of the lobes for each panel's travel, m² (× gauge pressure = the load)."""
        phi, _ = self.split(state)
        out = np.zeros(self.n_panels)
        np.add.at(out, self.panel, self.edge_m * phi * self._dg(state, q_m))
        return out

    def step(self, state: np.ndarray, q_m: np.ndarray, held_now: np.ndarray,
             gauge_pa: float, dt_s: float, gap_now_m: np.ndarray | None = None) -> np.ndarray:
        """The state one period on (semi-implicit Euler, inelastic at shut and at the cap).

        ``held_now``: the edge sample points an obstacle holds back now (S, bool); once held a
        point stays held, and the share of its segment's points held is the cap.
        ``gap_now_m``: the gap measured now at each edge point (S, m; NaN where it was not
        measured or no obstacle was found, which keeps the last one); none measured if omitted.
        """
        phi, rate = self.split(state)
        was_held = self.held(state)
        held = was_held
        if self.enabled:
            held = held | np.asarray(held_now, dtype=bool)
        gap, _ = self.gap_m(state)
        new_gap = gap
        if gap_now_m is not None and self.enabled:
            new_gap = np.where(np.isnan(gap_now_m), gap, gap_now_m)
        # A point's gap moves the lobe only while it is held; a newly held point joins its
        # lobe at its measured gap (no rate).
        gap_rate = np.where(was_held, (new_gap - gap) / dt_s, 0.0)
        cap = self.sample_share(held)
        gate = cap > 0.0
        # Generalised force on φ over the lobe's inertia m·(L/2)² (it swings out over L/2).
        inertia = self.mass_kg * (0.5 * self.strap_length_m) ** 2
        trial = self.state_of(phi, rate, cap, held, new_gap, gap_rate)
        drive = gauge_pa * self.edge_m * self._g(trial, q_m)
        rate = np.where(gate, rate + dt_s * drive / inertia, 0.0)
        phi_next = phi + dt_s * rate
        stopped = (phi_next >= cap) | (phi_next <= 0.0)
        return self.state_of(np.clip(phi_next, 0.0, cap), np.where(stopped, 0.0, rate), cap,
                             held, new_gap, gap_rate)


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
        #: (geometry id, ray entry function, parameters, bounding radius m) of every
        #: obstacle, or None to sphere-trace.
        self._primitives = (None if primitives is None or None in primitives.values()
                            else [(gid, *test, bounding_radius_m(obstacles[gid]))
                                  for gid, test in primitives.items()])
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

    def observe(self, context: Context, q_m: np.ndarray, held: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
        """The edge points an obstacle holds back now (S, bool), and the gap to it measured
        now at each point (S, m; NaN where not measured or nothing found): see the class."""
        g = self.geometry
        held_now = np.zeros(g.n_samples, dtype=bool)
        gap_now = np.full(g.n_samples, np.nan)
        touching = self._blocked.Eval(context)[g.panel] > 0.0
        tested = np.flatnonzero((touching[g.sample_segment] & ~held) | held)
        if not g.enabled or len(tested) == 0:
            return held_now, gap_now
        query = self._query.Eval(context)
        q = q_m[g.panel[g.sample_segment[tested]]]
        starts = self._X_WM.multiply(np.column_stack([g.sample_xy_m[tested], q]).T).T
        reach = g.strap_length_m - q
        if self._primitives is None:
            entry = np.array([self._ray_entry(query, p_W, r)
                              for p_W, r in zip(starts, reach, strict=True)])
        else:
            entry = self.ray_entries(query, starts, float(np.max(reach)))
        hit = (entry <= np.maximum(reach, 0.0)) & (reach > -RAY_HIT_TOLERANCE_M)
        held_now[tested] = hit
        gap_now[tested] = np.where(hit, entry, np.nan)
        return held_now, gap_now

    def ray_entries(self, query: QueryObject, starts_W: np.ndarray,
                    reach_m: float | None = None) -> np.ndarray:
        """How far each ray from ``starts_W`` along the deployment axis runs before it comes
        within ``RAY_HIT_TOLERANCE_M`` of an obstacle, m (inf if never), in closed form.

        With ``reach_m`` only entries within it are sought: obstacles whose bounding sphere
        lies clear of the box round the rays' segments are skipped (most of the occupant).
        """
        entry = np.full(len(starts_W), np.inf)
        if reach_m is not None:
            ends = starts_W + max(reach_m, 0.0) * self._axis[None, :]
            lo = np.minimum(starts_W.min(axis=0), ends.min(axis=0))
            hi = np.maximum(starts_W.max(axis=0), ends.max(axis=0))
        for gid, test, params, radius in self._primitives:
            X_WG = query.GetPoseInWorld(gid)
            p_WG = X_WG.translation()
            if reach_m is not None and np.linalg.norm(p_WG - np.clip(p_WG, lo, hi)) > radius:
                continue
            R = X_WG.rotation().matrix()
            p_G = (starts_W - p_WG[None, :]) @ R  # rows: R_GW·(p − p_WG)
            entry = np.minimum(entry, test(p_G, R.T @ self._axis, *params,
                                           RAY_HIT_TOLERANCE_M))
        return entry

    def rays_hit(self, query: QueryObject, starts_W: np.ndarray,
                 reach_m: np.ndarray) -> np.ndarray:
        """Whether each ray from ``starts_W`` along the deployment axis comes within
        ``RAY_HIT_TOLERANCE_M`` of an obstacle within ``reach_m``, in closed form."""
        entry = self.ray_entries(query, starts_W, float(np.max(reach_m, initial=0.0)))
        return (entry <= np.maximum(reach_m, 0.0)) & (reach_m > -RAY_HIT_TOLERANCE_M)

    def _ray_entry(self, query: QueryObject, p_W: np.ndarray, reach_m: float) -> float:
        """How far the ray from p_W along the deployment axis runs before it meets an obstacle
        within ``reach_m``, m (inf if not; sphere tracing on the obstacles' signed distance,
        for scenes with shapes the closed form lacks)."""
        t = 0.0
        for _ in range(RAY_MAX_STEPS):
            found = [r.distance for r in
                     query.ComputeSignedDistanceToPoint(p_W + t * self._axis,
                                                        reach_m - t + RAY_HIT_TOLERANCE_M)
                     if r.id_G not in self._ignored]
            if not found:
                return math.inf
            d = min(found)
            if d <= RAY_HIT_TOLERANCE_M:
                return t
            t += d
            if t > reach_m:
                return math.inf
        return math.inf

    def _ray_hits(self, query: QueryObject, p_W: np.ndarray, reach_m: float) -> bool:
        """Whether the sphere-traced ray from p_W meets an obstacle within ``reach_m``."""
        return self._ray_entry(query, p_W, reach_m) <= reach_m

    def _update(self, context: Context, discrete_state) -> EventStatus:
        x = context.get_discrete_state(self._index).get_value()
        q = self._panels.Eval(context)[: self.geometry.n_panels]
        gauge = float(self._pressure.Eval(context)[0]) - self._p_amb
        held_now, gap_now = self.observe(context, q, self.geometry.held(x))
        x_next = self.geometry.step(x, q, held_now, gauge, self._period, gap_now)
        discrete_state.get_mutable_vector(self._index).SetFromVector(x_next)
        return EventStatus.Succeeded()
