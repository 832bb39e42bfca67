"""SAE J211-1 (Appendix C) channel-frequency-class (CFC) filter.

The filter is the J211 2-pole Butterworth low-pass, run forward and then backward over the data
(a phaseless 4-pole filter).  The coefficients are exactly the J211-1 Appendix C ones
(docs/study.md §8)::

    wd = 2·π·CFC·2.0775          wa = tan(wd·T/2)
    a0 = wa²/(1+√2·wa+wa²)        a1 = 2·a0      a2 = a0
    b1 = −2·(wa²−1)/(1+√2·wa+wa²)    b2 = (−1+√2·wa−wa²)/(1+√2·wa+wa²)
    Y[t] = a0·X[t] + a1·X[t−1] + a2·X[t−2] + b1·Y[t−1] + b2·Y[t−2]

This equals a bilinear-transform 2nd-order Butterworth with its −3 dB point pre-warped to
2.0775·CFC per pass, so the forward-backward pair is −3 dB at ≈1.667·CFC (J211's F_H) and
within −0.23 dB at the class frequency.  Note that ISO 6487 (and pyisomme, both its "ISO-6487"
and its "SAE-J211-1" methods) use 1.25·5/3 = 2.0833 instead of J211's 2.0775.

Ends.  J211 asks for pre-event data so that the filter start-up transient falls outside the
event.  Simulated channels usually start at the event, so both ends are extended by an *odd
(point) reflection* about the end sample, ``x_pad[-k] = 2·x[0] − x[k]`` (likewise at the far
end), which keeps the end value and slope continuous; the extension is
``max(100 samples, 10 ms)`` long, capped at ``len(x) − 1`` (the ISO 6487 Annex A amount, also
what pyisomme's ISO-6487 method uses).  Each pass then starts from the filter's steady state
for a straight line fitted to its first few input samples (level and slope), so constants and
ramps pass unchanged and any remaining start-up transient decays inside the padding, which is
cut off again.

Sampling rate.  The bilinear design is undefined once wd·T/2 ≥ π/2 (fs ≤ 4.155·CFC).  Well
before that the digital response departs from the analogue corridor, so this module requires
``fs ≥ 10·CFC`` (the sampling-rate recommendation that J211-1 implementations state, e.g. 10 kHz
for CFC 1000) and raises ValueError below it.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike
from scipy.signal import lfilter

from oopdrake.injury._validate import FloatArray, as_1d, positive_scalar

#: The SAE J211-1 channel frequency classes this filter accepts.
CFC_CLASSES: tuple[int, ...] = (60, 180, 600, 1000)

#: J211-1 Appendix C design-frequency factor: wd = 2·π·CFC·2.0775 rad/s.
J211_WD_FACTOR = 2.0775

#: Minimum sampling rate as a multiple of the class: fs ≥ 10·CFC.
MIN_SAMPLE_RATE_PER_CFC = 10.0

#: End extension: at least this many samples ...
PAD_MIN_SAMPLES = 100
#: ... and at least this long (s), capped at len(x) − 1.
PAD_MIN_DURATION_S = 0.010

# Samples used to fit the level and slope that set each pass's initial state.
_ZI_FIT_SAMPLES = 8


def _check_cfc(cfc: int, where: str) -> int:
    if isinstance(cfc, bool) or cfc not in CFC_CLASSES:
        raise ValueError(
            f"{where}: cfc={cfc!r} is not a SAE J211 channel frequency class; "
            f"use one of {CFC_CLASSES}"
        )
    return int(cfc)


def min_sample_rate_hz(cfc: int) -> float:
    """Lowest sampling rate (Hz) accepted for class ``cfc``: ``10·CFC``."""
    return MIN_SAMPLE_RATE_PER_CFC * _check_cfc(cfc, "min_sample_rate_hz")


def cfc_coefficients(dt_s: float, cfc: int) -> tuple[FloatArray, FloatArray]:
    """J211 Appendix C coefficients as scipy ``(b, a)`` for one pass of the CFC filter.

    ``b = [a0, a1, a2]`` and ``a = [1, −b1, −b2]`` in J211's notation; ``dt_s`` is the sample
    interval in seconds.  Raises ValueError if the sampling rate is below ``10·CFC``.
    """
    where = "cfc_coefficients"
    cfc = _check_cfc(cfc, where)
    dt = positive_scalar("dt_s", dt_s, where=where)
    fs = 1.0 / dt
    if fs < min_sample_rate_hz(cfc) * (1.0 - 1e-12):
        raise ValueError(
            f"{where}: sampling rate {fs:g} Hz (dt_s={dt:g}) is too low for CFC {cfc}: "
            f"need at least {MIN_SAMPLE_RATE_PER_CFC:g}·CFC = {min_sample_rate_hz(cfc):g} Hz "
            f"(the J211 filter is undefined at or below {2 * J211_WD_FACTOR * cfc:g} Hz)"
        )
    wd = 2.0 * math.pi * cfc * J211_WD_FACTOR
    wa = math.tan(wd * dt / 2.0)
    den = 1.0 + math.sqrt(2.0) * wa + wa**2
    a0 = wa**2 / den
    a1 = 2.0 * a0
    a2 = a0
    b1 = -2.0 * (wa**2 - 1.0) / den
    b2 = (-1.0 + math.sqrt(2.0) * wa - wa**2) / den
    return np.array([a0, a1, a2]), np.array([1.0, -b1, -b2])


def pad_samples(n: int, dt_s: float) -> int:
    """Number of samples of odd reflection added at each end of an ``n``-sample channel."""
    want = max(PAD_MIN_SAMPLES, math.ceil(PAD_MIN_DURATION_S / dt_s - 1e-9))
    return max(0, min(want, n - 1))


def _ramp_zi(b: FloatArray, a: FloatArray, x: FloatArray) -> FloatArray:
    """``lfilter`` initial state for steady state with the line fitted to the start of ``x``.

    For input x[k] = c + s·k the steady-state output of the unit-DC-gain biquad is
    y[k] = c + s·(k − τ), τ its DC group delay in samples; the transposed direct-form-II state
    before sample 0 follows from x and y at k = −1, −2.
    """
    m = min(x.size, _ZI_FIT_SAMPLES)
    if m >= 2:
        s, c = np.polyfit(np.arange(m, dtype=np.float64), x[:m], 1)
    else:
        s, c = 0.0, float(x[0])
    tau = float(np.dot(np.arange(3), b) / b.sum() - np.dot(np.arange(3), a) / a.sum())
    xm1, xm2 = c - s, c - 2.0 * s
    ym1, ym2 = c - s * (1.0 + tau), c - s * (2.0 + tau)
    z1 = b[2] * xm1 - a[2] * ym1
    z0 = b[1] * xm1 - a[1] * ym1 + b[2] * xm2 - a[2] * ym2
    return np.array([z0, z1])


def cfc_filter(x: ArrayLike, dt_s: float, cfc: int) -> FloatArray:
    """Filter channel ``x`` (any unit, sampled every ``dt_s`` seconds) with SAE J211 class ``cfc``.

    Returns a new array of the same length and unit.  ``cfc`` is one of 60, 180, 600, 1000.
    Ends are handled by odd reflection and steady-state initial conditions (module docstring).
    Raises ValueError for a non-finite/empty ``x``, a bad ``dt_s`` or a too-low sampling rate.
    """
    where = "cfc_filter"
    xs = as_1d("x", x, min_len=2, where=where)
    dt = positive_scalar("dt_s", dt_s, where=where)
    cfc = _check_cfc(cfc, where)
    try:
        b, a = cfc_coefficients(dt, cfc)
    except ValueError as exc:
        raise ValueError(str(exc).replace("cfc_coefficients", where)) from None

    n = xs.size
    npad = pad_samples(n, dt)
    if npad > 0:
        head = 2.0 * xs[0] - xs[npad:0:-1]
        tail = 2.0 * xs[-1] - xs[-2 : -npad - 2 : -1]
        ext = np.concatenate((head, xs, tail))
    else:
        ext = xs.copy()

    fwd, _ = lfilter(b, a, ext, zi=_ramp_zi(b, a, ext))
    rev = fwd[::-1]
    bwd, _ = lfilter(b, a, rev, zi=_ramp_zi(b, a, rev))
    out = bwd[::-1]
    return np.ascontiguousarray(out[npad : npad + n])
