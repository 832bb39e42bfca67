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
