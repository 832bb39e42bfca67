"""Probability of an AIS3+ injury from the injury criteria: the published risk curves.

Sources (the curves NHTSA's New Car Assessment Program uses, 73 FR 40016, 11 July 2008,
appendix; the neck and chest curves after Eppinger et al. 1999, *Development of improved injury
criteria for the assessment of advanced automotive restraint systems II*):

* head, HIC15:   P = Φ((ln HIC − 7.45231) / 0.73998)          (Φ: standard normal CDF)
* neck, Nij:     P = 1 / (1 + exp(3.2269 − 1.9688·Nij))
* neck, peak tension or compression F in kN:
                 50th male   P = 1 / (1 + exp(10.9745 − 2.375·F))
                 5th female  P = 1 / (1 + exp(10.958 − 3.770·F))
* chest, peak deflection D in mm:
                 50th male   P = 1 / (1 + exp(10.5456 − 1.568·D^0.4612))
                 5th female  the same with D / 0.817
* joint:         P = 1 − Π (1 − Pᵢ) over the regions.

The curves were derived for adult Hybrid III dummies in frontal loading. No published curve
exists for the SID-IIs thorax (lateral ribs), for the children's head, neck or chest, or for a
human model: a probability computed for them uses the nearest adult curve (the 5th female for
the small female and the children, the 50th male for the 50th-percentile human) and is an
**extrapolation**, which :func:`ais3_risks` reports under ``risk_ais3_extrapolated``.
Plain numpy/scipy (no Drake).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from scipy.stats import norm

from oopdrake.injury._validate import known_name

__all__ = ["RISK_CURVE_OF", "ais3_risks", "chest_risk", "hic15_risk", "neck_force_risk",
           "nij_risk"]

#: dummy → (adult curve set used, regions where that is the dummy's own curve).
RISK_CURVE_OF: dict[str, tuple[str, frozenset[str]]] = {
    "human_50m": ("50th male", frozenset()),  # a human model, not the Hybrid III 50th
    "sid2s": ("5th female", frozenset({"neck"})),  # small-female neck; its lateral ribs: none
    "hiii_3yo": ("5th female", frozenset()),
    "hiii_6yo": ("5th female", frozenset()),
}


def hic15_risk(hic15: float) -> float:
    """AIS3+ head-injury probability from HIC15 (0 at HIC 0)."""
    if hic15 <= 0.0:
        return 0.0
    return float(norm.cdf((math.log(hic15) - 7.45231) / 0.73998))


def nij_risk(nij: float) -> float:
    """AIS3+ neck-injury probability from Nij."""
    return 1.0 / (1.0 + math.exp(3.2269 - 1.9688 * nij))


def neck_force_risk(force_n: float, curve: str) -> float:
    """AIS3+ neck-injury probability from a peak neck tension or compression, N."""
    a, b = {"50th male": (10.9745, 2.375), "5th female": (10.958, 3.770)}[curve]
    return 1.0 / (1.0 + math.exp(a - b * max(force_n, 0.0) / 1e3))


def chest_risk(deflection_mm: float, curve: str) -> float:
    """AIS3+ thorax-injury probability from a peak chest deflection, mm."""
    d = max(deflection_mm, 0.0) / (0.817 if curve == "5th female" else 1.0)
    return 1.0 / (1.0 + math.exp(10.5456 - 1.568 * d ** 0.4612))


def ais3_risks(criteria: Mapping[str, float], dummy: str) -> dict[str, float | str]:
    """``risk_ais3_<region>`` (0–1) for the regions whose criterion is present, their joint
    probability ``risk_ais3_joint``, and ``risk_ais3_extrapolated``: the regions whose
    probability comes from another dummy's curve (comma-separated, "" when none)."""
    known_name("dummy", dummy, RISK_CURVE_OF)
    curve, own = RISK_CURVE_OF[dummy]

    def finite(key: str) -> float | None:
        value = criteria.get(key)
        return float(value) if isinstance(value, int | float) and math.isfinite(value) else None

    out: dict[str, float] = {}
    if (h := finite("hic15")) is not None:
        out["head"] = hic15_risk(h)
    neck = []
    if (n := finite("nij")) is not None:
        neck.append(nij_risk(n))
    for key in ("upper_neck_tension_n", "upper_neck_compression_n"):
        if (f := finite(key)) is not None:
            neck.append(neck_force_risk(f, curve))
    if neck:
        out["neck"] = max(neck)
    deflection = finite("peak_rib_deflection_mm") if dummy == "sid2s" else None
    if deflection is None:
        deflection = finite("thorax_deflection_mm")
    if deflection is not None:
        out["chest"] = chest_risk(deflection, curve)
    risks: dict[str, float | str] = {f"risk_ais3_{region}": p for region, p in out.items()}
    if out:
        risks["risk_ais3_joint"] = 1.0 - math.prod(1.0 - p for p in out.values())
    risks["risk_ais3_extrapolated"] = ",".join(r for r in out if r not in own)
    return risks
