"""Would a run stop early without changing its answers? Checked offline on a finished batch.

    python tools/early_stop.py [BATCH_DIR ...] [--after-ms 30 40 50 60 70 80]

For every finished run of the batch folders (default results/paper: DIR/runs/<config>/<label>/
with channels.parquet and summary.json), recompute the injury criteria and the bag's loads
on the occupant from the channels cut at ``fire + t`` and print the largest relative change of
any metric against the whole run, per run and per cut; and the same for the rule "the event is
over" (issue 17, lever 5): the bag is back within ``VENTED_GAUGE_PA`` of ambient and has not
pushed on the occupant for ``QUIET_S``, at least ``MIN_AFTER_FIRE_S`` after firing. A cut
that changes no metric is one the simulation could stop at.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from oopdrake.bag.occupant_load import BagLoadOnOccupant, load_metrics  # noqa: E402
from oopdrake.gas.model import AMBIENT_PRESSURE_PA  # noqa: E402
from oopdrake.occupant import dummies  # noqa: E402
from oopdrake.occupant.criteria import injury_metrics  # noqa: E402

#: The "event over" rule: gauge pressure below this, Pa …
VENTED_GAUGE_PA = 1000.0
#: … and no push of the bag on the occupant for this long, s …
QUIET_S = 0.010
#: … at least this long after firing, s.
MIN_AFTER_FIRE_S = 0.040


def metrics_of(spec, channels: pd.DataFrame, fire_s: float) -> dict[str, float]:
    """The channel-derived metrics (injury criteria, the bag's loads on the occupant)."""
    out = {**injury_metrics(spec, channels, fire_s), **load_metrics(channels, fire_s)}
    return {k: float(v) for k, v in out.items() if isinstance(v, float | int)
            and not isinstance(v, bool) and "risk" not in k}


def largest_change(full: dict[str, float], cut: dict[str, float]) -> tuple[float, str]:
    """Largest |cut − full| / |full| over the metrics (metrics at 0 in the full run skipped)."""
    worst, name = 0.0, ""
    for key, value in full.items():
        if abs(value) < 1e-9 or not math.isfinite(value):
            continue
        change = abs(cut.get(key, math.nan) - value) / abs(value)
        if not math.isfinite(change):
            change = math.inf
        if change > worst:
            worst, name = change, key
    return worst, name


def event_over_s(channels: pd.DataFrame, fire_s: float) -> float:
    """First time the rule says the event is over (inf if never)."""
    t = channels["time_s"].to_numpy()
    gauge = channels["bag_pressure_pa"].to_numpy() - AMBIENT_PRESSURE_PA
    push = channels[list(BagLoadOnOccupant.CHANNELS)].to_numpy().max(axis=1) > 0.0
    last_push = np.maximum.accumulate(np.where(push, t, -np.inf))
    over = ((t >= fire_s + MIN_AFTER_FIRE_S) & (gauge < VENTED_GAUGE_PA)
            & (t - last_push >= QUIET_S))
    hits = np.flatnonzero(over)
    return float(t[hits[0]]) if hits.size else math.inf


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("batches", nargs="*", type=Path, default=[ROOT / "results" / "paper"])
    parser.add_argument("--after-ms", nargs="+", type=float, default=[30, 40, 50, 60, 70, 80])
    args = parser.parse_args()
    cuts = [ms * 1e-3 for ms in args.after_ms]
    runs = sorted(p.parent for b in args.batches for p in b.glob("runs/*/*/channels.parquet"))
    if not runs:
        print(f"no finished runs under {', '.join(map(str, args.batches))}", file=sys.stderr)
        return 2
    worst = dict.fromkeys(cuts, 0.0)
    header = " | ".join(f"{ms:g} ms" for ms in args.after_ms)
    print(f"| run | {header} | event over (after firing) |")
    print("|---|" + "---|" * (len(cuts) + 1))
    for run in runs:
        summary = json.loads((run / "summary.json").read_text(encoding="utf-8"))
        if summary.get("status") != "ok":
            continue
        spec = dummies.get(summary["parameters"]["dummy"])
        side = summary["parameters"].get("occupant", {}).get("struck_side")
        spec = spec.with_struck_side(side) if side else spec
        fire = float(summary["parameters"]["airbag"]["fire_time_s"])
        channels = pd.read_parquet(run / "channels.parquet")
        full = metrics_of(spec, channels, fire)
        cells = []
        for cut in cuts:
            change, name = largest_change(
                full, metrics_of(spec, channels[channels["time_s"] <= fire + cut + 1e-12], fire))
            worst[cut] = max(worst[cut], change)
            cells.append(f"{100 * change:.2f} % ({name})" if change else "0")
        over = event_over_s(channels, fire)
        if math.isfinite(over):
            change, name = largest_change(
                full, metrics_of(spec, channels[channels["time_s"] <= over + 1e-12], fire))
            cells.append(f"{1e3 * (over - fire):.1f} ms: {100 * change:.2f} % ({name})")
        else:
            cells.append("never")
        print(f"| {run.parent.name}/{run.name} | " + " | ".join(cells) + " |")
    print("| largest | " + " | ".join(f"{100 * w:.2f} %" for w in worst.values()) + " | |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
