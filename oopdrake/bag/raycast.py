"""Where does a ray enter a box, a capsule or an ellipsoid grown by a tolerance?

The side-wall spill (:mod:`oopdrake.bag.spill`) asks, each plant step, whether rays from the
bag's edge points along the deployment axis meet an obstacle within the strap length, and how
far along (the gap between the bag's face and the obstacle there). Sphere
tracing on the scene graph's point query answered it at ~0.3–0.6 ms a query, every one of
which also returned the bag's own 130 panels; a long-strap run spent 78 % of its time there.
The occupants and interiors are made of boxes, capsules and ellipsoids only, so the test is
done here in closed form, for all the rays of a step at once (numpy, no Drake):

* capsule (radius r, half length h along its z), grown to radius r + tol: a convex union of a
  finite cylinder and two spheres, so the ray enters it where it first enters one of the three
  (exact);
* box (half sizes): the box grown by tol on every side (slab test; exact but at the edges and
  corners, where the grown box reaches up to (√3 − 1)·tol further than the rounded one);
* ellipsoid (semi-axes a, b, c): the ellipsoid of semi-axes a + tol, b + tol, c + tol (a unit
  sphere in the frame scaled by them; its surface lies within tol of the true tol-offset
  surface).

The ``*_entry`` functions take the rays as start points ``p`` (m × 3, in the shape's frame G)
and a unit direction ``d`` (3, in G), and return, per ray, the distance along it at which it
enters the grown shape, m (0 for a start inside, ``inf`` for a ray that misses it). The
``*_hits`` functions say whether that is within ``length_m`` (the segment meets the shape).
"""

from __future__ import annotations

import numpy as np

_TINY = 1e-18


