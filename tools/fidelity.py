"""Write docs/fidelity.md: a finished study held against the study's tables and the cadavers.

    python tools/fidelity.py RUNS.csv [--study-table CSV] [--notes FILE.md]
                             [--out docs/fidelity.md]

* the SID-IIs run table (TWG 3.3.3.6) beside the study's Table 5, run by run, and the main
  effects of A, B and C side by side with their signs;
* the thorax deflection rate of every run against the stationary-cadaver range of Hallman et
  al. 2010 (3.7-12.7 m/s, ``docs/study.md §7``);
* the body-region shares of the bag's axial contact impulse on the occupant
  (``bag_impulse_<region>_ns`` of every run);
* the Heidelberg runs of the linearity sweep in the same folder (``linearity.csv``) against
  Hallman et al. 2008's stationary occupant;
* a hand-written notes file (the mechanisms behind the disagreements), appended verbatim.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pandas as pd

from oopdrake.doe.analysis import fit_response
from oopdrake.doe.lenth import lenth
from oopdrake.gas.model import AMBIENT_PRESSURE_PA
from oopdrake.occupant.dummies.regions import REGIONS

ROOT = Path(__file__).resolve().parents[1]
STUDY_TABLE = ROOT / "reference" / "sid2s_doe_runs.csv"
SID2S_CONFIG = "twg_3_3_3_6_sid2s"
#: Responses of the study's Table 5 and our column for each.
SID2S_RESPONSES = {
    "lower_rib_mm": "rib_lower_deflection_mm",
    "middle_rib_mm": "rib_middle_deflection_mm",
    "upper_rib_mm": "rib_upper_deflection_mm",
    "peak_rib_mm": "peak_rib_deflection_mm",
    "thorax_deflection_rate_mps": "thorax_deflection_rate_mps",
}
#: Hallman, Yoganandan, Pintar 2008 (MADYMO, stationary): chest compression %, VC m/s.
HALLMAN_2008 = (21.8, 0.86)
#: Hallman, Yoganandan, Pintar 2010, stationary occupant: peak deflection rate, m/s.
CADAVER_RATE_MPS = (3.7, 12.7)
FACTORS = ("A", "B", "C")


def main_effects(table: pd.DataFrame, response: str) -> dict[str, float]:
    """Main effect of each factor of a 2^k table: mean at its high level − mean at its low."""
    out = {}
    for f in FACTORS:
        high = table[f] == table[f].max()
        out[f] = float(table.loc[high, response].mean() - table.loc[~high, response].mean())
    return out


def pair_effects(table: pd.DataFrame, response: str, factor: str = "B") -> list[float]:
    """The effect of ``factor`` within each pair of runs that share the other two factors'
    levels, ordered by those levels (low, low), (high, low), (low, high), (high, high)."""
    others = [f for f in FACTORS if f != factor]
    out = []
    for second in (False, True):
        for first in (False, True):
            rows = table[((table[others[0]] == table[others[0]].max()) == first)
                         & ((table[others[1]] == table[others[1]].max()) == second)]
            high = rows[factor] == rows[factor].max()
            out.append(float(rows.loc[high, response].mean() - rows.loc[~high, response].mean()))
    return out


def _fmt(x: float, digits: int = 1) -> str:
    return "–" if pd.isna(x) else f"{x:.{digits}f}"


def sid2s_section(runs: pd.DataFrame, study: pd.DataFrame) -> list[str]:
    """Run table and main effects of the SID-IIs configuration against the study's."""
    ours = runs[runs["config"] == SID2S_CONFIG].set_index("label")
    if ours.empty:
        return ["No SID-IIs runs in this runs.csv."]
    ours = ours.rename(columns={"airbag.mass_flow_scale": "A", "airbag.strap_length_m": "B",
                                "airbag.fabric_permeability": "C"})
    study = study.set_index("label")
    lines = ["## SID-IIs (TWG 3.3.3.6) against the study's Table 5", "",
             "| run | A | B (m) | C | peak rib, ours (mm) | study (mm) | rate, ours (m/s) | "
             "study (m/s) | peak gauge (kPa) | peak volume (L) | of it lobes (L) |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for label, s in study.iterrows():
        o = ours.loc[label] if label in ours.index else None

        def get(col: str, o=o) -> float:
            return float(o[col]) if o is not None else float("nan")

        lines.append(
            f"| {label} | {s['A']:g} | {s['B'] / 100:g} | {s['C']:g} | "
            f"{_fmt(get('peak_rib_deflection_mm'))} | {s['peak_rib_mm']:.1f} | "
            f"{_fmt(get('thorax_deflection_rate_mps'), 2)} | "
            f"{s['thorax_deflection_rate_mps']:.2f} | "
            f"{_fmt((get('bag_peak_pressure_pa') - AMBIENT_PRESSURE_PA) / 1e3)} | "
            f"{_fmt(1e3 * get('bag_peak_volume_m3'), 2)} | "
            f"{_fmt(1e3 * get('bag_peak_spill_volume_m3'), 2)} |")
    lines += ["", "Main effects (mean at the high level − mean at the low level):", "",
              "| response | A ours | A study | B ours | B study | C ours | C study | "
              "same sign |", "|---|---|---|---|---|---|---|---|"]
    study_coded = study.assign(B=study["B"] / 100)
    agree = total = 0
    for theirs, mine in SID2S_RESPONSES.items():
        if mine not in ours.columns:
            continue
        e_o = main_effects(ours.reset_index(), mine)
        e_s = main_effects(study_coded.reset_index(), theirs)
        same = [(e_o[f] > 0) == (e_s[f] > 0) for f in FACTORS]
        agree += sum(same)
        total += len(same)
        cells = " | ".join(f"{_fmt(e_o[f], 2)} | {_fmt(e_s[f], 2)}" for f in FACTORS)
        lines.append(f"| {mine} | {cells} | {''.join('✓' if x else '✗' for x in same)} "
                     "(A B C) |")
    lines += ["", f"Signs agree in {agree} of {total} factor-response pairs."]
    lines += ["", "The effect of B (50 − 14 cm straps) within each pair of runs that share A "
              "and C, and how far the study's own main effect of B stands out of its table: "
              "Lenth's t = effect / PSE over the seven effects of the saturated 2³ (the study "
              "has one replicate; with d = 7/3 degrees of freedom |t| must pass "
              f"{lenth([1.0] * 7).t_crit:.2f} for α = 0.05):", "",
              "| response | (1)→b ours / study | a→ab | c→bc | ac→abc | B's Lenth t, study |",
              "|---|---|---|---|---|---|"]
    levels = {f: (float(study_coded[f].min()), float(study_coded[f].max())) for f in FACTORS}
    for theirs, mine in SID2S_RESPONSES.items():
        if mine not in ours.columns:
            continue
        p_o = pair_effects(ours.reset_index(), mine)
        p_s = pair_effects(study_coded.reset_index(), theirs)
        fit = fit_response(study_coded, levels, theirs)  # the saturated 2³, Lenth on its effects
        t_b = next(e.t_lenth for e in fit.effects if e.term == "B")
        t_b = float("nan") if t_b is None else t_b
        cells = " | ".join(f"{_fmt(o, 2)} / {_fmt(t, 2)}" for o, t in zip(p_o, p_s, strict=True))
        lines.append(f"| {mine} | {cells} | {_fmt(t_b, 2)} |")
    return lines


def rate_section(runs: pd.DataFrame) -> list[str]:
    """Thorax deflection rate of every configuration against the cadaver range."""
    lo, hi = CADAVER_RATE_MPS
    lines = ["## Thorax deflection rate against the cadavers", "",
             f"Hallman et al. 2010, stationary occupant struck by a torso bag: {lo}–{hi} m/s.",
             "", "| configuration | runs | min (m/s) | median | max | runs in range |",
             "|---|---|---|---|---|---|"]
    for config, group in runs.groupby("config", sort=True):
        if "thorax_deflection_rate_mps" not in group:
            continue
        r = group["thorax_deflection_rate_mps"].dropna()
        if r.empty:
            continue
        inside = int(((r >= lo) & (r <= hi)).sum())
        lines.append(f"| {config} | {len(r)} | {r.min():.2f} | {r.median():.2f} | "
                     f"{r.max():.2f} | {inside} |")
    return lines


def loads_section(runs: pd.DataFrame) -> list[str]:
    """Body-region shares of the bag's axial impulse on the occupant, per configuration."""
    columns = {r: f"bag_impulse_{r}_ns" for r in REGIONS}
    if not all(c in runs for c in columns.values()):
        return []
    lines = ["## Where the bag pushes the occupant", "",
             "Shares of the bag's axial contact impulse on each body region "
             "(`bag_impulse_<region>_ns`), mean over the design points, and the smallest "
             "thorax share of any point.", "",
             "| configuration | " + " | ".join(REGIONS) + " | thorax, smallest |",
             "|" + "---|" * (len(REGIONS) + 2)]
    for config, group in runs.groupby("config", sort=True):
        impulses = group[list(columns.values())].fillna(0.0).to_numpy()
        totals = impulses.sum(axis=1, keepdims=True)
        if not (totals > 0).any():
            continue
        shares = impulses[totals[:, 0] > 0] / totals[totals[:, 0] > 0]
        cells = " | ".join(f"{100 * x:.0f} %" for x in shares.mean(axis=0))
        thorax = 100 * shares[:, REGIONS.index("thorax")].min()
        lines.append(f"| {config} | {cells} | {thorax:.0f} % |")
    return lines


def heidelberg_section(linearity_csv: Path) -> list[str]:
    """The Heidelberg test at 2 cm (linearity sweep of the same study folder) against Hallman."""
    if not linearity_csv.is_file():
        return []
    table = pd.read_csv(linearity_csv)
    table = table[table["status"] == "ok"]
    c_ref, vc_ref = HALLMAN_2008
    lines = ["## Heidelberg test at 2 cm against Hallman et al. 2008", "",
             f"Hallman's stationary MADYMO occupant: {c_ref} % chest compression, "
             f"VC {vc_ref} m/s. One factor varied at a time (`linearity.csv`):", "",
             "| factor | level | compression (%) | vs Hallman | VC (m/s) | vs Hallman |",
             "|---|---|---|---|---|---|"]
    for _, row in table.iterrows():
        c, vc = row["peak_chest_compression_pct"], row["peak_vc_mps"]
        lines.append(f"| {row['factor']} | {row['level']:g} | {c:.2f} | "
                     f"{100 * (c / c_ref - 1):+.1f} % | {vc:.3f} | "
                     f"{100 * (vc / vc_ref - 1):+.1f} % |")
    strap = [at_peak_load(linearity_csv.with_name("linearity_runs") / f"B_{level:.6g}")
             for level in table.loc[table["factor"] == "B", "level"]]
    strap = [row for row in strap if row is not None]
    if strap:
        lines += ["", "The bag at the moment of its largest push on the occupant (the sum of "
                  "`bag_load_<region>_n`), strap length varied (from each run's channels):", "",
                  "| strap (m) | time after firing (ms) | push (N) | gauge pressure (kPa) | "
                  "volume (L) | of it lobes (L) | face on the body (cm²) | lobes' contact "
                  "(cm²) | Δp × contact (N) | peak rib deflection (mm) |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        lines += [f"| {r['strap_m']:g} | {r['time_ms']:.1f} | {r['push_n']:.0f} | "
                  f"{r['gauge_kpa']:.1f} | {r['volume_l']:.3f} | {r['spill_l']:.3f} | "
                  f"{1e4 * r['blocked_m2']:.0f} | {1e4 * r['lobe_m2']:.0f} | "
                  f"{1e3 * r['gauge_kpa'] * (r['blocked_m2'] + r['lobe_m2']):.0f} | "
                  f"{1e3 * r['rib_m']:.1f} |" for r in strap]
    return lines


def at_peak_load(folder: Path) -> dict[str, float] | None:
    """Bag state at the bag's largest push on the occupant in one run folder (None without
    its files), and the run's peak rib deflection."""
    summary, channels = folder / "summary.json", folder / "channels.parquet"
    if not (summary.is_file() and channels.is_file()):
        return None
    parameters = json.loads(summary.read_text())["parameters"]["airbag"]
    ch = pd.read_parquet(channels)
    ribs = [c for c in ch.columns if c.endswith("_deflection_m") and "rib" in c]
    push = ch[[f"bag_load_{r}_n" for r in REGIONS]].sum(axis=1).to_numpy()
    k = int(push.argmax())
    return {"strap_m": parameters["strap_length_m"],
            "time_ms": 1e3 * (ch["time_s"].iloc[k] - parameters["fire_time_s"]),
            "gauge_kpa": (ch["bag_pressure_pa"].iloc[k] - AMBIENT_PRESSURE_PA) / 1e3,
            "volume_l": 1e3 * ch["bag_volume_m3"].iloc[k],
            "spill_l": 1e3 * ch["bag_spill_volume_m3"].iloc[k],
            "blocked_m2": ch["bag_blocked_area_m2"].iloc[k],
            "lobe_m2": ch["bag_spill_area_m2"].iloc[k],
            "push_n": float(push[k]),
            "rib_m": float(ch[ribs].max().max())}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs_csv")
    parser.add_argument("--study-table", default=str(STUDY_TABLE))
    parser.add_argument("--notes", help="markdown appended verbatim")
    parser.add_argument("--out", default=str(ROOT / "docs" / "fidelity.md"))
    args = parser.parse_args()
    runs = pd.read_csv(args.runs_csv)
    runs = runs[runs["status"] == "ok"]
    study = pd.read_csv(args.study_table)
    linearity = Path(args.runs_csv).with_name("linearity.csv")
    lines = ["# Fidelity: the model against the study and the cadavers", "",
             f"Written by `tools/fidelity.py` from a study run's `{Path(args.runs_csv).name}` "
             f"({len(runs)} finished runs)"
             + (" and its `linearity.csv` (`scenarios/linearity.py`, same folder)"
                if linearity.is_file() else "") + ". Anchors: `docs/study.md` §7.", ""]
    for section in (sid2s_section(runs, study), rate_section(runs), loads_section(runs),
                    heidelberg_section(linearity)):
        if section:
            lines += [*section, ""]
    if args.notes:
        lines += [Path(args.notes).read_text().rstrip(), ""]
    Path(args.out).write_text("\n".join(lines))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
