"""Writing one run's results folder atomically: summary.json, channels.parquet, PNG plots.

Everything is written into a hidden temporary folder beside the target and moved into place
only when complete, so a crash never leaves a half-written results folder.

``channels.parquet`` stores time in float64 and every other channel in float32 (7 significant
digits, beyond any transducer), zstd-compressed; the 2 × n panel channels (each panel's travel
and velocity: 260 of ~310 columns on the default grid) only on request. A TWG run's folder is
then ~1 MB instead of 7 MB; the metrics are computed from the full float64 channels before
anything is stored.
"""

from __future__ import annotations

import json
import math
import re
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pandas as pd

from oopdrake.atomic import replace_folder
from oopdrake.errors import UserError

#: The per-panel channels (travel, velocity and contact patch area of each panel of the face).
PANEL_CHANNEL = re.compile(r"^panel_\d+_(travel_m|velocity_mps|blocked_m2)$")


def stored_channels(channels: pd.DataFrame, all_channels: bool = False) -> pd.DataFrame:
    """The channels as stored: time float64, the rest float32, panels only with
    ``all_channels``."""
    keep = [c for c in channels.columns if all_channels or not PANEL_CHANNEL.match(c)]
    out = channels[keep]
    return out.astype({c: "float32" for c in keep
                       if c != "time_s" and out[c].dtype == "float64"})


def check_out_dir(out_dir: Path) -> None:
    """Fail early (before simulating) if the output path cannot become a results folder."""
    if out_dir.exists() and not out_dir.is_dir():
        raise UserError(f"--out {out_dir}: exists and is not a folder")
    parent = out_dir.resolve().parent
    if parent.exists() and not parent.is_dir():
        raise UserError(f"--out {out_dir}: parent {parent} is not a folder")


def read_summary(folder: Path) -> dict[str, Any] | None:
    """``folder/summary.json`` as a dict, or None if missing, partial or not a summary."""
    try:
        data = json.loads((Path(folder) / "summary.json").read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    if not isinstance(data, dict) or not isinstance(data.get("metrics"), dict) or \
            not isinstance(data.get("parameters"), dict) or \
            data.get("status") not in ("ok", "failed"):
        return None
    return data


def _json_number(value: Any) -> Any:
    """Numbers for JSON: NaN/inf become None (JSON has no NaN)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def summary_dict(scenario_name: str, status: str, reason: str, parameters: dict[str, Any],
                 metrics: dict[str, Any]) -> dict[str, Any]:
    """The summary.json content."""
    out: dict[str, Any] = {"scenario": scenario_name, "status": status}
    if reason:
        out["reason"] = reason
    out["parameters"] = parameters
    out["metrics"] = {k: _json_number(v) for k, v in metrics.items()}
    return out


def write_results(out_dir: Path, summary: dict[str, Any], channels: pd.DataFrame | None,
                  extra_writers: list[Callable[[Path], None]] = (),
                  all_channels: bool = False) -> Path:
    """Write a results folder atomically (channels as :func:`stored_channels`); returns the
    final path."""
    out_dir = Path(out_dir)
    check_out_dir(out_dir)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.", dir=out_dir.parent))
    tmp.chmod(0o755)  # mkdtemp makes it private; a results folder is shared like any other
    try:
        if channels is not None:
            stored_channels(channels, all_channels).to_parquet(
                tmp / "channels.parquet", index=False, compression="zstd")
        for writer in extra_writers:
            writer(tmp)
        # summary.json last: its presence marks a complete folder.
        (tmp / "summary.json").write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n",
                                          encoding="utf-8")
        replace_folder(tmp, out_dir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out_dir
