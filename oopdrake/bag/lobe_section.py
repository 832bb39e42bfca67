"""The cross-section of a side-wall lobe that follows the obstacles it lies under.

A held edge point's lobe (:mod:`oopdrake.bag.spill`) runs out from the footprint edge along
the edge's outward normal n, flat on the mount, round a rim and back under whatever is above
it. At s out from the edge the axial ray from the mount meets the obstacles at a depth d(s)
(inf where it meets none); the lobe there is τ(s) = min(d(s), h) thick, h = min(q, q*) the
depth its face edge allows (q the edge panel's travel, q* = 2L/π the deepest a lobe of L of
fabric gets). Its L of fabric runs out f along the mount, f back along its top (the steps of
its top at outlines are not counted) and round a rim, a half circle t_r thick:
2·f + π·t_r/2 = L. The rim stands where the fabric runs out as the lobe unrolls from the
edge: at the first s where s + π/4·τ(s) reaches L/2 (t_r = τ(f)), or lodged against an
outline where τ steps up past it (t_r between the two sides). Then

    S = ∫₀^f τ(s) ds + π·t_r²/8       (m² per unit edge length), t_r = 4/π·(L/2 − f).

Under a plate at a uniform gap d this is the stadium g(min(d, h)) of the plain lobe
(``oopdrake.bag.spill.lobe_area_m2_per_m``); free, g(h); past an obstacle's outline the lobe
rises to h instead of pushing nothing. ∂S/∂f = τ(f) − t_r vanishes at a free rim, so S is
stationary in where its rim stands, and its pressure loads, the work of S (Δp·∂S/∂x,
virtual work: the gas's p·dV is the work done on the bodies and the panels), are pushes
only:

* where the lobe lies on a body (d < h), the surface pressure: w·N/(N·a) per quadrature
  weight w, at the point the ray meets the body, N its outward normal, a the axis (into
  the body; lateral where its surface is tilted);
* at an outline inside the section, or where the rim is lodged, the flank: the step of τ
  there times the outline's displacement along the section (from its slope across it, the
  mean over the strip of edge the point stands for: where a section is nearly tangent to an
  outline the slope at the line itself grows without bound), at the point where the ray
  grazes the body — the lobe's gas on the body's side, pushing it sideways into itself;
* where it is h thick, ∂S/∂h onto the edge panel's travel (returned; the spill applies it).

The integral is cut where τ is not smooth: at the outlines, and at the kinks found between
them (τ reaching h, a ray starting inside a body, the nearest body or the part of its
surface changing: bisection on a code of what sets τ, on a fixed grid of cells and probes
in between). Each piece is integrated by Gauss–Legendre in a cosine map (points crowd the
ends, where a round body's depth has a square-root slope); the points per piece are the
model's resolution (``docs/convergence.md``). No Drake here: obstacles come as poses and
shape parameters.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from oopdrake.bag import lobe_kernel

#: Gauss points per piece of a section (numerical choice; ``docs/convergence.md``).
SECTION_POINTS = 4
_KIND = {"box": lobe_kernel.BOX, "capsule": lobe_kernel.CAPSULE,
         "ellipsoid": lobe_kernel.ELLIPSOID}


@dataclass(frozen=True)
class Obstacle:
    """One convex obstacle the lobes can meet: its shape (``kind`` of ``box`` with half sizes,
    ``capsule`` with radius and half length, ``ellipsoid`` with semi-axes), its pose in the
    world and its body's index."""

    kind: str
    params: tuple
    R_WG: np.ndarray
    p_WG: np.ndarray
    body: int
    #: Radius of a sphere round p_WG holding the shape, m (for culling).
    radius_m: float


