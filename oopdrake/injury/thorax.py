"""Thorax criteria: deflection, deflection rate, viscous criterion, % compression.

Sign convention: ``deflection_m`` is positive in compression (rib or sternum moving toward the
spine), in metres, CFC 180 filtered (docs/study.md §8).  Rates use the 4th-order central difference
of SAE J211 / ECE R95 (ISO 6487)::

    V(t) = [8·(D(t+dt) − D(t−dt)) − (D(t+2dt) − D(t−2dt))] / (12·dt)

which is undefined for the first two and last two samples: they are NaN in
:func:`deflection_rate` and ignored by the peak functions.  The time vector must be uniform.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from oopdrake.injury._validate import (
    FloatArray,
    as_1d,
    positive_scalar,
    same_length,
    uniform_step,
)

_MIN_SAMPLES_FOR_RATE = 5


class ViscousCriterionResult(NamedTuple):
    """Peak viscous criterion VC (m/s) and the time (s) at which it occurs."""

    value_mps: float
    t_s: float


def _rate(t_s: ArrayLike, deflection_m: ArrayLike, where: str) -> tuple[FloatArray, FloatArray]:
    t = as_1d("t_s", t_s, min_len=_MIN_SAMPLES_FOR_RATE, where=where)
    d = as_1d("deflection_m", deflection_m, min_len=_MIN_SAMPLES_FOR_RATE, where=where)
    same_length(where, t_s=t, deflection_m=d)
    h = uniform_step("t_s", t, where=where)
    v = np.full_like(d, np.nan)
    v[2:-2] = (8.0 * (d[3:-1] - d[1:-3]) - (d[4:] - d[:-4])) / (12.0 * h)
    return t, v


def deflection_rate(t_s: ArrayLike, deflection_m: ArrayLike) -> FloatArray:
    """Deflection rate dD/dt (m/s) by the 4th-order central difference; NaN at the 2+2 ends."""
    return _rate(t_s, deflection_m, "deflection_rate")[1]


def peak_deflection(deflection_m: ArrayLike) -> float:
    """Peak compression (m, positive): max of the deflection, or 0 if it is never positive."""
    d = as_1d("deflection_m", deflection_m, where="peak_deflection")
    return float(max(0.0, float(np.max(d))))


def peak_deflection_rate(t_s: ArrayLike, deflection_m: ArrayLike) -> float:
    """Peak compression rate (m/s, positive): max of dD/dt, or 0 if never positive."""
    v = _rate(t_s, deflection_m, "peak_deflection_rate")[1]
    return float(max(0.0, float(np.nanmax(v))))


def chest_compression_pct(deflection_m: ArrayLike, deformation_constant_m: float) -> float:
    """Peak chest compression (%): 100·max(D)/deformation constant, 0 if D is never positive.

    ``deformation_constant_m`` is the dummy's chest depth constant (m, docs/study.md §8).
    """
    where = "chest_compression_pct"
    c = positive_scalar("deformation_constant_m", deformation_constant_m, where=where)
    d = as_1d("deflection_m", deflection_m, where=where)
    return 100.0 * float(max(0.0, float(np.max(d)))) / c


def viscous_criterion(
    t_s: ArrayLike,
    deflection_m: ArrayLike,
    scale_factor: float,
    deformation_constant_m: float,
) -> ViscousCriterionResult:
    """Peak viscous criterion VC = SF·V(t)·C(t) (m/s) and its time (s).

    C(t) = D(t)/``deformation_constant_m`` (compression ratio), V(t) = dD/dt by the 4th-order
    central difference, SF = ``scale_factor`` (docs/study.md §8: 1.3 for the Hybrid III family,
    1.0 for SID-IIs).  The peak is the maximum of VC(t) over the samples where V is defined;
    0 (at the first such sample) if VC is never positive.
    """
    where = "viscous_criterion"
    sf = positive_scalar("scale_factor", scale_factor, where=where)
    c = positive_scalar("deformation_constant_m", deformation_constant_m, where=where)
    t, v = _rate(t_s, deflection_m, where)
    d = np.asarray(deflection_m, dtype=np.float64)
    vc = sf * v[2:-2] * d[2:-2] / c
    i = int(np.argmax(vc))
    if vc[i] <= 0.0:
        return ViscousCriterionResult(0.0, float(t[2]))
    return ViscousCriterionResult(float(vc[i]), float(t[2 + i]))
