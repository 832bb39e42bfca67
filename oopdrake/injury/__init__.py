"""Injury criteria from logged dummy channels: SAE J211 filtering, HIC, Nij, VC, IARVs.

Plain numpy/scipy (no Drake).  Modules, one job each:

* :mod:`~oopdrake.injury.filters` — SAE J211-1 CFC filter (:func:`cfc_filter`)
* :mod:`~oopdrake.injury.head` — :func:`hic`, :func:`resultant`
* :mod:`~oopdrake.injury.neck` — :func:`occipital_condyle_moment`, :func:`nij`, peak forces
* :mod:`~oopdrake.injury.thorax` — :func:`viscous_criterion`, deflection and compression
* :mod:`~oopdrake.injury.constants` — per-dummy constants (:data:`DUMMY_CONSTANTS`)
* :mod:`~oopdrake.injury.iarv` — IARV tables (:data:`IARVS`), :func:`percent_of_iarv`
* :mod:`~oopdrake.injury.criteria` — CFC per criterion, :func:`compute_criteria`
* :mod:`~oopdrake.injury.risk` — AIS3+ probabilities from the NCAP risk curves
  (:func:`~oopdrake.injury.risk.ais3_risks`), extrapolations marked
"""

from oopdrake.injury.constants import (
    DUMMY_CONSTANTS,
    DUMMY_NAMES,
    STANDARD_GRAVITY_MPS2,
    DummyConstants,
    dummy_constants,
)
from oopdrake.injury.criteria import CFC_FOR_CRITERION, compute_criteria
from oopdrake.injury.filters import CFC_CLASSES, cfc_coefficients, cfc_filter
from oopdrake.injury.head import HicResult, hic, resultant
from oopdrake.injury.iarv import IARV_FLAG_PCT, IARVS, iarvs_for, percent_of_iarv
from oopdrake.injury.neck import (
    NIJ_MODES,
    NijResult,
    neck_peak_compression,
    neck_peak_tension,
    nij,
    nij_series,
    occipital_condyle_moment,
)
from oopdrake.injury.thorax import (
    ViscousCriterionResult,
    chest_compression_pct,
    deflection_rate,
    peak_deflection,
    peak_deflection_rate,
    viscous_criterion,
)

__all__ = [
    "CFC_CLASSES",
    "CFC_FOR_CRITERION",
    "DUMMY_CONSTANTS",
    "DUMMY_NAMES",
    "IARVS",
    "IARV_FLAG_PCT",
    "NIJ_MODES",
    "STANDARD_GRAVITY_MPS2",
    "DummyConstants",
    "HicResult",
    "NijResult",
    "ViscousCriterionResult",
    "cfc_coefficients",
    "cfc_filter",
    "chest_compression_pct",
    "compute_criteria",
    "deflection_rate",
    "dummy_constants",
    "hic",
    "iarvs_for",
    "neck_peak_compression",
    "neck_peak_tension",
    "nij",
    "nij_series",
    "occipital_condyle_moment",
    "peak_deflection",
    "peak_deflection_rate",
    "percent_of_iarv",
    "resultant",
    "viscous_criterion",
]
