"""Injury assessment reference values (IARV) per dummy, and results as a percentage of them.

Metric names are the flat names of summary.json.  Units are in the names (``_n`` newton,
``_mm`` millimetre, ``_mps`` metre per second, ``_pct`` percent; ``hic15`` and ``nij`` are
dimensionless).

Sources:

* ``hiii_3yo``, ``hiii_6yo``, ``sid2s``: docs/study.md §6 (the study's TWG 2003 IARVs).  The
  neck tension/compression row of that table is stored under ``lower_neck_*`` as the study labels
  it.  The same numbers are FMVSS 208's *upper*-neck peak tension/compression limits for the
  Hybrid III 3-year-old (1130/1380 N), 6-year-old (1490/1820 N) and 5th-female out-of-position
  (2070/2520 N) tests, so they are also stored under ``upper_neck_*`` — **[reading]**: these
  FMVSS values were not read from the regulation text here; check which load cell the study's
  row means.  ``sid2s`` ``peak_rib_deflection_mm`` = 34 mm is the IIHS good/acceptable border
  quoted in docs/study.md §6.
* ``human_50m`` (Hybrid III 50th male values): FMVSS 208 as encoded in pyisomme 1.1.0
  ``report/fmvss/fmvss_208.py`` — HIC15 700 (S6.2(b)), chest deflection 63 mm (S6.4(b)),
  Nij 1.0 (S6.6(a)), upper-neck tension 4170 N (S6.6(b)) and compression 4000 N (S6.6(c));
  VC 1.0 m/s from UN R137/R94 as encoded in pyisomme ``report/un/frontal_50kmh_r137.py``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from oopdrake.injury._validate import known_name

#: The study flags a run that reaches this percentage of any IARV (docs/study.md §6).
IARV_FLAG_PCT = 80.0

#: Every metric name that can carry an IARV.
METRIC_NAMES: tuple[str, ...] = (
    "hic15",
    "nij",
    "upper_neck_tension_n",
    "upper_neck_compression_n",
    "lower_neck_tension_n",
    "lower_neck_compression_n",
    "thorax_deflection_mm",
    "thorax_deflection_rate_mps",
    "vc_mps",
    "chest_compression_pct",
    "peak_rib_deflection_mm",
)

IARVS: dict[str, dict[str, float]] = {
    "hiii_3yo": {
        "hic15": 570.0,
        "nij": 1.0,
        "upper_neck_tension_n": 1130.0,
        "upper_neck_compression_n": 1380.0,
        "lower_neck_tension_n": 1130.0,
        "lower_neck_compression_n": 1380.0,
        "thorax_deflection_mm": 36.0,
        "thorax_deflection_rate_mps": 8.0,
    },
    "hiii_6yo": {
        "hic15": 723.0,
        "nij": 1.0,
        "upper_neck_tension_n": 1490.0,
        "upper_neck_compression_n": 1820.0,
        "lower_neck_tension_n": 1490.0,
        "lower_neck_compression_n": 1820.0,
        "thorax_deflection_mm": 40.0,
        "thorax_deflection_rate_mps": 8.5,
    },
    "sid2s": {
        "hic15": 779.0,
        "nij": 1.0,
        "upper_neck_tension_n": 2070.0,
        "upper_neck_compression_n": 2520.0,
        "lower_neck_tension_n": 2070.0,
        "lower_neck_compression_n": 2520.0,
        "thorax_deflection_mm": 34.0,
        "thorax_deflection_rate_mps": 8.2,
        "peak_rib_deflection_mm": 34.0,
    },
    "human_50m": {
        "hic15": 700.0,
        "nij": 1.0,
        "upper_neck_tension_n": 4170.0,
        "upper_neck_compression_n": 4000.0,
        "thorax_deflection_mm": 63.0,
        "vc_mps": 1.0,
    },
}


def iarvs_for(dummy: str) -> Mapping[str, float]:
    """IARVs of ``dummy`` (metric → value); ValueError listing the known names if unknown."""
    known_name("dummy", dummy, tuple(IARVS))
    return IARVS[dummy]


def percent_of_iarv(metrics: Mapping[str, float], dummy: str) -> dict[str, float]:
    """Each metric as a percentage of the dummy's IARV, plus the largest one.

    Returns ``{"iarv_pct_<metric>": 100·value/IARV, ..., "max_iarv_pct": max}`` for every metric
    in ``metrics`` that has an IARV for ``dummy``; other metrics are ignored.  ``max_iarv_pct``
    is present only if at least one metric was assessed.  Raises ValueError for an unknown dummy
    or a non-finite value of an assessed metric.
    """
    table = iarvs_for(dummy)
    out: dict[str, float] = {}
    for name, value in metrics.items():
        if name not in table:
            continue
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise ValueError(
                f"percent_of_iarv: metrics[{name!r}] = {value!r} is not a number"
            ) from None
        if not math.isfinite(v):
            raise ValueError(f"percent_of_iarv: metrics[{name!r}] = {value!r} is not finite")
        out[f"iarv_pct_{name}"] = 100.0 * v / table[name]
    if out:
        out["max_iarv_pct"] = max(out.values())
    return out
