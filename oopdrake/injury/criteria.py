"""Which CFC filter feeds which criterion, and one call from logged channels to all criteria.

:data:`CFC_FOR_CRITERION` is the one table of filter classes (docs/study.md §8, FMVSS 208,
SAE J211): head acceleration CFC 1000, neck forces CFC 1000, Nij inputs (Fx, Fz, My) CFC 600,
thorax and rib deflections CFC 180, VC from the CFC 180 deflection.

:func:`compute_criteria` expects ``channels``: a dict name → 1-D array of SI values, all the
same length, sampled every ``dt_s`` seconds from the start of the event, in the SAE J211 dummy
sign convention (x forward, y right, z down; Fz > 0 tension, My > 0 flexion; deflection > 0
in compression).  Known names (every group is optional; a metric whose channels are absent is
simply not returned):

===========================  ==========================================================
``head_ax_mps2``,            head-CG linear acceleration components (m/s²), all three
``head_ay_mps2``,            → ``hic15``, ``hic15_t1_s``, ``hic15_t2_s``, ``hic36``
``head_az_mps2``
``upper_neck_fz_n``          upper-neck axial force (N) → ``upper_neck_tension_n``,
                             ``upper_neck_compression_n``
``upper_neck_fx_n``,         upper-neck load-cell shear force (N) and moment (N·m); with
``upper_neck_my_nm``         ``upper_neck_fz_n`` → ``nij``, ``nij_t_s`` (MOCy = My − D·Fx,
                             D = the dummy's ``condyle_offset_m``)
``upper_neck_mocy_nm``       alternatively, the moment already about the occipital condyle
                             (N·m, e.g. a simulated head–neck joint); used without correction
``lower_neck_fz_n``          lower-neck axial force (N) → ``lower_neck_tension_n``,
                             ``lower_neck_compression_n``
``thorax_deflection_m``      chest (sternum or rib) deflection (m) → ``thorax_deflection_mm``,
                             ``thorax_deflection_rate_mps``, ``vc_mps``,
                             ``chest_compression_pct``
``rib_deflection_m.<label>`` one or more rib deflections (m), e.g. ``rib_deflection_m.4``;
                             each also feeds the four thorax metrics above (the maximum over
                             all thorax channels is reported) and ``peak_rib_deflection_mm``;
                             per-rib values are returned as ``<metric>.<label>``
===========================  ==========================================================

All returned values are floats except ``nij_mode`` (the Nij combination "NTE", "NTF", "NCE" or
"NCF" that gave the peak); times (``_t_s``, ``_t1_s``, ``_t2_s``) are seconds from the
first sample plus ``t0_s``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike

from oopdrake.injury._validate import FloatArray, as_1d, positive_scalar
from oopdrake.injury.constants import STANDARD_GRAVITY_MPS2, dummy_constants
from oopdrake.injury.filters import cfc_filter
from oopdrake.injury.head import hic, resultant
from oopdrake.injury.neck import (
    neck_peak_compression,
    neck_peak_tension,
    nij,
    occipital_condyle_moment,
)
from oopdrake.injury.thorax import (
    chest_compression_pct,
    peak_deflection,
    peak_deflection_rate,
    viscous_criterion,
)

#: SAE J211 channel frequency class of the channels that feed each criterion.
CFC_FOR_CRITERION: dict[str, int] = {
    "hic15": 1000,
    "hic36": 1000,
    "upper_neck_tension_n": 1000,
    "upper_neck_compression_n": 1000,
    "lower_neck_tension_n": 1000,
    "lower_neck_compression_n": 1000,
    "nij": 600,
    "thorax_deflection_mm": 180,
    "thorax_deflection_rate_mps": 180,
    "vc_mps": 180,
    "chest_compression_pct": 180,
    "peak_rib_deflection_mm": 180,
}

HEAD_CHANNELS: tuple[str, ...] = ("head_ax_mps2", "head_ay_mps2", "head_az_mps2")
RIB_PREFIX = "rib_deflection_m."
KNOWN_CHANNELS: tuple[str, ...] = (
    *HEAD_CHANNELS,
    "upper_neck_fx_n",
    "upper_neck_fz_n",
    "upper_neck_my_nm",
    "upper_neck_mocy_nm",
    "lower_neck_fz_n",
    "thorax_deflection_m",
)

_THORAX_METRICS = (
    "thorax_deflection_mm",
    "thorax_deflection_rate_mps",
    "vc_mps",
    "chest_compression_pct",
)


def _check_channels(channels: Mapping[str, ArrayLike]) -> dict[str, FloatArray]:
    where = "compute_criteria"
    out: dict[str, FloatArray] = {}
    for name, values in channels.items():
        if name not in KNOWN_CHANNELS and not (
            name.startswith(RIB_PREFIX) and len(name) > len(RIB_PREFIX)
        ):
            raise ValueError(
                f"{where}: unknown channel {name!r}; known: {', '.join(KNOWN_CHANNELS)}, "
                f"{RIB_PREFIX}<label>"
            )
        out[name] = as_1d(f"channels[{name!r}]", values, min_len=5, where=where)
    lengths = {name: arr.size for name, arr in out.items()}
    if len(set(lengths.values())) > 1:
        desc = ", ".join(f"{k}={v}" for k, v in lengths.items())
        raise ValueError(f"{where}: channels must all have the same length, got {desc}")
    present_head = [c for c in HEAD_CHANNELS if c in out]
    if present_head and len(present_head) != len(HEAD_CHANNELS):
        missing = [c for c in HEAD_CHANNELS if c not in out]
        raise ValueError(f"{where}: head acceleration needs all three axes; missing {missing}")
    if "upper_neck_my_nm" in out and "upper_neck_mocy_nm" in out:
        raise ValueError(
            f"{where}: give either channels['upper_neck_my_nm'] (load-cell moment) or "
            "channels['upper_neck_mocy_nm'] (moment about the condyle), not both"
        )
    if "upper_neck_my_nm" in out:
        for need in ("upper_neck_fx_n", "upper_neck_fz_n"):
            if need not in out:
                raise ValueError(f"{where}: channels['upper_neck_my_nm'] needs channels[{need!r}]")
    if "upper_neck_mocy_nm" in out and "upper_neck_fz_n" not in out:
        raise ValueError(
            f"{where}: channels['upper_neck_mocy_nm'] needs channels['upper_neck_fz_n']"
        )
    return out


def compute_criteria(
    channels: Mapping[str, ArrayLike],
    dummy: str,
    dt_s: float,
    *,
    t0_s: float = 0.0,
) -> dict[str, float | str]:
    """Filter the logged ``channels`` per :data:`CFC_FOR_CRITERION` and compute every criterion.

    See the module docstring for the channel names, units and returned metric names.  ``dummy``
    is a registry name (its constants come from :data:`~oopdrake.injury.constants.DUMMY_CONSTANTS`)
    and ``dt_s`` the sample interval (s; at least 10 kHz is needed for the CFC 1000 channels).
    Raises ValueError for unknown channel names, mismatched lengths, NaN, an unknown dummy or a
    too-low sampling rate.
    """
    where = "compute_criteria"
    const = dummy_constants(dummy)
    dt = positive_scalar("dt_s", dt_s, where=where)
    t0 = float(t0_s)
    if not math.isfinite(t0):
        raise ValueError(f"{where}: t0_s must be finite, got {t0_s!r}")
    ch = _check_channels(channels)
    if not ch:
        return {}
    n = next(iter(ch.values())).size
    t = t0 + dt * np.arange(n)

    def filt(name: str, cfc: int) -> FloatArray:
        try:
            return cfc_filter(ch[name], dt, cfc)
        except ValueError as exc:
            raise ValueError(f"{where}: channels[{name!r}]: {exc}") from None

    out: dict[str, float | str] = {}

    if HEAD_CHANNELS[0] in ch:
        cfc = CFC_FOR_CRITERION["hic15"]
        a_g = resultant(*(filt(c, cfc) for c in HEAD_CHANNELS)) / STANDARD_GRAVITY_MPS2
        h15 = hic(t, a_g, 0.015)
        out["hic15"] = h15.value
        out["hic15_t1_s"] = h15.t1_s
        out["hic15_t2_s"] = h15.t2_s
        out["hic36"] = hic(t, a_g, 0.036).value

    if "upper_neck_fz_n" in ch:
        fz = filt("upper_neck_fz_n", CFC_FOR_CRITERION["upper_neck_tension_n"])
        out["upper_neck_tension_n"] = neck_peak_tension(fz)
        out["upper_neck_compression_n"] = neck_peak_compression(fz)
        cfc = CFC_FOR_CRITERION["nij"]
        mocy = None
        if "upper_neck_mocy_nm" in ch:
            mocy = filt("upper_neck_mocy_nm", cfc)
        elif "upper_neck_my_nm" in ch:
            mocy = occipital_condyle_moment(
                filt("upper_neck_my_nm", cfc), filt("upper_neck_fx_n", cfc), const.condyle_offset_m
            )
        if mocy is not None:
            res = nij(
                filt("upper_neck_fz_n", cfc),
                mocy,
                const.fzc_tension_n,
                const.fzc_compression_n,
                const.myc_flexion_nm,
                const.myc_extension_nm,
            )
            out["nij"] = res.value
            out["nij_mode"] = res.mode
            out["nij_t_s"] = float(t[res.t_index])

    if "lower_neck_fz_n" in ch:
        fz = filt("lower_neck_fz_n", CFC_FOR_CRITERION["lower_neck_tension_n"])
        out["lower_neck_tension_n"] = neck_peak_tension(fz)
        out["lower_neck_compression_n"] = neck_peak_compression(fz)

    thorax_names = [c for c in ch if c == "thorax_deflection_m" or c.startswith(RIB_PREFIX)]
    per_channel: dict[str, dict[str, float]] = {}
    for name in thorax_names:
        d = filt(name, CFC_FOR_CRITERION["thorax_deflection_mm"])
        per_channel[name] = {
            "thorax_deflection_mm": 1000.0 * peak_deflection(d),
            "thorax_deflection_rate_mps": peak_deflection_rate(t, d),
            "vc_mps": viscous_criterion(
                t, d, const.vc_scale_factor, const.deformation_constant_m
            ).value_mps,
            "chest_compression_pct": chest_compression_pct(d, const.deformation_constant_m),
        }
    if per_channel:
        for metric in _THORAX_METRICS:
            out[metric] = max(m[metric] for m in per_channel.values())
    ribs = {
        name[len(RIB_PREFIX) :]: m for name, m in per_channel.items() if name.startswith(RIB_PREFIX)
    }
    if ribs:
        out["peak_rib_deflection_mm"] = max(m["thorax_deflection_mm"] for m in ribs.values())
        for label, m in ribs.items():
            out[f"peak_rib_deflection_mm.{label}"] = m["thorax_deflection_mm"]
            out[f"thorax_deflection_rate_mps.{label}"] = m["thorax_deflection_rate_mps"]
            out[f"vc_mps.{label}"] = m["vc_mps"]
            out[f"chest_compression_pct.{label}"] = m["chest_compression_pct"]
    return out