def _entry(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """First t ≥ 0 of the intervals [lo, hi] (inf where it is empty or behind the start)."""
    first = np.maximum(lo, 0.0)
    return np.where(first <= hi, first, np.inf)


def _quadratic_interval(a, b: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Where a·t² + 2·b·t + c ≤ 0 (a > 0): [lo, hi], empty (inf, −inf) where it never is."""
    disc = b * b - a * c
    root = np.sqrt(np.maximum(disc, 0.0))
    miss = disc < 0.0
    return np.where(miss, np.inf, (-b - root) / a), np.where(miss, -np.inf, (-b + root) / a)


def _sphere_interval(o: np.ndarray, d: np.ndarray, radius_m: float
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Where the rays o + t·d (|d| = 1) are inside the sphere of that radius at the origin."""
    return _quadratic_interval(1.0, o @ d, np.einsum("ij,ij->i", o, o) - radius_m * radius_m)


def capsule_entry(p: np.ndarray, d: np.ndarray, radius_m: float, half_length_m: float,
                  tol_m: float) -> np.ndarray:
    """Entry distance of rays into the capsule of radius r + tol round the axis z ∈ [−h, h]."""
    reach = radius_m + tol_m
    h = half_length_m
    best = np.full(len(p), np.inf)
    for z in (-h, h):  # the end spheres
        lo, hi = _sphere_interval(p - np.array([0.0, 0.0, z]), d, reach)
        best = np.minimum(best, _entry(lo, hi))
    if h > 0.0:  # the cylinder between them: inside its radius and between its end planes
        a = d[0] * d[0] + d[1] * d[1]
        c = p[:, 0] ** 2 + p[:, 1] ** 2 - reach * reach
        if a <= _TINY:  # along the axis: inside the radius for every t, or never
            lo = np.where(c <= 0.0, -np.inf, np.inf)
            hi = np.where(c <= 0.0, np.inf, -np.inf)
        else:
            lo, hi = _quadratic_interval(a, p[:, 0] * d[0] + p[:, 1] * d[1], c)
        if abs(d[2]) <= _TINY:
            inside = np.abs(p[:, 2]) <= h
            hi = np.where(inside, hi, -np.inf)
        else:
            t1, t2 = (-h - p[:, 2]) / d[2], (h - p[:, 2]) / d[2]
            lo = np.maximum(lo, np.minimum(t1, t2))
            hi = np.minimum(hi, np.maximum(t1, t2))
        best = np.minimum(best, _entry(lo, hi))
    return best


def box_entry(p: np.ndarray, d: np.ndarray, half_size_m: np.ndarray,
              tol_m: float) -> np.ndarray:
    """Entry distance of rays into the box |x_k| ≤ half_size_k + tol (slab test)."""
    h = np.asarray(half_size_m, float) + tol_m
    lo = np.full(len(p), -np.inf)
    hi = np.full(len(p), np.inf)
    for k in range(3):
        if abs(d[k]) < 1e-15:
            inside = np.abs(p[:, k]) <= h[k]
            hi = np.where(inside, hi, -np.inf)
            continue
        t1 = (-h[k] - p[:, k]) / d[k]
        t2 = (h[k] - p[:, k]) / d[k]
        lo = np.maximum(lo, np.minimum(t1, t2))
        hi = np.minimum(hi, np.maximum(t1, t2))
    return _entry(lo, hi)


def ellipsoid_entry(p: np.ndarray, d: np.ndarray, semi_axes_m: np.ndarray,
                    tol_m: float) -> np.ndarray:
    """Entry distance of rays into the ellipsoid of semi-axes ``semi_axes + tol``."""
    scale = 1.0 / (np.asarray(semi_axes_m, float) + tol_m)
    o = p * scale[None, :]
    v = d * scale
    return _entry(*_quadratic_interval(float(v @ v), o @ v, np.einsum("ij,ij->i", o, o) - 1.0))


def capsule_hits(p: np.ndarray, d: np.ndarray, length_m: np.ndarray, radius_m: float,
                 half_length_m: float, tol_m: float) -> np.ndarray:
    """Segments [p, p + length·d] within radius + tol of the axis segment z ∈ [−h, h]."""
    return capsule_entry(p, d, radius_m, half_length_m, tol_m) <= np.asarray(length_m, float)


def box_hits(p: np.ndarray, d: np.ndarray, length_m: np.ndarray, half_size_m: np.ndarray,
             tol_m: float) -> np.ndarray:
    """Segments [p, p + length·d] meeting the box |x_k| ≤ half_size_k + tol."""
    return box_entry(p, d, half_size_m, tol_m) <= np.asarray(length_m, float)


def ellipsoid_hits(p: np.ndarray, d: np.ndarray, length_m: np.ndarray,
                   semi_axes_m: np.ndarray, tol_m: float) -> np.ndarray:
    """Segments [p, p + length·d] meeting the ellipsoid of semi-axes ``semi_axes + tol``."""
    return ellipsoid_entry(p, d, semi_axes_m, tol_m) <= np.asarray(length_m, float)


# --- Shadows: where along a line in the mount plane the axial rays meet a shape -------------
#
# The sound lobe (:mod:`oopdrake.bag.lobe_section`) needs, for a line p0 + s·n on the mount
# (n ⊥ the ray direction a, both unit), the interval of s whose full axial line a·R meets the
# shape: the shape's shadow along a, cut by the line. Every shape here is convex, so its
# shadow is a convex region of the plane and the cut an interval [lo, hi] (lo > hi: empty).
# Start points are (m × 3) in the shape's frame G; n (m × 3) and a (3) too.

def _line_slab(p0_dot: np.ndarray, n_dot: np.ndarray, half: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
    """Where |p0_dot + s·n_dot| ≤ half along the lines: [lo, hi]."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (-half - p0_dot) / n_dot
        t2 = (half - p0_dot) / n_dot
    flat = np.abs(n_dot) < 1e-15
    inside = np.abs(p0_dot) <= half
    lo = np.where(flat, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2))
    hi = np.where(flat, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2))
    return lo, hi


def _rows(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    return np.einsum("ij,ij->i", x, y)


def ellipsoid_shadow(p0: np.ndarray, n: np.ndarray, a: np.ndarray, semi_axes_m: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Shadow interval of the ellipsoid along a, on the lines p0 + s·n: where the axial line's
    discriminant (o·v)² − (v·v)(o·o − 1), in the frame scaled to the unit sphere, is ≥ 0 — a
    quadratic in s with a lead ≤ 0 (Cauchy–Schwarz)."""
    scale = 1.0 / np.asarray(semi_axes_m, float)
    o, m, v = p0 * scale, n * scale, a * scale
    vv = float(v @ v)
    ov, mv = o @ v, m @ v
    quad_a = vv * _rows(m, m) - mv * mv
    quad_b = vv * _rows(o, m) - ov * mv
    quad_c = vv * (_rows(o, o) - 1.0) - ov * ov
    return _quadratic_interval(np.maximum(quad_a, 1e-30), quad_b, quad_c)


def capsule_shadow(p0: np.ndarray, n: np.ndarray, a: np.ndarray, radius_m: float,
                   half_length_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Shadow interval of the capsule along a on the lines p0 + s·n: the shadow is a stadium
    (the axis segment's shadow grown by the radius), the union of two discs and a band."""
    a = np.asarray(a, float)
    ends = (np.array([0.0, 0.0, -half_length_m]), np.array([0.0, 0.0, half_length_m]))
    los, his = [], []
    for end in ends:  # the end discs (n ⊥ a, |n| = 1)
        w = p0 - end[None, :]
        w = w - (w @ a)[:, None] * a[None, :]
        lo, hi = _quadratic_interval(1.0, _rows(w, n), _rows(w, w) - radius_m * radius_m)
        los.append(lo)
        his.append(hi)
    e = ends[1] - ends[0]
    e = e - (e @ a) * a
    length = float(np.linalg.norm(e))
    if length > 1e-12:  # the band: within the radius of the segment's line, beside it
        u = e / length
        nu = np.cross(a, u)
        w = p0 - ends[0][None, :]
        lo1, hi1 = _line_slab(w @ nu, n @ nu, np.full(len(p0), radius_m))
        lo2, hi2 = _line_slab(w @ u - 0.5 * length, n @ u, np.full(len(p0), 0.5 * length))
        los.append(np.maximum(lo1, lo2))
        his.append(np.minimum(hi1, hi2))
    lo, hi = np.array(los), np.array(his)
    empty = lo > hi
    return (np.where(empty, np.inf, lo).min(axis=0), np.where(empty, -np.inf, hi).max(axis=0))


def box_shadow(p0: np.ndarray, n: np.ndarray, a: np.ndarray, half_size_m: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
    """Shadow interval of the box along a on the lines p0 + s·n: the shadow is the zonogon of
    the three half-edges' shadows g_i, bounded by the slabs |ν_i·u| ≤ Σ_j |ν_i·g_j|, ν_i the
    plane's normal to g_i."""
    a = np.asarray(a, float)
    g = np.diag(np.asarray(half_size_m, float))
    g = g - np.outer(g @ a, a)  # rows: the half-edges' shadows
    lo = np.full(len(p0), -np.inf)
    hi = np.full(len(p0), np.inf)
    for i in range(3):
        norm = float(np.linalg.norm(g[i]))
        if norm < 1e-12:
            continue
        nu = np.cross(a, g[i] / norm)
        support = float(np.abs(g @ nu).sum())
        l1, h1 = _line_slab(p0 @ nu, n @ nu, np.full(len(p0), support))
        lo, hi = np.maximum(lo, l1), np.minimum(hi, h1)
    return lo, hi


# --- Outward normals at a surface point (in G) ------------------------------------------------

def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-300)


def ellipsoid_normal(x: np.ndarray, semi_axes_m: np.ndarray) -> np.ndarray:
    """Outward unit normal of the ellipsoid at surface points x (m × 3)."""
    return _unit(x / np.asarray(semi_axes_m, float) ** 2)


def capsule_normal(x: np.ndarray, radius_m: float, half_length_m: float) -> np.ndarray:
    """Outward unit normal of the capsule at surface points x (m × 3)."""
    axis = np.zeros_like(x)
    axis[:, 2] = np.clip(x[:, 2], -half_length_m, half_length_m)
    return _unit(x - axis)


def box_normal(x: np.ndarray, half_size_m: np.ndarray) -> np.ndarray:
    """Outward unit normal of the box at surface points x (m × 3): that of the face the point
    lies on (the one it is nearest to, relative to the half size)."""
    half = np.asarray(half_size_m, float)
    k = np.argmax(np.abs(x) - half[None, :], axis=1)
    out = np.zeros_like(x)
    out[np.arange(len(x)), k] = np.sign(x[np.arange(len(x)), k])
    return out


# --- Chords and kinks: where, along a line, the depth of a shape's surface changes form ---
#
# The lobe's thickness τ(s) = min(d(s), h) along a section is smooth but where it reaches h,
# where the ray starts inside the shape (d = 0), and where the ray's entry moves onto another
# part of the surface (a box's face, a capsule's end sphere). Those points are found here in
# closed form, as candidates: a spurious one (an exit, a point outside the shadow) only
# splits a smooth piece in two.

def _lead_safe(a: np.ndarray) -> np.ndarray:
    return np.where(np.abs(a) < 1e-30, 1e-30, a)


def ellipsoid_chord(p: np.ndarray, u: np.ndarray, semi_axes_m: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Where the lines p + t·u (rows) are inside the ellipsoid: [lo, hi]."""
    scale = 1.0 / np.asarray(semi_axes_m, float)
    o, v = p * scale, u * scale
    return _quadratic_interval(_lead_safe(_rows(v, v)), _rows(o, v), _rows(o, o) - 1.0)


def box_chord(p: np.ndarray, u: np.ndarray, half_size_m: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray]:
    """Where the lines p + t·u (rows) are inside the box: [lo, hi]."""
    half = np.asarray(half_size_m, float)
    lo = np.full(len(p), -np.inf)
    hi = np.full(len(p), np.inf)
    for k in range(3):
        l1, h1 = _line_slab(p[:, k], u[:, k], np.full(len(p), half[k]))
        lo, hi = np.maximum(lo, l1), np.minimum(hi, h1)
    return lo, hi


def capsule_chord(p: np.ndarray, u: np.ndarray, radius_m: float, half_length_m: float
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Where the lines p + t·u (rows, |u| = 1) are inside the capsule: [lo, hi]."""
    los, his = [], []
    for z in (-half_length_m, half_length_m):
        w = p - np.array([0.0, 0.0, z])[None, :]
        lo, hi = _quadratic_interval(1.0, _rows(w, u), _rows(w, w) - radius_m * radius_m)
        los.append(lo)
        his.append(hi)
    a = u[:, 0] ** 2 + u[:, 1] ** 2
    lo, hi = _quadratic_interval(_lead_safe(a), p[:, 0] * u[:, 0] + p[:, 1] * u[:, 1],
                                 p[:, 0] ** 2 + p[:, 1] ** 2 - radius_m * radius_m)
    round_ = a > 1e-30
    inside = p[:, 0] ** 2 + p[:, 1] ** 2 <= radius_m * radius_m
    lo = np.where(round_, lo, np.where(inside, -np.inf, np.inf))
    hi = np.where(round_, hi, np.where(inside, np.inf, -np.inf))
    l2, h2 = _line_slab(p[:, 2], u[:, 2], np.full(len(p), half_length_m))
    los.append(np.maximum(lo, l2))
    his.append(np.minimum(hi, h2))
    lo, hi = np.array(los), np.array(his)
    empty = lo > hi
    return (np.where(empty, np.inf, lo).min(axis=0), np.where(empty, -np.inf, hi).max(axis=0))


def _quadratic_roots(c2: np.ndarray, c1: np.ndarray, c0: np.ndarray) -> np.ndarray:
    """Real roots of c2·s² + c1·s + c0 (rows; nan where none), two columns (one where the
    equation is linear)."""
    disc = c1 * c1 - 4.0 * c2 * c0
    root = np.sqrt(np.maximum(disc, 0.0))
    quad = np.abs(c2) > 1e-14 * (np.abs(c1) + np.abs(c0) + 1e-300)
    with np.errstate(divide="ignore", invalid="ignore"):
        r1 = np.where(quad, (-c1 - root) / (2.0 * c2), -c0 / c1)
        r2 = np.where(quad, (-c1 + root) / (2.0 * c2), np.nan)
    bad = quad & (disc < 0.0)
    return np.column_stack([np.where(bad, np.nan, r1), np.where(bad, np.nan, r2)])


def box_face_switches(p0: np.ndarray, n: np.ndarray, a: np.ndarray,
                      half_size_m: np.ndarray) -> np.ndarray:
    """s on the lines p0 + s·n where the axial rays' entry moves from one face of the box to
    another (the near faces' entry distances, linear in s, cross): (m × 3), nan for none."""
    half = np.asarray(half_size_m, float)
    out = []
    for i, j in ((0, 1), (0, 2), (1, 2)):
        if abs(a[i]) < 1e-15 or abs(a[j]) < 1e-15:
            out.append(np.full(len(p0), np.nan))
            continue
        # t_k(s) = (−sign(a_k)·h_k − p0_k − s·n_k) / a_k
        ai, aj = a[i], a[j]
        c0 = (-np.sign(ai) * half[i] - p0[:, i]) / ai - (-np.sign(aj) * half[j] - p0[:, j]) / aj
        c1 = -n[:, i] / ai + n[:, j] / aj
        with np.errstate(divide="ignore", invalid="ignore"):
            out.append(np.where(np.abs(c1) > 1e-15, -c0 / c1, np.nan))
    return np.column_stack(out)


def capsule_junction_crossings(p0: np.ndarray, n: np.ndarray, a: np.ndarray,
                               radius_m: float, half_length_m: float) -> np.ndarray:
    """s on the lines p0 + s·n where the axial ray meets the capsule's cylinder at its
    junction with an end sphere, z = ±h (entry or exit; m × 4, nan for none): where the
    ray's entry moves between the cylinder and a sphere."""
    out = []
    big_a = a[0] ** 2 + a[1] ** 2
    for z in (-half_length_m, half_length_m):
        if abs(a[2]) < 1e-12:  # the ray keeps its z: the line crosses the junction's plane
            with np.errstate(divide="ignore", invalid="ignore"):
                s = np.where(np.abs(n[:, 2]) > 1e-15, (z - p0[:, 2]) / n[:, 2], np.nan)
            out.append(np.column_stack([s, np.full(len(p0), np.nan)]))
            continue
        tau0, tau1 = (z - p0[:, 2]) / a[2], -n[:, 2] / a[2]
        b0 = p0[:, 0] * a[0] + p0[:, 1] * a[1]
        b1 = n[:, 0] * a[0] + n[:, 1] * a[1]
        c0 = p0[:, 0] ** 2 + p0[:, 1] ** 2 - radius_m ** 2
        c1 = 2.0 * (p0[:, 0] * n[:, 0] + p0[:, 1] * n[:, 1])
        c2 = n[:, 0] ** 2 + n[:, 1] ** 2
        out.append(_quadratic_roots(big_a * tau1 ** 2 + 2.0 * b1 * tau1 + c2,
                                    2.0 * big_a * tau0 * tau1 + 2.0 * (b0 * tau1 + b1 * tau0)
                                    + c1,
                                    big_a * tau0 ** 2 + 2.0 * b0 * tau0 + c0))
    return np.concatenate(out, axis=1)
