"""Head injury criterion (HIC) and the resultant of a 3-axis acceleration.

HIC = max over windows [t1, t2] with t2 − t1 ≤ max_window_s of
(t2 − t1)·[mean resultant head-CG acceleration in g over the window]^2.5 (docs/study.md §8,
FMVSS 208 S6.2).  Every window between two samples is searched, not only the widest one: the
widest window is not always the maximum (a short spike on a long low plateau).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from oopdrake.injury._validate import (
    FloatArray,
    as_1d,
    is_uniform,
    positive_scalar,
    same_length,
    strictly_increasing,
)

# Windows up to max_window_s·(1 + this) count, so that a window of exactly 15 ms built from
# floating-point sample times is not lost to rounding.
_WIDTH_RTOL = 1e-9


class HicResult(NamedTuple):
    """HIC value (dimensionless, from acceleration in g and time in s) and its window (s)."""

    value: float
    t1_s: float
    t2_s: float


def resultant(ax: ArrayLike, ay: ArrayLike, az: ArrayLike) -> FloatArray:
    """Resultant magnitude √(ax² + ay² + az²) of three equal-length component arrays (any unit).

    For HIC, filter each component (CFC 1000) first, then take the resultant.
    """
    where = "resultant"
    x = as_1d("ax", ax, where=where)
    y = as_1d("ay", ay, where=where)
    z = as_1d("az", az, where=where)
    same_length(where, ax=x, ay=y, az=z)
    return np.sqrt(x * x + y * y + z * z)


def _cumulative_trapezoid(t: FloatArray, a: FloatArray) -> FloatArray:
    out = np.empty_like(a)
    out[0] = 0.0
    np.cumsum(0.5 * (a[1:] + a[:-1]) * np.diff(t), out=out[1:])
    return out


def _best_of_offset(
    t: FloatArray, integral: FloatArray, k: int, wlim: float
) -> tuple[float, int] | None:
    """Best HIC among windows (t_i, t_i+k) no wider than ``wlim``: (value, i), or None."""
    width = t[k:] - t[:-k]
    d = integral[k:] - integral[:-k]
    ok = (width <= wlim) & (d > 0.0)
    if not ok.any():
        return None
    vals = np.zeros_like(d)
    vals[ok] = d[ok] ** 2.5 / width[ok] ** 1.5
    i = int(np.argmax(vals))
    return float(vals[i]), i


def hic(t_s: ArrayLike, a_g: ArrayLike, max_window_s: float = 0.015) -> HicResult:
    """HIC of the resultant head-CG acceleration ``a_g`` (g) sampled at times ``t_s`` (s).

    ``max_window_s`` is the longest window: 0.015 for HIC15, 0.036 for HIC36.  The window
    integral is the trapezoidal integral between samples; every sample pair (t_i, t_j) with
    0 < t_j − t_i ≤ max_window_s is searched (vectorised over window starts, one pass per window
    width in samples).  ``t_s`` must be strictly increasing; it need not be uniform, but a uniform
    ``t_s`` takes a faster path.  Windows whose mean acceleration is ≤ 0 contribute nothing; if no
    window has a positive mean the result is ``HicResult(0.0, t_s[0], t_s[0])``.
    """
    where = "hic"
    t = as_1d("t_s", t_s, min_len=2, where=where)
    a = as_1d("a_g", a_g, min_len=2, where=where)
    same_length(where, t_s=t, a_g=a)
    strictly_increasing("t_s", t, where=where)
    wmax = positive_scalar("max_window_s", max_window_s, where=where)
    wlim = wmax * (1.0 + _WIDTH_RTOL)

    n = t.size
    integral = _cumulative_trapezoid(t, a)
    best_val, best_i, best_j = 0.0, 0, 0

    if is_uniform(t):
        # Constant width per sample offset k: the best window of offset k is the one with the
        # largest integral, so only an argmax is needed per k.
        h = (t[-1] - t[0]) / (n - 1)
        # one offset more than the mean step allows: sample jitter may let it fit somewhere
        kmax = min(n - 1, int(np.floor(wlim / h)) + 1)
        for k in range(1, kmax + 1):
            d = integral[k:] - integral[:-k]
            i = int(np.argmax(d))
            if d[i] <= 0.0:
                continue
            width = t[i + k] - t[i]
            if width > wlim:  # only near the last offsets, within the uniformity jitter
                found = _best_of_offset(t, integral, k, wlim)
                if found is None:
                    continue
                val, i = found
            else:
                val = float(d[i] ** 2.5 / width**1.5)
            if val > best_val:
                best_val, best_i, best_j = val, i, i + k
    else:
        for k in range(1, n):
            width = t[k:] - t[:-k]
            ok = width <= wlim
            if not ok.any():
                break  # widths grow with k for every start, so no wider offset can fit
            d = integral[k:] - integral[:-k]
            ok &= d > 0.0
            if not ok.any():
                continue
            vals = np.zeros_like(d)
            vals[ok] = d[ok] ** 2.5 / width[ok] ** 1.5
            i = int(np.argmax(vals))
            if vals[i] > best_val:
                best_val, best_i, best_j = float(vals[i]), i, i + k

    return HicResult(best_val, float(t[best_i]), float(t[best_j]))
