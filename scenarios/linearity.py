"""Linearity check of the study (docs/study.md §4): one-factor sweeps of the Heidelberg test.

    python scenarios/linearity.py [--out DIR] [--workers N]

Runs ``scenarios/heidelberg.yaml`` (2 cm gap) with one bag factor at a time at 5 levels across
its study range, the others nominal (A = 5.2, B = 0.18 m, C = 0.005), and fits a straight
line to the peak VC and the peak chest % compression against each factor. Writes
``DIR/linearity.csv`` (every run), ``DIR/linearity_r2.csv`` (R² per factor beside the study's
values) and ``DIR/linearity.png``. Run it with the study's ``--out`` folder
(``results/paper``) and ``oopdrake report`` shows the R² beside the study's. Runs are kept
under ``DIR/linearity_runs/`` and reused.
"""

from __future__ import annotations

import argparse
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

SCENARIO = Path(__file__).with_name("heidelberg.yaml")
#: The study's design file: the sweeps span its factor ranges (docs/study.md §4).
DESIGN = Path(__file__).with_name("paper_doe.yaml")


def study_factors() -> dict[str, tuple[str, float, float, str]]:
    """factor key → (scenario field, low, high, name with unit), from the study's design."""
    from oopdrake.doe.batch import load_batch_design

    return {f.key: (f.field, f.low, f.high, f"{f.name} ({f.unit})" if f.unit else f.name)
            for f in load_batch_design(DESIGN).design.factors}


LEVELS = 5


def run_point(key: str, value: float, out: Path) -> dict:
    """Run (or reuse) the Heidelberg test with one factor set; returns the row."""
    from oopdrake.results import read_summary
    from oopdrake.runner import run_to_folder

    field = study_factors()[key][0]
    folder = out / "linearity_runs" / f"{key}_{value:.6g}"
    summary = read_summary(folder)
    if summary is None or summary.get("status") != "ok":
        _, summary = run_to_folder(SCENARIO, [f"{field}={value!r}"], folder,
                                   name=f"heidelberg_{key}_{value:g}", share_settle=True)
    m = summary["metrics"]
    return {"factor": key, "field": field, "level": value, "status": summary["status"],
            "peak_vc_mps": m.get("vc_mps"),
            "peak_chest_compression_pct": m.get("chest_compression_pct")}


def r_squared(x: np.ndarray, y: np.ndarray) -> float:
    """R² of the least-squares straight line y ≈ a + b·x."""
    slope, intercept = np.polyfit(x, y, 1)
    residual = y - (intercept + slope * x)
    total = y - y.mean()
    return float(1.0 - residual @ residual / (total @ total)) if total @ total > 0 else 1.0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="results/paper", help="output folder")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args(argv)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        print(f"linearity.py: error: --out {out} exists and is not a folder", file=sys.stderr)
        return 2
    if args.workers < 1:
        print("linearity.py: error: --workers must be ≥ 1", file=sys.stderr)
        return 2
    out.mkdir(parents=True, exist_ok=True)
    factors = study_factors()
    points = [(key, float(v)) for key, (_, lo, hi, _) in factors.items()
              for v in np.linspace(lo, hi, LEVELS)]
    from tqdm import tqdm

    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        rows = list(tqdm(pool.map(run_point, *zip(*points, strict=True), [out] * len(points)),
                         total=len(points), desc="linearity", unit="run"))
    import pandas as pd

    from oopdrake.doe.report import STUDY_LINEARITY_R2

    table = pd.DataFrame(rows)
    r2_rows = []
    for key, (_, _, _, name) in factors.items():
        part = table[table["factor"] == key]
        r2_rows.append({
            "factor": key, "name": name,
            "r2_peak_vc": r_squared(part["level"].to_numpy(), part["peak_vc_mps"].to_numpy()),
            "r2_chest_compression": r_squared(part["level"].to_numpy(),
                                              part["peak_chest_compression_pct"].to_numpy()),
            "study_r2_peak_vc": STUDY_LINEARITY_R2[key][1],
            "study_r2_rib_compression": STUDY_LINEARITY_R2[key][2]})
    r2 = pd.DataFrame(r2_rows)
    for frame, name in ((table, "linearity.csv"), (r2, "linearity_r2.csv")):
        tmp = out / f".{name}.tmp"
        frame.to_csv(tmp, index=False)
        os.replace(tmp, out / name)
    plot(table, r2, factors, out / "linearity.png")
    print(r2.round(3).to_string(index=False))
    print(f"linearity: {out / 'linearity_r2.csv'}")
    return 0


def plot(table, r2, factors: dict, path: Path) -> None:
    """Peak VC and compression against each factor, with straight-line fits and R²."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=(12, 6.5))
    for col, (key, (_, _, _, name)) in enumerate(factors.items()):
        part = table[table["factor"] == key]
        row = r2[r2["factor"] == key].iloc[0]
        for r, (metric, label, ours, study) in enumerate((
            ("peak_vc_mps", "peak VC (m/s)", "r2_peak_vc", "study_r2_peak_vc"),
            ("peak_chest_compression_pct", "peak chest compression (%)",
             "r2_chest_compression", "study_r2_rib_compression"),
        )):
            ax = axes[r, col]
            x, y = part["level"].to_numpy(), part[metric].to_numpy()
            ax.plot(x, y, "o", label="oopdrake")
            slope, intercept = np.polyfit(x, y, 1)
            ax.plot(x, intercept + slope * x, "-", lw=1,
                    label=f"line: R² = {row[ours]:.2f} (study {row[study]:.2f})")
            ax.set_xlabel(f"{key}: {name}")
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
    fig.suptitle("Linearity check: Heidelberg test (2 cm), one factor at a time")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
