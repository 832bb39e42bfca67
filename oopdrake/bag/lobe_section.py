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
  there times the outline's displacement along the section (from its slope across it), at
  the point where the ray grazes the body — the lobe's gas on the body's side, pushing
  it sideways into itself;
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

import math
from dataclasses import dataclass

import numpy as np

from oopdrake.bag.raycast import (
    box_chord,
    box_entry,
    box_face_switches,
    box_normal,
    box_shadow,
    capsule_chord,
    capsule_entry,
    capsule_junction_crossings,
    capsule_normal,
    capsule_shadow,
    ellipsoid_chord,
    ellipsoid_entry,
    ellipsoid_normal,
    ellipsoid_shadow,
)

#: Gauss points per piece of a section (numerical choice; ``docs/convergence.md``).
SECTION_POINTS = 4
#: Bisection steps locating a crossover of two bodies' depths inside a piece (numerical
#: choice: 2⁻²⁰ of the piece, far below what moves the integral).
_CROSS_ITERATIONS = 20
#: Most false-position steps for a rim standing inside a piece.
_RIM_ITERATIONS = 40
#: How far inside / outside an outline the flank's depths are read, m (numerical choice).
_NUDGE_M = 1e-7
#: Line shift for the outline's slope across the section, m (central difference).
_SHIFT_M = 1e-5
#: Smallest |N·a| of a surface-pressure point (against a division by zero only: the cosine
#: map gives a grazing point a weight that vanishes as fast).
_MIN_COSINE = 1e-9

_KINDS = {
    "box": (box_entry, box_shadow, box_normal, box_chord),
    "capsule": (capsule_entry, capsule_shadow, capsule_normal, capsule_chord),
    "ellipsoid": (ellipsoid_entry, ellipsoid_shadow, ellipsoid_normal, ellipsoid_chord),
}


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

    def rate_m2_per_s(self, point_velocity_W: np.ndarray) -> np.ndarray:
        """dS/dt of each edge point from the bodies' motion (C × 3 velocities, m/s, of the
        material points at ``load_at_W``)."""
        return np.bincount(self.load_point, weights=np.einsum(
            "ij,ij->i", self.load_W, point_velocity_W), minlength=len(self.section_m2))


def stadium_m2(t_m: np.ndarray, strap_length_m: float) -> np.ndarray:
    """S of a section at a uniform thickness t ≤ 2L/π: t·L/2 − π·t²/8 (m²)."""
    return 0.5 * t_m * strap_length_m - math.pi * t_m * t_m / 8.0


