"""Heidelberg stationary test: sweep the chest–wall gap until the bag no longer touches.

    python scenarios/heidelberg.py [--out DIR] [--gaps 2 4 6 ...] [--workers N]

Runs ``scenarios/heidelberg.yaml`` with the occupant moved away from the wall in 2 cm steps
(from 2 cm; by default until a gap where the bag does not touch him), writes
``DIR/heidelberg_sweep.csv`` (gap_cm, contact, rib1..4_compression_pct, rib1..4_vc_mps,
peak_chest_compression_pct, peak_vc_mps) and ``DIR/heidelberg_sweep.png`` with the Hallman et
al. (2008) values of the stationary occupant marked (docs/study.md §7). Each gap's run folder is
kept under ``DIR/runs/`` and reused when the command is run again.
"""

from __future__ import annotations

import argparse
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

SCENARIO = Path(__file__).with_name("heidelberg.yaml")
#: Hallman, Yoganandan, Pintar 2008: stationary occupant, peak chest compression and VC.
HALLMAN_COMPRESSION_PCT = 21.8
HALLMAN_VC_MPS = 0.86
#: Contact: the bag's panels covered at least this much area of fabric (m²).
CONTACT_AREA_M2 = 1e-5
RIBS = ("rib1", "rib2", "rib3", "rib4")


def run_gap(gap_cm: float, out: Path) -> dict:
    """Run (or reuse) one gap; returns the sweep row."""
    from oopdrake.results import read_summary
    from oopdrake.runner import run_to_folder
    from oopdrake.scenario import load_scenario

    folder = out / "runs" / f"gap_{gap_cm:05.1f}cm"
    summary = read_summary(folder)
    if summary is None or summary.get("status") != "ok":
        base = load_scenario(SCENARIO).occupant.pose.xyz_m
        pose = [base[0], -gap_cm / 100.0, base[2]]
        _, summary = run_to_folder(SCENARIO, [f"occupant.pose.xyz_m={pose}"], folder,
                                   name=f"heidelberg_gap_{gap_cm:g}cm")
    m = summary["metrics"]
    row = {"gap_cm": gap_cm, "status": summary["status"],
           "contact": bool((m.get("bag_max_blocked_area_m2") or 0.0) > CONTACT_AREA_M2)}
    for rib in RIBS:
        row[f"{rib}_compression_pct"] = m.get(f"{rib}_compression_pct")
        row[f"{rib}_vc_mps"] = m.get(f"{rib}_vc_mps")
    row["peak_chest_compression_pct"] = m.get("chest_compression_pct")
    row["peak_vc_mps"] = m.get("vc_mps")
    row["wall_time_s"] = m.get("wall_time_s")
    return row


def plot(rows, path: Path) -> None:
    """Peak chest compression and VC against gap, Hallman's stationary values marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    gaps = [r["gap_cm"] for r in rows]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    for ax, key, ref, tol, label in (
        (a1, "compression_pct", HALLMAN_COMPRESSION_PCT, 0.25, "chest compression (%)"),
        (a2, "vc_mps", HALLMAN_VC_MPS, 0.30, "viscous criterion (m/s)"),
    ):
        for rib in RIBS:
            ax.plot(gaps, [r[f"{rib}_{key}"] for r in rows], "o-", ms=3, lw=0.8, label=rib)
        peak = "peak_chest_compression_pct" if key == "compression_pct" else "peak_vc_mps"
        ax.plot(gaps, [r[peak] for r in rows], "k-", lw=2, label="peak")
        ax.errorbar([2.0], [ref], yerr=[[tol * ref], [tol * ref]], fmt="r*", ms=12, capsize=4,
                    label=f"Hallman 2008 (±{tol:.0%})")
        ax.set_xlabel("gap between chest and wall (cm)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Heidelberg stationary test, 50th-percentile male, nominal bag")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="results/heidelberg", help="output folder")
    parser.add_argument("--gaps", type=float, nargs="+",
                        help="gaps in cm (default: 2, 4, 6, … until no contact)")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--max-gap", type=float, default=40.0, help="stop here at the latest")
    args = parser.parse_args(argv)
    for g in args.gaps or []:
        if not 0.0 <= g <= 100.0:
            print(f"heidelberg.py: error: --gaps {g} is outside [0, 100] cm", file=sys.stderr)
            return 2
    if not args.workers >= 1:
        print("heidelberg.py: error: --workers must be ≥ 1", file=sys.stderr)
        return 2
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        print(f"heidelberg.py: error: --out {out} exists and is not a folder", file=sys.stderr)
        return 2
    out.mkdir(parents=True, exist_ok=True)
    rows: list[dict] = []
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        if args.gaps:
            rows = list(pool.map(run_gap, args.gaps, [out] * len(args.gaps)))
        else:
            gap = 2.0
            while gap <= args.max_gap:
                batch = [gap + 2.0 * i for i in range(args.workers)]
                batch_rows = list(pool.map(run_gap, batch, [out] * len(batch)))
                rows += batch_rows
                print(", ".join(f"{r['gap_cm']:g} cm: {'contact' if r['contact'] else 'free'}"
                                for r in batch_rows), flush=True)
                if not all(r["contact"] for r in batch_rows):
                    break
                gap = batch[-1] + 2.0
    rows.sort(key=lambda r: r["gap_cm"])
    import pandas as pd

    table = pd.DataFrame(rows)
    tmp = out / ".heidelberg_sweep.csv.tmp"
    table.to_csv(tmp, index=False)
    os.replace(tmp, out / "heidelberg_sweep.csv")
    plot(rows, out / "heidelberg_sweep.png")
    first = rows[0]
    print(f"at {first['gap_cm']:g} cm: peak chest compression "
          f"{first['peak_chest_compression_pct']:.1f} % (Hallman {HALLMAN_COMPRESSION_PCT} %), "
          f"peak VC {first['peak_vc_mps']:.2f} m/s (Hallman {HALLMAN_VC_MPS} m/s)")
    print(f"sweep: {out / 'heidelberg_sweep.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
