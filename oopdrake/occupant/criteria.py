"""The occupant's channels and injury criteria from a finished run.

Channels come from :mod:`oopdrake.occupant.sensors` (SI, SAE J211 signs, head acceleration in
g); the criteria come from :func:`oopdrake.injury.compute_criteria` on the samples after the
inflator fires, and are named as summary.json reports them.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from oopdrake.injury import cfc_filter, compute_criteria, percent_of_iarv
from oopdrake.injury.constants import STANDARD_GRAVITY_MPS2
from oopdrake.injury.criteria import CFC_FOR_CRITERION
from oopdrake.injury.risk import ais3_risks
from oopdrake.occupant import dummies
from oopdrake.occupant.placement import Occupant

#: SID-IIs thoracic ribs (feed the thorax metrics); the abdominal ribs are reported apart.
THORACIC_RIBS = ("rib_upper", "rib_middle", "rib_lower")


def sensor_channels(occupant: Occupant, root_context) -> pd.DataFrame:
    """The logged dummy channels as columns (no time column)."""
    _, data = occupant.sensors.data(root_context)
    return pd.DataFrame(data)


def injury_metrics(spec: dummies.DummySpec, channels: pd.DataFrame,
                   fire_time_s: float) -> dict[str, float | str]:
    """Injury criteria and % of IARV from the channels logged from the fire time on."""
    t = channels["time_s"].to_numpy()
    keep = t >= fire_time_s - 1e-12
    if keep.sum() < 8:
        return {}
    c = channels.loc[keep]
    dt = float(np.median(np.diff(t[keep])))
    g = STANDARD_GRAVITY_MPS2
    inputs: dict[str, np.ndarray] = {
        "head_ax_mps2": c["head_ax_g"].to_numpy() * g,
        "head_ay_mps2": c["head_ay_g"].to_numpy() * g,
        "head_az_mps2": c["head_az_g"].to_numpy() * g,
        "upper_neck_fx_n": c["upper_neck_fx_n"].to_numpy(),
        "upper_neck_fz_n": c["upper_neck_fz_n"].to_numpy(),
        "upper_neck_my_nm": c["upper_neck_my_nm"].to_numpy(),
        "lower_neck_fz_n": c["lower_neck_fz_n"].to_numpy(),
    }
    ribs = [ch for ch in spec.channels if ch not in ("sternum",)
            and (spec.name != "sid2s" or ch in THORACIC_RIBS)]
    if "sternum" in spec.channels:
        inputs["thorax_deflection_m"] = c["sternum_deflection_m"].to_numpy()
    for ch in ribs:
        inputs[f"rib_deflection_m.{ch}"] = c[f"{ch}_deflection_m"].to_numpy()
    raw = compute_criteria(inputs, spec.name, dt, t0_s=float(t[keep][0]))
    metrics: dict[str, float | str] = {}
    for key, value in raw.items():
        if "." not in key:
            metrics[key] = value
            continue
        metric, ch = key.split(".", 1)
        name = {"peak_rib_deflection_mm": f"{ch}_deflection_mm",
                "chest_compression_pct": f"{ch}_compression_pct",
                "vc_mps": f"{ch}_vc_mps",
                "thorax_deflection_rate_mps": f"{ch}_deflection_rate_mps"}.get(metric)
        if name:
            metrics[name] = value
    for ch in spec.channels:  # abdominal ribs (SID-IIs): peak deflection only
        if f"{ch}_deflection_mm" not in metrics and ch != "sternum":
            d = cfc_filter(c[f"{ch}_deflection_m"].to_numpy(), dt,
                           CFC_FOR_CRITERION["peak_rib_deflection_mm"])
            metrics[f"{ch}_deflection_mm"] = 1e3 * max(0.0, float(d.max()))
    numeric = {k: v for k, v in metrics.items() if isinstance(v, float | int)}
    metrics.update(percent_of_iarv(numeric, spec.name))
    metrics.update(ais3_risks(numeric, spec.name))
    return metrics
