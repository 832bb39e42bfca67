"""Does a straight segment come within a tolerance of a box, a capsule or an ellipsoid?

The side-wall spill (:mod:`oopdrake.bag.spill`) asks, each plant step, whether rays from the
bag's edge points along the deployment axis meet an obstacle within the strap length. Sphere
tracing on the scene graph's point query answered it at ~0.3–0.6 ms a query, every one of
which also returned the bag's own 130 panels; a long-strap run spent 78 % of its time there.
The occupants and interiors are made of boxes, capsules and ellipsoids only, so the test is
done here in closed form, for all the rays of a step at once (numpy, no Drake):

* capsule (radius r, half length h along its z): the distance between the ray segment and the
  capsule's axis segment is at most r + tol (exact);
* box (half sizes): the segment meets the box grown by tol on every side (slab test; exact but
  at the edges and corners, where the grown box reaches up to (√3 − 1)·tol further than the
  rounded one);
* ellipsoid (semi-axes a, b, c): the segment meets the ellipsoid of semi-axes a + tol, b + tol,
  c + tol (the closest point of the segment in the scaled frame, where that ellipsoid is the
  unit sphere; its surface lies within tol of the true tol-offset surface).

Each function takes the segments as start points ``p`` (m × 3, in the shape's frame G), a
unit direction ``d`` (3, in G) and lengths ``length_m`` (m), and returns a bool per segment.
"""

from __future__ import annotations

import numpy as np


def capsule_hits(p: np.ndarray, d: np.ndarray, length_m: np.ndarray, radius_m: float,
                 half_length_m: float, tol_m: float) -> np.ndarray:
    """Segments [p, p + length·d] within radius + tol of the axis segment z ∈ [−h, h]."""
    d1 = d[None, :] * length_m[:, None]  # the rays
    p2 = np.array([0.0, 0.0, -half_length_m])
    d2 = np.array([0.0, 0.0, 2.0 * half_length_m])  # the capsule's axis
    r = p - p2
    a = np.einsum("ij,ij->i", d1, d1)
    e = float(d2 @ d2)
    f = r @ d2
    c = np.einsum("ij,ij->i", d1, r)
    b = d1 @ d2
    tiny = 1e-18
    point_ray = a <= tiny
    # Closest points of two segments (Ericson, Real-Time Collision Detection, §5.1.9).
    if e <= tiny:  # the capsule is a sphere
        s = np.where(point_ray, 0.0, np.clip(-c / np.where(point_ray, 1.0, a), 0.0, 1.0))
        t = np.zeros_like(s)
    else:
        denom = a * e - b * b
        parallel = denom <= tiny * np.maximum(a * e, tiny)
        s = np.where(parallel, 0.0,
                     np.clip((b * f - c * e) / np.where(parallel, 1.0, denom), 0.0, 1.0))
        t = (b * s + f) / e
        below, above = t < 0.0, t > 1.0
        safe_a = np.where(point_ray, 1.0, a)
        s = np.where(below, np.clip(-c / safe_a, 0.0, 1.0), s)
        s = np.where(above, np.clip((b - c) / safe_a, 0.0, 1.0), s)
        t = np.clip(t, 0.0, 1.0)
        s = np.where(point_ray, 0.0, s)
        t = np.where(point_ray, np.clip(f / e, 0.0, 1.0), t)
    gap = p + d1 * s[:, None] - (p2[None, :] + d2[None, :] * t[:, None])
    reach = radius_m + tol_m
    return np.einsum("ij,ij->i", gap, gap) <= reach * reach


def box_hits(p: np.ndarray, d: np.ndarray, length_m: np.ndarray, half_size_m: np.ndarray,
             tol_m: float) -> np.ndarray:
    """Segments [p, p + length·d] meeting the box |x_k| ≤ half_size_k + tol (slab test)."""
    h = np.asarray(half_size_m, float) + tol_m
    lo = np.zeros(len(p))
    hi = np.asarray(length_m, float).copy()
    for k in range(3):
        if abs(d[k]) < 1e-15:
            inside = np.abs(p[:, k]) <= h[k]
            hi = np.where(inside, hi, -1.0)
            continue
        t1 = (-h[k] - p[:, k]) / d[k]
        t2 = (h[k] - p[:, k]) / d[k]
        lo = np.maximum(lo, np.minimum(t1, t2))
        hi = np.minimum(hi, np.maximum(t1, t2))
    return lo <= hi


def ellipsoid_hits(p: np.ndarray, d: np.ndarray, length_m: np.ndarray,
                   semi_axes_m: np.ndarray, tol_m: float) -> np.ndarray:
    """Segments [p, p + length·d] meeting the ellipsoid of semi-axes ``semi_axes + tol``."""
    scale = 1.0 / (np.asarray(semi_axes_m, float) + tol_m)
    o = p * scale[None, :]
    v = d * scale
    vv = float(v @ v)
    t = np.clip(-(o @ v) / vv, 0.0, np.asarray(length_m, float))
    closest = o + t[:, None] * v[None, :]
    return np.einsum("ij,ij->i", closest, closest) <= 1.0