class _Scene:
    """The obstacles near a set of section lines, in their own frames."""

    def __init__(self, obstacles: list[Obstacle], p0_W: np.ndarray, n_W: np.ndarray,
                 axis_W: np.ndarray, h_m: np.ndarray, reach_m: np.ndarray) -> None:
        ends = p0_W + reach_m[:, None] * n_W
        lift = float(h_m.max(initial=0.0)) * axis_W[None, :]
        corners = np.concatenate([p0_W, ends, p0_W + lift, ends + lift])
        lo, hi = corners.min(axis=0, initial=np.inf), corners.max(axis=0, initial=-np.inf)
        self.near = [o for o in obstacles
                     if np.linalg.norm(o.p_WG - np.clip(o.p_WG, lo, hi)) <= o.radius_m]
        self.axis_W = axis_W
        self.p0_W, self.n_W = p0_W, n_W

    def frame(self, o: Obstacle, p_W: np.ndarray) -> np.ndarray:
        return (p_W - o.p_WG[None, :]) @ o.R_WG

    def shadow(self, o: Obstacle, k: np.ndarray, shift_W: np.ndarray | None = None):
        """(lo, hi) of obstacle o's shadow on the lines k (shifted in the world by shift)."""
        p0 = self.p0_W[k] if shift_W is None else self.p0_W[k] + shift_W
        shadow = _KINDS[o.kind][1]
        return shadow(self.frame(o, p0), self.n_W[k] @ o.R_WG, o.R_WG.T @ self.axis_W,
                      *o.params)

    def depth(self, k: np.ndarray, s: np.ndarray, windows: list | None = None):
        """(depth m, inf for none; body, −1; outward normal N_W; the point met, world; which
        of ``near``, −1; the part of its surface, :func:`_surface_part`) of the axial rays
        from the mount at s along the lines k, on the
        nearest obstacle. ``windows``: per near obstacle its (lo, hi) per line, to test only
        the rays inside its shadow."""
        p_W = self.p0_W[k] + s[:, None] * self.n_W[k]
        best = np.full(len(k), np.inf)
        body = np.full(len(k), -1)
        normal = np.zeros((len(k), 3))
        which = np.full(len(k), -1)
        part = np.zeros(len(k), dtype=int)
        for j, o in enumerate(self.near):
            if windows is None:
                sel = np.arange(len(k))
            else:
                lo, hi = windows[j]
                sel = np.flatnonzero((s >= lo[k] - 1e-9) & (s <= hi[k] + 1e-9))
            if len(sel) == 0:
                continue
            entry, _, outward, _ = _KINDS[o.kind]
            p_G = self.frame(o, p_W[sel])
            a_G = o.R_WG.T @ self.axis_W
            t = entry(p_G, a_G, *o.params, 0.0)
            closer = t < best[sel]
            if not closer.any():
                continue
            sel, t, p_G = sel[closer], t[closer], p_G[closer]
            best[sel] = t
            body[sel] = o.body
            which[sel] = j
            x_G = p_G + t[:, None] * a_G[None, :]
            normal[sel] = outward(x_G, *o.params) @ o.R_WG.T
            part[sel] = _surface_part(o, x_G)
        met = p_W + np.where(np.isfinite(best), best, 0.0)[:, None] * self.axis_W[None, :]
        return best, body, normal, met, which, part


    def depth_of(self, owner: np.ndarray, k: np.ndarray, s: np.ndarray,
                 surface: bool = True):
        """(depth m, inf for a miss; outward normal N_W; the point met, world; surface part)
        of the axial rays at s on the lines k, each on the one obstacle ``owner`` names (its
        index in ``near``; none below 0); the depth alone without ``surface``."""
        best = np.full(len(k), np.inf)
        normal = np.zeros((len(k), 3))
        part = np.zeros(len(k), dtype=int)
        p_W = self.p0_W[k] + s[:, None] * self.n_W[k]
        for j in np.unique(owner[owner >= 0]):
            sel = np.flatnonzero(owner == j)
            o = self.near[j]
            entry, _, outward, _ = _KINDS[o.kind]
            p_G = self.frame(o, p_W[sel])
            a_G = o.R_WG.T @ self.axis_W
            t = entry(p_G, a_G, *o.params, 0.0)
            best[sel] = t
            if not surface:
                continue
            hit = np.isfinite(t)
            x_G = p_G + np.where(hit, t, 0.0)[:, None] * a_G[None, :]
            normal[sel] = outward(x_G, *o.params) @ o.R_WG.T
            part[sel] = _surface_part(o, x_G)
        met = p_W + np.where(np.isfinite(best), best, 0.0)[:, None] * self.axis_W[None, :]
        return best, normal, met, part

    def candidates(self, j: int, k: np.ndarray, h_m: np.ndarray) -> np.ndarray:
        """Where, on the lines k, τ may stop being smooth under obstacle j (m × c, nan for
        none; :mod:`oopdrake.bag.raycast`'s chords and kinks): the depth reaching h and 0,
        and the ray's entry changing part of the surface."""
        o = self.near[j]
        chord = _KINDS[o.kind][3]
        n_G = self.n_W[k] @ o.R_WG
        a_G = o.R_WG.T @ self.axis_W
        cols = []
        for lift in (h_m[k], np.zeros(len(k))):
            p_G = self.frame(o, self.p0_W[k] + lift[:, None] * self.axis_W[None, :])
            lo, hi = chord(p_G, n_G, *o.params)
            cols += [lo, hi]
        p0_G = self.frame(o, self.p0_W[k])
        out = np.column_stack(cols)
        if o.kind == "box":
            out = np.column_stack([out, box_face_switches(p0_G, n_G, a_G, *o.params)])
        elif o.kind == "capsule":
            out = np.column_stack([out, capsule_junction_crossings(p0_G, n_G, a_G, *o.params)])
        return np.where(np.isfinite(out), out, np.nan)


