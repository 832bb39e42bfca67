"""Side-wall spill: a blocked bag spreads sideways, between its mount and the obstacle.

The panel column (``oopdrake.bag.layout``) has side walls of fabric L high between the
module's footprint edge and the face edge: one strap length (the study's reading of the strap
length as the bag's depth), or higher than the straps where ``airbag.side_wall_height_m`` sets
them apart (a bag whose tethers are shorter than its side panels). Where the face edge is held
at a depth q < L by an obstacle, L − q of that wall is slack, and the gas pushes it out
sideways into a lobe lying flat on the mount behind and on the obstacle in front, closed by a
round rim: a "stadium" q thick, its flat part f wide and its rim a half circle of diameter q.
The fabric fixes the open lobe: 2·f + π·q/2 = L (out along the obstacle, round the rim, back
along the mount), so per unit length of footprint edge an open lobe holds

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

A held point's lobe follows what is above it (:mod:`oopdrake.bag.lobe_section`): along its
section, out from the footprint edge, it is as thick as the gap to the obstacle there, or
h = min(q, q*) where nothing is nearer, and its rim stands where its fabric runs out; its
cross-section S (m²/m) is the stadium g(min(d, h)) under a uniform gap and g(h) when free. A
segment's lobe is V = l·φ·ḡ, ḡ = r(q)·mean S over its held points, r(q) = g(q)/g(min(q, q*))
drawing it shut as its edge panel nears its strap (r = 1 below q*). Its pressure loads are
those of the volume it encloses (virtual work), so the gas energy balance holds: Δp·l·ḡ on φ;
Δp·∂V/∂x on the obstacles' bodies, where the lobe lies on them (the surface pressure, into
each surface, lateral where it is tilted) and where it rises past their outlines (the flanks,
sideways); Δp·∂V/∂q on the edge panel's travel. dV/dt holds the sections' rates from the
bodies' motion as well as the panels'. The lobe's moving fabric is its side-wall strip,
μ·l·L, swinging out over L/2. Assumptions and their reasons are in ``models/README.md``
(section "Airbag: side-wall spill").
"""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass, field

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
from oopdrake.bag.lobe_section import SECTION_POINTS, Obstacle, sections
from oopdrake.bag.raycast import box_hits, capsule_hits, ellipsoid_hits
from oopdrake.errors import UserError
from oopdrake.memo import LastValue, bitwise_key
from oopdrake.vector import cross3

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


def lobe_area_m2_per_m(q_m: np.ndarray, wall_m: float) -> np.ndarray:
    """Cross-section g(q) of an open lobe per unit edge length, m² / m, of side walls
    ``wall_m`` high (see module docstring)."""
    big_l = wall_m
    q_star = 2.0 * big_l / math.pi
    q = np.clip(np.asarray(q_m, dtype=float), 0.0, big_l)
    stadium = 0.5 * q * big_l - math.pi * q * q / 8.0
    g_star = big_l * big_l / (2.0 * math.pi)
    past = g_star * (1.0 - ((q - q_star) / (big_l - q_star)) ** 2)
    return np.where(q <= q_star, stadium, past)


def lobe_contact_width_m(q_m: np.ndarray, wall_m: float) -> np.ndarray:
    """g'(q), m: the flat part of an open lobe below q* (its contact), negative past q*."""
    big_l = wall_m
    q_star = 2.0 * big_l / math.pi
    q_raw = np.asarray(q_m, dtype=float)
    q = np.clip(q_raw, 0.0, big_l)
    stadium = 0.5 * big_l - 0.25 * math.pi * q
    g_star = big_l * big_l / (2.0 * math.pi)
    past = -2.0 * g_star * (q - q_star) / (big_l - q_star) ** 2
    slope = np.where(q <= q_star, stadium, past)
    return np.where((q_raw < 0.0) | (q_raw > big_l), 0.0, slope)