@dataclass(frozen=True)
class Sections:
    """The lobe sections of K edge points and their loads per unit gauge pressure and edge.

    ``section_m2`` S, ``dsection_dh_m`` ∂S/∂h, ``contact_m`` the flat part lying on bodies
    (K each); ``load_point`` (C: which edge point), ``load_body`` (C: body index),
    ``load_at_W`` (C × 3, m) and ``load_W`` (C × 3, m²: ∂S/∂x of a displacement x of the
    body's material point there), so that Δp × edge × ``load_W`` is the force.
    """

    section_m2: np.ndarray
    dsection_dh_m: np.ndarray
    contact_m: np.ndarray
    load_point: np.ndarray
    load_body: np.ndarray
    load_at_W: np.ndarray
    load_W: np.ndarray
    #: Where each lobe's rim stands, m out from the footprint edge (its flat part).
    flat_m: np.ndarray
    #: Whether each load is a flank's (at an outline) rather than the surface pressure.
    load_flank: np.ndarray

    def rate_m2_per_s(self, point_velocity_W: np.ndarray) -> np.ndarray:
        """dS/dt of each edge point from the bodies' motion (C × 3 velocities, m/s, of the
        material points at ``load_at_W``)."""
        return np.bincount(self.load_point, weights=np.einsum(
            "ij,ij->i", self.load_W, point_velocity_W), minlength=len(self.section_m2))


def stadium_m2(t_m: np.ndarray, strap_length_m: float) -> np.ndarray:
    """S of a section at a uniform thickness t ≤ 2L/π: t·L/2 − π·t²/8 (m²)."""
    return 0.5 * t_m * strap_length_m - math.pi * t_m * t_m / 8.0




def nodes(points: int) -> tuple[np.ndarray, np.ndarray]:
    """Quadrature on a piece mapped to [0, 1]: Gauss–Legendre in a cosine map, which crowds
    the points to both ends (where a round body's depth has a square-root slope at its
    outline), the weights scaled to sum to 1 (a constant is integrated exactly)."""
    xi, w = _nodes(points)
    return xi.copy(), w.copy()


@functools.cache
def _nodes(points: int) -> tuple[np.ndarray, np.ndarray]:
    """:func:`nodes`, computed once per point count (numpy's leggauss is slow)."""
    xi, wg = np.polynomial.legendre.leggauss(points)
    theta = 0.5 * math.pi * (xi + 1.0)
    mapped = wg * np.sin(theta)
    return 0.5 * (1.0 - np.cos(theta)), mapped / mapped.sum()


def sections(p0_W: np.ndarray, n_W: np.ndarray, axis_W: np.ndarray, h_m: np.ndarray,
             strap_length_m: float, obstacles: list[Obstacle], points: int = SECTION_POINTS,
             strip_m: float | np.ndarray = 2e-3) -> Sections:
    """The sections of the lobes at the edge points p0_W (K × 3, on the mount), running out
    along n_W (K × 3, ⊥ the axis), with their depth caps h_m (K, ≤ 2L/π): see the module.
    ``strip_m``: the width of edge each point stands for (the outlines' slopes across the
    section are taken over it; one for all or one per point)."""
    count = len(p0_W)
    j = len(obstacles)
    kinds = np.array([_KIND[o.kind] for o in obstacles], dtype=np.int64)
    prm = np.zeros((j, 3))
    for i, o in enumerate(obstacles):
        values = np.concatenate([np.atleast_1d(np.asarray(v, float)) for v in o.params])
        prm[i, : len(values)] = values
    rot = np.array([o.R_WG for o in obstacles], dtype=float).reshape(j, 3, 3)
    pos = np.array([o.p_WG for o in obstacles], dtype=float).reshape(j, 3)
    body = np.array([o.body for o in obstacles], dtype=np.int64)
    radius = np.array([o.radius_m for o in obstacles], dtype=float)
    xi, w = nodes(points)
    strip = np.ascontiguousarray(np.broadcast_to(np.asarray(strip_m, float), (count,)))
    out = [np.zeros(count) for _ in range(4)]
    size = max(64, count * (points * 24 + 8))
    while True:
        loads = (np.zeros(size, dtype=np.int64), np.zeros(size, dtype=np.int64),
                 np.zeros((size, 3)), np.zeros((size, 3)), np.zeros(size, dtype=np.bool_))
        used = lobe_kernel.sections_kernel(
            np.ascontiguousarray(p0_W, float), np.ascontiguousarray(n_W, float),
            np.ascontiguousarray(axis_W, float), np.ascontiguousarray(h_m, float),
            float(strap_length_m), strip, kinds, prm, rot, pos, body, radius, xi, w, *out,
            *loads)
        if used >= 0:
            break
        size *= 4
    point, bodies, at, vec, flank = (x[:used] for x in loads)
    return Sections(out[0], out[1], out[2], point, bodies, at, vec, out[3], flank)