def _surface_part(o: Obstacle, x_G: np.ndarray) -> np.ndarray:
    """Which smooth part of the obstacle's surface the points x_G (in its frame) lie on: a
    box's face (0–5), a capsule's end sphere or cylinder (0–2), an ellipsoid's one (0)."""
    if o.kind == "box":
        half = np.asarray(o.params[0], float)
        axis = np.argmax(np.abs(x_G) - half[None, :], axis=1)
        return 2 * axis + (x_G[np.arange(len(x_G)), axis] > 0.0)
    if o.kind == "capsule":
        half_length = o.params[1]
        return np.where(x_G[:, 2] < -half_length, 0, np.where(x_G[:, 2] > half_length, 2, 1))
    return np.zeros(len(x_G), dtype=int)


def _outline_slope(scene: _Scene, o: Obstacle, k: np.ndarray, which: int,
                   side_W: np.ndarray) -> np.ndarray:
    """d s_e / d y of obstacle o's shadow end (``which``: 0 the near end, 1 the far one) on the
    lines k, y across the section along ``side_W``: the outline's slope (central difference)."""
    plus = scene.shadow(o, k, _SHIFT_M * side_W[k])[which]
    minus = scene.shadow(o, k, -_SHIFT_M * side_W[k])[which]
    return (plus - minus) / (2.0 * _SHIFT_M)


def _nodes(start: np.ndarray, width: np.ndarray, points: int
           ) -> tuple[np.ndarray, np.ndarray]:
    """Quadrature points and weights (flat, ``points`` per piece) of the pieces [start,
    start + width]: Gauss–Legendre in a cosine map, which crowds the points to both ends
    (where a round body's depth has a square-root slope at its outline), the weights scaled
    to sum to the width (a constant is integrated exactly)."""
    xi, wg = np.polynomial.legendre.leggauss(points)
    theta = 0.5 * math.pi * (xi + 1.0)
    mapped = wg * np.sin(theta)
    s = start[:, None] + width[:, None] * (0.5 * (1.0 - np.cos(theta)))[None, :]
    return s.ravel(), (width[:, None] * (mapped / mapped.sum())[None, :]).ravel()


#: Owners of a piece of the section that no obstacle sets: the lobe's cap (τ = h) and a
#: ray starting inside an obstacle (τ = 0).
_CAP, _INSIDE = -2, -3


def _owner(scene: _Scene, k: np.ndarray, s: np.ndarray, windows: list, h_m: np.ndarray):
    """(owner, surface part, depth m) at s on the lines k: which obstacle sets τ there, or
    ``_CAP`` / ``_INSIDE``."""
    d, _, _, _, which, part = scene.depth(k, s, windows)
    owner = np.where(d >= h_m[k], _CAP, np.where(d <= 0.0, _INSIDE, which))
    return owner, np.where(owner >= 0, part, 0), d


def _tau(scene: _Scene, owner: np.ndarray, k: np.ndarray, s: np.ndarray, h_m: np.ndarray,
         surface: bool = False):
    """(τ m, depth m, N_W, point met) at s on the lines k within pieces of those owners (the
    normal and the point only with ``surface``)."""
    d, normal, met, _ = scene.depth_of(owner, k, s, surface)
    tau = np.where(owner == _CAP, h_m[k],
                   np.where(owner == _INSIDE, 0.0, np.minimum(d, h_m[k])))
    return tau, d, normal, met