#: The lobe section's name of each closed-form shape (:mod:`oopdrake.bag.lobe_section`).
_SECTION_KIND = {capsule_hits: "capsule", box_hits: "box", ellipsoid_hits: "ellipsoid"}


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
        if cull:  # |p − clip(p, lo, hi)|, as np.linalg.norm and np.clip compute it
            gap = p_WG - np.minimum(np.maximum(p_WG, lo), hi)
            if math.sqrt(gap.dot(gap)) > prim[3]:
                continue
        R = X_WG.rotation().matrix()
        yield k, (starts_W - p_WG[None, :]) @ R, R.T @ axis_W  # rows: R_GW·(p − p_WG)


def forces_on_bodies(body_index: dict, bodies: np.ndarray, points_W: np.ndarray,
                     forces_W: np.ndarray, poses) -> list:
    """One ExternallyAppliedSpatialForce per body: the forces ``forces_W`` (C × 3, N) at
    ``points_W`` on ``bodies`` (int indices), summed about each body's origin."""
    out = []
    for i in np.unique(bodies):
        sel = bodies == i
        r = points_W[sel] - poses[int(i)].translation()[None, :]
        force = ExternallyAppliedSpatialForce()
        force.body_index = body_index[int(i)]
        force.p_BoBq_B = np.zeros(3)
        force.F_Bq_W = SpatialForce(cross3(r, forces_W[sel]).sum(axis=0),
                                    forces_W[sel].sum(axis=0))
        out.append(force)
    return out