def _sorted(marks: np.ndarray, tags: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    order = np.argsort(marks, axis=1, kind="stable")
    return np.take_along_axis(marks, order, axis=1), np.take_along_axis(tags, order, axis=1)


def _marks(scene: _Scene, windows: list, h_m: np.ndarray, half: float):
    """Per line, sorted points of [0, L/2] between which τ is smooth (all but crossovers of
    two bodies' depths, :func:`_pieces` finds those) and per point the outline it is
    (2·near index + end, −1 for none)."""
    count = len(h_m)
    marks = [np.zeros((count, 1)), np.full((count, 1), half)]
    tags = [np.full((count, 2), -1)]
    for j, (lo, hi) in enumerate(windows):
        live = (lo < hi) & (hi > 0.0) & (lo < half)
        if not live.any():
            continue
        kj = np.flatnonzero(live)
        for e, end in enumerate((lo, hi)):
            marks.append(end[:, None])
            tags.append(np.where(live, 2 * j + e, -1)[:, None])
        found = scene.candidates(j, kj, h_m)
        inner = np.full((count, found.shape[1]), np.nan)
        inner[kj] = np.where((found > lo[kj, None]) & (found < hi[kj, None]), found, np.nan)
        marks.append(inner)
        tags.append(np.full(inner.shape, -1))
    marks, tags = np.concatenate(marks, axis=1), np.concatenate(tags, axis=1)
    outside = ~((marks > 0.0) & (marks < half))
    outside[:, :2] = False
    marks = np.where(outside, half, marks)
    tags = np.where(outside, -1, tags)
    return _sorted(marks, tags)


def _pieces(scene: _Scene, windows: list, h_m: np.ndarray, half: float):
    """(marks, tags, owner of each piece between consecutive marks): :func:`_marks` and the
    crossovers of two bodies' depths inside them, found by bisection where a piece's ends
    and its middle have different owners."""
    marks, tags = _marks(scene, windows, h_m, half)
    count = len(h_m)
    for _ in range(3):
        left, right = marks[:, :-1], marks[:, 1:]
        valid = right - left > 1e-12
        kp, rows = np.nonzero(valid)
        a, b = left[valid], right[valid]
        mid = 0.5 * (a + b)
        owner_mid, part_mid, _ = _owner(scene, kp, mid, windows, h_m)
        owner = np.full(left.shape, _CAP)
        owner[kp, rows] = owner_mid
        wide = b - a > 4.0 * _NUDGE_M
        kw = kp[wide]
        ends = np.concatenate([a[wide] + _NUDGE_M, b[wide] - _NUDGE_M])
        own_e, part_e, _ = _owner(scene, np.concatenate([kw, kw]), ends, windows, h_m)
        ref_o = np.concatenate([owner_mid[wide]] * 2)
        ref_p = np.concatenate([part_mid[wide]] * 2)
        bad = (own_e != ref_o) | (part_e != ref_p)
        if not bad.any():
            return marks, tags, owner
        # Two bodies' depths cross between each differing end and the middle: bisect on
        # which of the two is nearer, evaluating those two only.
        k_b = np.concatenate([kw, kw])[bad]
        lo_b = ends[bad]
        hi_b = np.concatenate([mid[wide]] * 2)[bad]
        o_end, o_mid = own_e[bad], ref_o[bad]
        both = np.concatenate([o_end, o_mid])
        kk = np.concatenate([k_b, k_b])
        for _ in range(_CROSS_ITERATIONS):
            c = 0.5 * (lo_b + hi_b)
            d = scene.depth_of(both, kk, np.concatenate([c, c]), surface=False)[0]
            d_end, d_mid = d[: len(c)], d[len(c):]
            like_end = d_end < d_mid
            lo_b, hi_b = np.where(like_end, c, lo_b), np.where(like_end, hi_b, c)
        per_line = np.bincount(k_b, minlength=count)
        order = np.argsort(k_b, kind="stable")
        slot = np.empty(len(k_b), dtype=int)
        slot[order] = np.arange(len(k_b)) - np.repeat(np.cumsum(per_line) - per_line, per_line)
        extra = np.full((count, int(per_line.max())), half)
        extra[k_b, slot] = 0.5 * (lo_b + hi_b)
        marks, tags = _sorted(np.concatenate([marks, extra], axis=1),
                              np.concatenate([tags, np.full(extra.shape, -1)], axis=1))
    left, right = marks[:, :-1], marks[:, 1:]
    kp, rows = np.nonzero(right - left > 1e-12)
    owner = np.full(left.shape, _CAP)
    owner[kp, rows] = _owner(scene, kp, 0.5 * (left + right)[kp, rows], windows, h_m)[0]
    return marks, tags, owner


def _rim(scene: _Scene, h_m: np.ndarray, half: float, marks: np.ndarray, tags: np.ndarray,
         owner: np.ndarray):
    """Where each lobe's rim stands, f: the first s where s + π/4·τ(s) reaches L/2, and the
    outline it is lodged at (tag; −1 where the rim stands free)."""
    count = len(h_m)
    k_all = np.arange(count)
    left, right = marks[:, :-1], marks[:, 1:]
    valid = right - left > 1e-12
    kp, rows = np.nonzero(valid)
    a = np.minimum(left[valid] + _NUDGE_M, 0.5 * (left + right)[valid])
    b = np.maximum(right[valid] - _NUDGE_M, 0.5 * (left + right)[valid])
    own = owner[valid]
    tau_a = _tau(scene, own, kp, a, h_m)[0]
    tau_b = _tau(scene, own, kp, b, h_m)[0]
    f_a = np.full(left.shape, -np.inf)
    f_b = np.full(left.shape, -np.inf)
    f_a[kp, rows] = a + 0.25 * math.pi * tau_a - half
    f_b[kp, rows] = b + 0.25 * math.pi * tau_b - half
    seq = np.empty((count, 2 * left.shape[1]))
    seq[:, 0::2], seq[:, 1::2] = f_a, f_b
    reached = seq >= -1e-12
    reached[:, -1] = True
    first = np.argmax(reached, axis=1)
    piece = first // 2
    at_left = first % 2 == 0
    f = left[k_all, piece].copy()
    lodged = np.where(at_left & (left[k_all, piece] > 0.0), tags[k_all, piece], -1)
    k = np.flatnonzero(~at_left)
    if len(k):  # inside a piece τ is smooth: Illinois false position on F − L/2
        own = owner[k, piece[k]]
        lo = np.minimum(left[k, piece[k]] + _NUDGE_M, 0.5 * (left + right)[k, piece[k]])
        hi = np.maximum(right[k, piece[k]] - _NUDGE_M, 0.5 * (left + right)[k, piece[k]])
        flo, fhi = f_a[k, piece[k]], f_b[k, piece[k]]
        side = np.zeros(len(k))
        for _ in range(_RIM_ITERATIONS):
            if np.all(np.minimum(np.abs(flo), np.abs(fhi)) < 1e-13):
                break
            denom = np.where(fhi != flo, fhi - flo, 1.0)
            c = np.clip(np.where(fhi != flo, hi - fhi * (hi - lo) / denom, 0.5 * (lo + hi)),
                        lo, hi)
            fc = c + 0.25 * math.pi * _tau(scene, own, k, c, h_m)[0] - half
            low = fc < 0.0
            fhi = np.where(low & (side == -1), 0.5 * fhi, fhi)
            flo = np.where(~low & (side == 1), 0.5 * flo, flo)
            lo, flo = np.where(low, c, lo), np.where(low, fc, flo)
            hi, fhi = np.where(low, hi, c), np.where(low, fhi, fc)
            side = np.where(low, -1, 1)
        f[k] = np.where(np.abs(flo) < np.abs(fhi), lo, hi)
    return f, lodged


def sections(p0_W: np.ndarray, n_W: np.ndarray, axis_W: np.ndarray, h_m: np.ndarray,
             strap_length_m: float, obstacles: list[Obstacle],
             points: int = SECTION_POINTS) -> Sections:
    """The sections of the lobes at the edge points p0_W (K × 3, on the mount), running out
    along n_W (K × 3, ⊥ the axis), with their depth caps h_m (K, ≤ 2L/π): see the module."""
    half = 0.5 * strap_length_m
    count = len(p0_W)
    k_all = np.arange(count)
    a = axis_W
    scene = _Scene(obstacles, p0_W, n_W, a, h_m, np.full(count, half))
    windows = [scene.shadow(o, k_all) for o in scene.near]
    marks, tags, owner = _pieces(scene, windows, h_m, half)
    f, lodged = _rim(scene, h_m, half, marks, tags, owner)
    rim = (4.0 / math.pi) * (half - f)
    # ∫₀^f τ ds over the smooth pieces.
    start = marks[:, :-1]
    stop = np.minimum(marks[:, 1:], f[:, None])
    piece = stop - start > 1e-12
    kp = np.nonzero(piece)[0]
    sq, wq = _nodes(start[piece], (stop - start)[piece], points)
    kq = np.repeat(kp, points)
    oq = np.repeat(owner[piece], points)
    tau, d, normal, met = _tau(scene, oq, kq, sq, h_m, surface=True)
    on = oq >= 0
    section = (np.bincount(kq, weights=wq * tau, minlength=count)
               + math.pi * rim * rim / 8.0)
    dsdh = np.bincount(kq, weights=wq * (oq == _CAP), minlength=count)
    contact = np.bincount(kq, weights=wq * on, minlength=count)
    # Loads: the surface pressure where the lobe lies on a body ...
    cos = np.minimum(np.einsum("ij,j->i", normal[on], a), -_MIN_COSINE)
    point, at = [kq[on]], [met[on]]
    bodies = [np.array([o.body for o in scene.near] + [-1])[oq[on]]]
    load = [(wq[on] / cos)[:, None] * normal[on]]
    # ... and at each outline inside the section (or the rim lodged at one), the step of the
    # lobe's thickness there times the outline's displacement along the section.
    kf, cf = np.nonzero((tags >= 0) & (((marks > 0.0) & (marks < f[:, None]))
                                       | (tags == lodged[:, None])))
    if len(kf):
        s_e, tag = marks[kf, cf], tags[kf, cf]
        j, end = tag // 2, tag % 2
        at_rim = tag == lodged[kf]
        step = np.where(end == 0, _NUDGE_M, -_NUDGE_M)  # into the obstacle's shadow
        d_in, _, _, x_in, j_in, _ = scene.depth(kf, s_e + step, windows)
        d_out = scene.depth(kf, s_e - step, windows)[0]
        d_far = scene.depth_of(j, kf, s_e + 4.0 * step, surface=False)[0]
        # At a round outline d(s) has a square-root slope: extrapolate to the graze.
        graze = np.where(np.isfinite(d_far), 2.0 * d_in - d_far, d_in)
        inside, outside = np.minimum(graze, h_m[kf]), np.minimum(d_out, h_m[kf])
        before = np.where(end == 0, outside, inside)
        after = np.where(at_rim, rim[kf], np.where(end == 0, inside, outside))
        jump = before - after  # ∂S/∂s_e
        live = (np.abs(jump) > 0.0) & (j_in == j) & np.isfinite(d_in)
        side = np.cross(a[None, :], n_W)
        for jj in np.unique(j[live]):
            sel = np.flatnonzero(live & (j == jj))
            o = scene.near[jj]
            for e in (0, 1):
                se = sel[end[sel] == e]
                if len(se) == 0:
                    continue
                slope = _outline_slope(scene, o, kf[se], e, side)
                point.append(kf[se])
                bodies.append(np.full(len(se), o.body))
                at.append(x_in[se])
                load.append(jump[se, None] * (n_W[kf[se]] - slope[:, None] * side[kf[se]]))
    return Sections(section, dsdh, contact, np.concatenate(point).astype(int),
                    np.concatenate(bodies).astype(int), np.concatenate(at).reshape(-1, 3),
                    np.concatenate(load).reshape(-1, 3), f)