@dataclass(frozen=True)
class SpillGeometry:
    """The lobes of a layout: edge panel, edge length and moving mass of each segment."""

    #: Index of the boundary panel each segment belongs to.
    panel: np.ndarray
    #: Length l of the footprint edge the segment covers, m.
    edge_m: np.ndarray
    #: Moving fabric mass of each lobe, kg (its side-wall strip, areal density · l · L).
    mass_kg: np.ndarray
    #: Strap length, m: the deepest the face's panels go.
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
    #: Height L of the side walls, the fabric a lobe has, m; None: the strap length (the
    #: study's reading, docs/study.md §4: the strap length is the bag's depth, so a longer
    #: strap is also a higher wall). Never below the strap length.
    side_wall_m: float | None = None
    #: The last result of each pure per-step function with its input's bytes (the lobes'
    #: g(q), g'(q), r(q) and weights are asked for 7–18 times a step on one panel state).
    _last: defaultdict = field(default_factory=lambda: defaultdict(LastValue), init=False,
                               repr=False, compare=False, hash=False)

    def __post_init__(self) -> None:
        if self.side_wall_m is not None and not self.side_wall_m >= self.strap_length_m:
            raise UserError(f"SpillGeometry.side_wall_m = {self.side_wall_m} m must be at "
                            f"least the strap length {self.strap_length_m} m (or None: the "
                            "strap length)")

    @property
    def wall_m(self) -> float:
        """L, the side walls' height, m (the strap length unless set apart)."""
        return self.strap_length_m if self.side_wall_m is None else self.side_wall_m

    @classmethod
    def of(cls, layout: BagLayout, areal_density_kg_per_m2: float, enabled: bool = True,
           edge_spacing_m: float = EDGE_SAMPLE_SPACING_M,
           side_wall_m: float | None = None) -> SpillGeometry:
        """The segments of a layout's footprint boundary, with edge points at most
        ``edge_spacing_m`` apart; ``side_wall_m``: the walls' height (None: the strap length)."""
        panel, edge, normal = layout.boundary_segments()
        wall = layout.strap_length_m if side_wall_m is None else side_wall_m
        mass = areal_density_kg_per_m2 * edge * wall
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
                   np.concatenate(xy), np.concatenate(seg), normal, enabled, side_wall_m)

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

    def _reuse(self, name: str, of: np.ndarray, compute):
        """``compute()``, or its last value while ``of`` is bit-for-bit the same (read-only:
        shared by every caller)."""
        def read_only():
            value = compute()
            for array in value if isinstance(value, tuple) else (value,):
                array.flags.writeable = False
            return value
        return self._last[name].get(bitwise_key(of), read_only)

    def _g(self, q_m: np.ndarray) -> np.ndarray:
        return self._reuse("g", q_m, lambda: lobe_area_m2_per_m(q_m[self.panel], self.wall_m))

    def _dg(self, q_m: np.ndarray) -> np.ndarray:
        return self._reuse("dg", q_m,
                           lambda: lobe_contact_width_m(q_m[self.panel], self.wall_m))

    @property
    def q_star_m(self) -> float:
        """q* = 2L/π, m: the deepest a lobe of L of fabric gets (its flat part has run out)."""
        return 2.0 * self.wall_m / math.pi

    def depth_cap_m(self, q_m: np.ndarray) -> np.ndarray:
        """h = min(q, q*) of each edge point's lobe (S), m: the depth its face edge allows."""
        return np.clip(q_m[self.panel[self.sample_segment]], 0.0, self.q_star_m)

    def _shut(self, q_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per segment r(q) = g(q)/g(min(q, q*)) and dr/dq (1/m): past q* the edge panel
        draws its lobe shut, g falling to 0 at q = L, whatever the obstacles."""
        def compute() -> tuple[np.ndarray, np.ndarray]:
            q = q_m[self.panel]
            g_star = lobe_area_m2_per_m(np.array([self.q_star_m]), self.wall_m)[0]
            past = q > self.q_star_m
            r = np.where(past, self._g(q_m) / g_star, 1.0)
            return r, np.where(past, self._dg(q_m) / g_star, 0.0)
        return self._reuse("shut", q_m, compute)

    def free_section(self, q_m: np.ndarray) -> np.ndarray:
        """The section input of a spill with no obstacle in front of any edge point
        (``section`` layout: S = g(h), ∂S/∂h = L/2 − πh/4, nothing on a body)."""
        h = self.depth_cap_m(q_m)
        return np.concatenate([lobe_area_m2_per_m(h, self.wall_m),
                               0.5 * self.wall_m - 0.25 * math.pi * h,
                               np.zeros(self.n_samples)])

    def weights(self, state: np.ndarray) -> np.ndarray:
        """Each edge point's share of its segment's lobe: 1/n_held where held, else 0."""
        def compute() -> np.ndarray:
            held = self.held(state)
            n_held = np.bincount(self.sample_segment, weights=held.astype(float),
                                 minlength=self.n)
            return np.where(held, 1.0 / np.maximum(n_held[self.sample_segment], 1.0), 0.0)
        return self._reuse("weights", state, compute)

    def point_coefficients_m(self, state: np.ndarray, q_m: np.ndarray) -> np.ndarray:
        """∂V/∂S_k of each edge point (S), m: l·φ·(1/n_held)·r(q) of its segment; times the
        gauge pressure and its section's load vectors, the force on the bodies."""
        phi, _ = self.split(state)
        r, _ = self._shut(q_m)
        seg = self.sample_segment
        return (self.edge_m * phi * r)[seg] * self.weights(state)

    def _unpack(self, section: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """S, ∂S/∂h and the flat part on bodies of each edge point, from a section vector."""
        m = self.n_samples
        return section[:m], section[m:2 * m], section[2 * m:3 * m]

    def _held_mean(self, state: np.ndarray, per_point: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
        """Per segment the mean of ``per_point`` over its held edge points, and whether any
        is held."""
        w = self.weights(state)
        seg = self.sample_segment
        return (np.bincount(seg, weights=w * per_point, minlength=self.n),
                np.bincount(seg, weights=w, minlength=self.n) > 0.0)

    def mean_section_m2(self, state: np.ndarray, q_m: np.ndarray,
                        section: np.ndarray | None = None) -> np.ndarray:
        """Per segment ḡ = r(q)·(mean S over its held points), m²/m; g(q) where none is held
        (a shut lobe's), and everywhere without ``section``."""
        if section is None:
            return self._g(q_m)
        r, _ = self._shut(q_m)
        mean, held_any = self._held_mean(state, self._unpack(section)[0])
        return np.where(held_any, r * mean, self._g(q_m))

    def volume_m3(self, state: np.ndarray, q_m: np.ndarray,
                  section: np.ndarray | None = None) -> float:
        """Gas volume of all lobes, Σ l·φ·ḡ, m³ (no obstacle: every section g(h))."""
        phi, _ = self.split(state)
        return float(np.sum(self.edge_m * phi * self.mean_section_m2(state, q_m, section)))

    def mean_width_m(self, state: np.ndarray, q_m: np.ndarray,
                     section: np.ndarray | None = None) -> np.ndarray:
        """Each lobe's cross-section over its thickness, φ·ḡ/q, m (0 where shut)."""
        phi, _ = self.split(state)
        q = q_m[self.panel]
        g_bar = self.mean_section_m2(state, q_m, section)
        return np.where(q > 0.0, phi * g_bar / np.maximum(q, 1e-9), 0.0)

    def contact_area_m2(self, state: np.ndarray, q_m: np.ndarray,
                        section: np.ndarray | None = None) -> float:
        """Flat parts of the lobes lying on the obstacles, Σ_k ∂V/∂S_k · (its contact), m²
        (none without ``section``)."""
        if section is None:
            return 0.0
        return float(self.point_coefficients_m(state, q_m) @ self._unpack(section)[2])

    def _panel_rate_m2(self, state: np.ndarray, q_m: np.ndarray,
                       section: np.ndarray | None) -> np.ndarray:
        """∂V/∂q of each segment's lobe for its edge panel's travel, m²."""
        phi, _ = self.split(state)
        if section is None:
            return self.edge_m * phi * self._dg(q_m)
        big_s, dsdh, _ = self._unpack(section)
        r, dr = self._shut(q_m)
        seg = self.sample_segment
        below = (q_m[self.panel] < self.q_star_m)[seg]
        mean, held_any = self._held_mean(
            state, dr[seg] * big_s + r[seg] * np.where(below, dsdh, 0.0))
        return self.edge_m * phi * np.where(held_any, mean, self._dg(q_m))

    def volume_gradient_m2(self, state: np.ndarray, q_m: np.ndarray,
                           section: np.ndarray | None = None) -> np.ndarray:
        """∂V/∂q of the lobes for each panel's travel, m² (× gauge pressure = the load)."""
        out = np.zeros(self.n_panels)
        np.add.at(out, self.panel, self._panel_rate_m2(state, q_m, section))
        return out

    def dvdt_m3_per_s(self, state: np.ndarray, q_m: np.ndarray, v_mps: np.ndarray,
                      section: np.ndarray | None = None,
                      section_rate_m2_per_s: np.ndarray | None = None) -> float:
        """Rate of the lobes' volume, m³/s: Σ l·φ̇·ḡ + Σ ∂V/∂q·q̇ + Σ_k ∂V/∂S_k·Ṡ_k (the
        sections' rates from the bodies' motion)."""
        _, rate = self.split(state)
        out = float(np.sum(self.edge_m * rate * self.mean_section_m2(state, q_m, section)))
        out += float(self._panel_rate_m2(state, q_m, section) @ v_mps[self.panel])
        if section_rate_m2_per_s is not None:
            out += float(self.point_coefficients_m(state, q_m) @ section_rate_m2_per_s)
        return out

    def step(self, state: np.ndarray, q_m: np.ndarray, held_now: np.ndarray,
             gauge_pa: float, dt_s: float, section: np.ndarray | None = None) -> np.ndarray:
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
        inertia = self.mass_kg * (0.5 * self.wall_m) ** 2
        drive = gauge_pa * self.edge_m * self.mean_section_m2(state, q_m, section)
        rate = np.where(gate, rate + dt_s * drive / inertia, 0.0)
        phi_next = phi + dt_s * rate
        stopped = (phi_next >= cap) | (phi_next <= 0.0)
        return np.concatenate([np.clip(phi_next, 0.0, cap), np.where(stopped, 0.0, rate), cap,
                               held.astype(float)])


class SideWallSpill(LeafSystem):
    """The lobes' state, advanced once per plant step, and their push on the obstacles (see
    the module docstring).

    Inputs: ``pressure_pa`` (absolute), ``panel_state`` (2n), ``geometry_query`` (the scene
    graph's query object), ``body_poses``, ``body_spatial_velocities`` and ``plant_state``
    (the plant's; ``plant_state_size`` long).
    Outputs: ``state`` (per segment the opening φ, its rate 1/s and its cap, then per edge
    point whether it is held: :attr:`SpillGeometry.state_size`), ``section`` (per edge
    point its lobe's section S, ∂S/∂h and flat part on bodies,
    :meth:`SpillGeometry.free_section`'s layout) and ``section_rate_m2_per_s`` (dS/dt from
    the bodies' motion) for :class:`oopdrake.bag.membrane.BagGeometry` and
    :class:`oopdrake.bag.membrane.MembraneLoad`; ``lobe_forces`` (the lobes' push on the
    obstacles' bodies) for the plant's applied spatial force input.

    ``X_WM``: the module frame in the world (fixed). Each edge point not yet held is tested
    every period at the face (its edge panel's depth q): it is held once a ray from it along
    the deployment axis comes within ``gate_m`` of an obstacle (any geometry but
    ``ignored_geometry_ids``, the bag's panels and its mount). ``obstacles`` ({geometry id:
    shape} of the scene's other proximity geometries, every one a box, capsule, ellipsoid or
    sphere, so that rays are cast in closed form) and ``body_of_geometry`` ({geometry id: body
    index}) name what the lobes meet and push; ``section_points`` is the Gauss points per
    smooth piece of a lobe's section (:mod:`oopdrake.bag.lobe_section`).
    """

    def __init__(self, geometry: SpillGeometry, X_WM: RigidTransform, ignored_geometry_ids,
                 ambient_pressure_pa: float, period_s: float, obstacles: dict,
                 body_of_geometry: dict, plant_state_size: int, gate_m: float = HOLD_GATE_M,
                 section_points: int = SECTION_POINTS) -> None:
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
        #: (geometry id, section kind, parameters, bounding radius m, body index) of each.
        self._obstacles = [(gid, _SECTION_KIND[test], params, radius,
                            int(body_of_geometry[gid]))
                           for gid, test, params, radius in self._primitives]
        self._points = section_points
        #: The last sections and section rates, with the inputs they came from.
        self._last_sections: LastValue[tuple] = LastValue()
        self._last_rates: LastValue[np.ndarray] = LastValue()
        self._body_index = {int(b): b for b in body_of_geometry.values()}
        self._starts_W = X_WM.multiply(np.column_stack(
            [geometry.sample_xy_m, np.zeros(geometry.n_samples)]).T).T
        R_WM = X_WM.rotation().matrix()
        normal_xy = geometry.segment_normal_xy[geometry.sample_segment]
        per_segment = np.bincount(geometry.sample_segment, minlength=geometry.n)
        #: Width of edge each point stands for, m (its segment's length over its points).
        self._strips = (geometry.edge_m / per_segment)[geometry.sample_segment]
        self._normals_W = np.column_stack([normal_xy, np.zeros(geometry.n_samples)]) @ R_WM.T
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
        self._plant_state = self.DeclareVectorInputPort("plant_state", plant_state_size)
        self.DeclareStateOutputPort("state", self._index)
        xd = {self.discrete_state_ticket(self._index)}
        query = {self.input_port_ticket(p.get_index()) for p in (self._query, self._plant_state)}
        panels = {self.input_port_ticket(self._panels.get_index())}
        self._sections = self.DeclareCacheEntry(
            "sections", ValueProducer(allocate=AbstractValue.Make((np.zeros(0, int), None)).Clone,
                                      calc=self._calc_sections),
            prerequisites_of_calc=xd | query | panels)
        self.DeclareVectorOutputPort("section", 3 * geometry.n_samples, self._calc_section,
                                     prerequisites_of_calc=xd | query | panels)
        kin = xd | query | panels | {self.input_port_ticket(p.get_index())
                                     for p in (self._poses, self._vels)}
        self.DeclareVectorOutputPort("section_rate_m2_per_s", geometry.n_samples,
                                     self._calc_section_rate, prerequisites_of_calc=kin)
        self.DeclareAbstractOutputPort(
            "lobe_forces", lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._calc_lobe_forces)

    def _calc_sections(self, context: Context, value) -> None:
        """(the held edge points' indices, their lobe sections: :func:`lobe_section.sections`
        on the obstacles at their poses now; None where none is held).

        The sections are a function of the held points and the plant's state alone (the
        depth caps are the panels' travel, and every obstacle is a geometry of the plant's
        bodies), and they are asked for twice a step on the same values under different
        cache tickets: the last result is kept with those values (:mod:`oopdrake.memo`).
        """
        x = context.get_discrete_state(self._index).get_value()
        held = np.flatnonzero(self.geometry.held(x))
        if len(held) == 0:
            value.set_value((held, None))
            return
        value.set_value(self._last_sections.get(
            bitwise_key(held, self._plant_state.Eval(context)),
            lambda: (held, self._sections_now(context, held))))

    def _sections_now(self, context: Context, held: np.ndarray):
        """The held points' lobe sections on the obstacles at their poses now."""
        g = self.geometry
        caps = g.depth_cap_m(self._panels.Eval(context)[: g.n_panels])[held]
        query = self._query.Eval(context)
        obstacles = []
        for gid, kind, params, radius, body in self._obstacles:
            X = query.GetPoseInWorld(gid)
            obstacles.append(Obstacle(kind, params, X.rotation().matrix(), X.translation(),
                                      body, radius))
        return sections(self._starts_W[held], self._normals_W[held], self._axis, caps,
                        g.wall_m, obstacles, self._points, self._strips[held])

    def _calc_section(self, context: Context, output) -> None:
        """Per edge point S, ∂S/∂h and the flat part on bodies (the free lobe's where not
        held): :meth:`SpillGeometry.free_section`'s layout."""
        g = self.geometry
        q = self._panels.Eval(context)[: g.n_panels]
        out = g.free_section(q)
        held, sec = self._sections.Eval(context)
        if sec is not None:
            m = g.n_samples
            out[held] = sec.section_m2
            out[m + held] = sec.dsection_dh_m
            out[2 * m + held] = sec.contact_m
        output.SetFromVector(out)

    def _load_velocities(self, context: Context, sec) -> np.ndarray:
        """Velocity (C × 3, m/s) of the bodies' material points where the section loads act."""
        poses, vels = self._poses.Eval(context), self._vels.Eval(context)
        out = np.zeros((len(sec.load_body), 3))
        for i in np.unique(sec.load_body):
            sel = sec.load_body == i
            V = vels[int(i)]
            r = sec.load_at_W[sel] - poses[int(i)].translation()[None, :]
            out[sel] = V.translational()[None, :] + cross3(V.rotational()[None, :], r)
        return out

    def _calc_section_rate(self, context: Context, output) -> None:
        """Per edge point dS/dt from the bodies' motion, m²/s (0 where not held; kept with
        the held points and the plant's state, as the sections are)."""
        held, sec = self._sections.Eval(context)
        if sec is None or not len(sec.load_body):
            output.SetFromVector(np.zeros(self.geometry.n_samples))
            return

        def compute() -> np.ndarray:
            out = np.zeros(self.geometry.n_samples)
            out[held] = sec.rate_m2_per_s(self._load_velocities(context, sec))
            return out
        output.SetFromVector(self._last_rates.get(
            bitwise_key(held, self._plant_state.Eval(context)), compute))

    def _calc_lobe_forces(self, context: Context, output) -> None:
        """Δp·∂V/∂x of the lobes on the obstacles' bodies (surface pressure and flanks)."""
        g = self.geometry
        held, sec = self._sections.Eval(context)
        gauge = float(self._pressure.Eval(context)[0]) - self._p_amb
        forces = []
        if gauge > 0.0 and sec is not None and len(sec.load_body):
            x = context.get_discrete_state(self._index).get_value()
            q = self._panels.Eval(context)[: g.n_panels]
            coef = g.point_coefficients_m(x, q)[held][sec.load_point]
            on = coef > 0.0
            if on.any():
                forces = forces_on_bodies(self._body_index, sec.load_body[on],
                                          sec.load_at_W[on],
                                          (gauge * coef[on])[:, None] * sec.load_W[on],
                                          self._poses.Eval(context))
        output.set_value(forces)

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
        section = self.GetOutputPort("section").Eval(context)
        x_next = self.geometry.step(x, q, held_now, gauge, self._period, section)
        discrete_state.get_mutable_vector(self._index).SetFromVector(x_next)
        return EventStatus.Succeeded()
