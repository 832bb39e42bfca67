"""``oopdrake report DIR``: the DoE report of a batch folder (no Drake; pandas, statsmodels, mpl).

Reads ``DIR/runs.csv`` (and ``DIR/design.json`` for the factor names and levels, if present)
and writes

* ``DIR/report.html`` — one self-contained page, figures embedded as base64 PNG;
* ``DIR/report.md`` — the same text and tables, figures linked from ``DIR/figures/``;
* ``DIR/figures/<config>/<response>_<kind>.png``;
* ``DIR/equations.csv`` — ``config, response, term, coded, actual``: one row per model term
  (``Intercept``, ``A``, ..., ``A:B:C``) per fitted response.

Per configuration: the design and run tables, failed runs (excluded from the fits), the %IARV
table (runs reaching 80 % / 100 % of an IARV flagged) and, per response, the coded and actual
equations, effects with % contribution and Lenth's limits, half-normal plot, Pareto chart,
contour and 3-D surface plots (other factors at their centre), interaction plots and the cube
plot. A response that cannot be fitted (NaN runs leaving the model inestimable, a constant
response) is reported with the reason; the report itself does not fail.
"""

from __future__ import annotations

import base64
import contextlib
import html
import itertools
import json
import math
import os
import re
import shutil
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from oopdrake.atomic import write_text_atomic
from oopdrake.doe.analysis import FitResult
from oopdrake.doe.batch import LEAD_COLUMNS, STATUS_COLUMNS
from oopdrake.doe.design import Factor
from oopdrake.doe.rsm import (
    FIT_SUMMARY_NOTE,
    ResponseFit,
    diagnostics,
    fit_one,
    fit_summary_table,
)
from oopdrake.doe.sensitivity import SobolIndex, sobol_indices
from oopdrake.errors import UserError
from oopdrake.injury.iarv import IARV_FLAG_PCT

__all__ = ["default_responses", "metric_columns", "read_batch", "write_report"]

BOOKKEEPING = (*LEAD_COLUMNS, *STATUS_COLUMNS, "point_type")
_TEXT_COLUMNS = ("config", "label", "status", "reason", "folder")
IARV_PREFIX = "iarv_pct_"
RISK_PREFIX = "risk_ais3_"
RISK_EXTRAPOLATED = "risk_ais3_extrapolated"
MAX_IARV = "max_iarv_pct"
#: The study flags runs reaching IARV_FLAG_PCT of an IARV (docs/study.md §6); 100 % is the IARV.
FLAG_PCT = (IARV_FLAG_PCT, 100.0)
_BALANCE = re.compile(r"balance.*error")
_NUMBER = re.compile(r"^[-+]?(\d|\.\d)|^n/a$")

# docs/study.md §4: R² of straight-line fits to one-factor sweeps (Heidelberg).
#: The study's linearity check (docs/study.md §4): factor → (name, R² of the straight-line fit of
#: the Heidelberg peak VC, of the rib % compression) over one-factor sweeps.
STUDY_LINEARITY_R2: dict[str, tuple[str, float, float]] = {
    "A": ("mass flow rate scale", 0.91, 0.80),
    "B": ("strap length", 0.67, 0.60),
    "C": ("fabric permeability", 0.75, 0.77),
}


# ----------------------------------------------------------------------------- document model


@dataclass
class Heading:
    """A section title."""

    level: int
    text: str


@dataclass
class Para:
    """A paragraph (plain text)."""

    text: str


@dataclass
class Equation:
    """A one-line equation shown in monospace."""

    text: str


@dataclass
class Table:
    """A table of strings; ``flags[(row, col)]`` is ``warn`` or ``over`` (IARV highlights)."""

    columns: list[str]
    rows: list[list[str]]
    flags: dict[tuple[int, int], str] = field(default_factory=dict)


@dataclass
class Figure:
    """A PNG (path relative to the report folder) with a caption. The HTML page embeds it when
    ``embed`` (reduced, :func:`_embedded_png`), else links the full-size file."""

    path: str
    caption: str
    embed: bool = True


#: Width (px) and palette size of the figures embedded in report.html: line plots and
#: contours on a few flat colours stay legible, and the page stays small enough to e-mail.
EMBED_WIDTH_PX, EMBED_COLOURS = 560, 64
#: Figure kinds embedded in report.html for each response (the others are linked): the
#: effects, the model graph and the cube, as Design-Expert's report leads with.
EMBEDDED_KINDS = ("half_normal", "contour_", "cube", "sobol")


def _embedded_png(path: Path) -> bytes:
    """A PNG reduced for embedding: at most EMBED_WIDTH_PX wide, EMBED_COLOURS colours."""
    import io

    from PIL import Image

    with Image.open(path) as image:
        image = image.convert("RGB")
        if image.width > EMBED_WIDTH_PX:
            height = round(image.height * EMBED_WIDTH_PX / image.width)
            image = image.resize((EMBED_WIDTH_PX, height), Image.Resampling.LANCZOS)
        image = image.quantize(colors=EMBED_COLOURS, method=Image.Quantize.MEDIANCUT)
        out = io.BytesIO()
        image.save(out, "PNG", optimize=True)
    return out.getvalue()


Block = Heading | Para | Equation | Table | Figure


# ----------------------------------------------------------------------------- reading


def _num(value: Any, fmt: str = ".4g") -> str:
    if value is None:
        return "n/a"
    try:
        x = float(value)
    except (TypeError, ValueError):
        return str(value)
    if not math.isfinite(x):
        return "n/a"
    return format(x, fmt)


def _float(value: Any) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def read_batch(out_dir: str | Path) -> tuple[pd.DataFrame, list[Factor], dict[str, Any]]:
    """runs.csv, the factors (from design.json, else inferred from the table) and design.json."""
    out = Path(out_dir)
    if not out.is_dir():
        raise UserError(f"{out}: not a folder (give the --out folder of `oopdrake doe`)")
    path = out / "runs.csv"
    if not path.is_file():
        raise UserError(f"{out}: no runs.csv (run `oopdrake doe DESIGN.yaml --out {out}` first)")
    try:
        runs = pd.read_csv(path, dtype={c: str for c in _TEXT_COLUMNS}, keep_default_na=True)
    except (pd.errors.EmptyDataError, pd.errors.ParserError, UnicodeDecodeError,
            ValueError) as exc:
        raise UserError(f"{path}: cannot read ({str(exc).splitlines()[0]})") from None
    for col in _TEXT_COLUMNS:
        if col in runs.columns:
            runs[col] = runs[col].fillna("").astype(str)
    for col in ("config", "label", "std_order", "run_order", "status"):
        if col not in runs.columns:
            raise UserError(f"{path}: column {col!r} is missing; not a runs.csv of a batch")
    meta: dict[str, Any] = {}
    with contextlib.suppress(OSError, ValueError):
        meta = json.loads((out / "design.json").read_text(encoding="utf-8"))
    factors: list[Factor] = []
    for spec in meta.get("factors", []) if isinstance(meta, dict) else []:
        with contextlib.suppress(UserError, KeyError, TypeError):
            factors.append(Factor(spec["key"], spec["field"], float(spec["low"]),
                                  float(spec["high"]), spec.get("name", ""),
                                  spec.get("unit", "")))
    if not factors or any(f.key not in runs.columns for f in factors):
        factors = []
        for col in runs.columns:
            if re.fullmatch(r"[A-Z]", str(col)):
                values = pd.to_numeric(runs[col], errors="coerce").dropna()
                if values.nunique() >= 2:
                    factors.append(Factor(col, col, float(values.min()), float(values.max())))
    if not factors:
        raise UserError(f"{path}: no factor columns (A, B, ...) with two levels")
    return runs, factors, meta if isinstance(meta, dict) else {}


def metric_columns(runs: pd.DataFrame, factors: Sequence[Factor]) -> list[str]:
    """Every numeric column that is neither bookkeeping nor a factor."""
    keys = {f.key for f in factors}
    out = []
    for col in runs.columns:
        if col in BOOKKEEPING or col in keys or str(col).endswith("_coded"):
            continue
        if pd.to_numeric(runs[col], errors="coerce").notna().any() or runs[col].isna().all():
            out.append(col)
    return out


#: Metrics that are bookkeeping rather than responses: times of peaks, bag geometry and
#: timing, per-rib rates/VC/compression (the per-rib deflections and the thorax-level values
#: are kept). ``--response`` fits any of them on request.
_NOT_DEFAULT = re.compile(
    r"(_t_s|_t1_s|_t2_s)$|^bag_(?!peak_pressure_pa$)"
    r"|^(rib\d|rib_\w+|abdomen_\w+)_(deflection_rate_mps|vc_mps|compression_pct)$")


def default_responses(runs: pd.DataFrame, factors: Sequence[Factor]) -> list[str]:
    """Metrics to fit by default: the injury criteria, per-rib deflections, %IARV and the bag's
    peak pressure (not ``wall_*``, balance errors, ``iarv_pct_*``, the AIS3+ risks, which are
    functions of the criteria, or bookkeeping metrics)."""
    return [c for c in metric_columns(runs, factors)
            if not c.startswith("wall_") and not _BALANCE.search(c)
            and not c.startswith((IARV_PREFIX, RISK_PREFIX)) and not _NOT_DEFAULT.search(c)]


# ----------------------------------------------------------------------------- fitting


def _largest(result: FitResult, n: int) -> list[str]:
    """The ``n`` factors with the largest |main effect|, in factor order."""
    main = {e.term: abs(e.effect) for e in result.screening if ":" not in e.term}
    top = sorted(result.keys, key=lambda k: -main.get(k, 0.0))[:n]
    return [k for k in result.keys if k in top]


def _plot_pairs(result: FitResult) -> list[tuple[str, str]]:
    """Factor pairs for interaction plots: all pairs of (up to) the three largest factors."""
    return list(itertools.combinations(_largest(result, 3), 2))


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("_") or "x"


def _optimum_blocks(out: Path, labels: dict[str, str]) -> list[Block]:
    """The optimised design point of ``oopdrake optimize`` (DIR/optimum.json), if there is one:
    its levels, desirability, and per configuration the predicted responses with their
    prediction intervals beside the confirmation runs' simulated ones."""
    from oopdrake.doe.optimize import inside_interval

    path = out / "optimum.json"
    if not path.is_file():
        return []
    try:
        best = json.loads(path.read_text(encoding="utf-8"))
        levels = ", ".join(f"{labels.get(k, k)} = {_num(v, '.4g')}"
                           for k, v in best["factors"].items())
        rows = []
        for config, entry in best["configurations"].items():
            for response, predicted in entry["predicted"].items():
                band = entry["interval"].get(response)
                simulated = entry["simulated"].get(response)
                inside = {None: "", True: "yes", False: "**no**"}[
                    inside_interval(band, simulated)]
                rows.append([config, response, _num(predicted, ".4g"),
                             "n/a" if band is None else
                             f"{_num(band[0], '.4g')} … {_num(band[1], '.4g')}",
                             "n/a" if simulated is None else _num(simulated, ".4g"), inside])
        goals = "; ".join(
            f"{'ln ' if g.get('transform') == 'ln' else ''}{g['response']} {g['goal']} over "
            f"{g['over']}" + (f" of {', '.join(g['configurations'])}"
                              if g.get("configurations") else "")
            for g in best.get("goals", []))
    except (OSError, ValueError, KeyError, TypeError) as exc:
        return [Heading(2, "Optimised design point"),
                Para(f"{path.name} cannot be read ({type(exc).__name__}: {exc}).")]
    return [Heading(2, "Optimised design point"),
            Para(f"`oopdrake optimize` (goals: {goals}) found {levels}, overall "
                 f"desirability {_num(best['objective'], '.3f')}. Predicted on the fitted "
                 "surfaces with 95 % prediction intervals, and simulated in every "
                 "configuration (confirmation runs):"),
            Table(["configuration", "response", "predicted", "95 % prediction interval",
                   "simulated", "inside"], rows)]


def _sobol(result: FitResult, notes: list[str]) -> list[SobolIndex]:
    """Sobol' indices of a fitted surface (none, with a note, where they are undefined)."""
    try:
        return sobol_indices(result.predict, result.factors)
    except UserError as exc:
        notes.append(f"Sobol' indices not computed: {exc}.")
        return []


def _figures(result: FitResult, folder: Path, rel: str, labels: dict[str, str],
             notes: list[str], indices: Sequence[SobolIndex] = ()) -> list[Figure]:
    from oopdrake.doe import plots

    stem = _safe(result.response)
    jobs: list[tuple[str, str, Any]] = [
        ("half_normal", "Half-normal plot of the effects with Lenth's ME and SME",
         lambda p: plots.half_normal_plot(result, p)),
        ("pareto", "Pareto chart of |t| = |effect|/PSE with the t-value and Bonferroni limits",
         lambda p: plots.pareto_chart(result, p)),
    ]

    def held(pair: Sequence[str]) -> str:
        others = [k for k in result.keys if k not in pair]
        return f", {', '.join(others)} at the centre" if others else ""

    if len(result.keys) >= 2:  # model graphs over the two factors with the largest effects
        x, y = _largest(result, 2)
        jobs.append((f"contour_{x}{y}", f"Contours over {x} and {y}{held((x, y))}",
                     lambda p, x=x, y=y: plots.contour_plot(result, p, x, y, labels=labels)))
        jobs.append((f"surface_{x}{y}", f"3-D surface over {x} and {y}{held((x, y))}",
                     lambda p, x=x, y=y: plots.surface_plot(result, p, x, y, labels=labels)))
    for x, y in _plot_pairs(result):
        jobs.append((f"interaction_{x}{y}", f"Interaction {x}×{y}{held((x, y))}",
                     lambda p, x=x, y=y: plots.interaction_plot(result, p, x, y,
                                                                labels=labels)))
    if result.residual_df > 0:  # a saturated 2^k has no residuals
        jobs.append(("residuals", "Residual diagnostics: normal plot, residuals vs predicted, "
                     "Cook's distance", lambda p: plots.residual_plots(result, diagnostics(result),
                                                                       p)))
    if indices:
        jobs.append(("sobol", "Sobol' indices of the fitted surface: first order and total",
                     lambda p: plots.sobol_chart(indices, p, labels=labels)))
    if len(result.keys) >= 3:
        keys = _largest(result, 3)
        jobs.append(("cube", f"Cube plot of the predicted response over {', '.join(keys)}"
                     f"{held(keys)}", lambda p: plots.cube_plot(result, p, keys, labels=labels)))
    out = []
    for kind, caption, draw in jobs:
        name = f"{stem}_{kind}.png"
        try:
            draw(folder / name)
        except Exception as exc:  # noqa: BLE001 - one bad figure must not stop the report
            notes.append(f"figure {kind} not drawn: {type(exc).__name__}: {exc}")
            continue
        out.append(Figure(f"{rel}/{name}", caption,
                          embed=any(kind.startswith(k) for k in EMBEDDED_KINDS)))
    return out


# ----------------------------------------------------------------------------- sections


def _superscript(n: int) -> str:
    return str(n).translate(str.maketrans("0123456789", "⁰¹²³⁴⁵⁶⁷⁸⁹"))


def _linearity_rows(out: Path) -> tuple[list[str], list[list[str]]]:
    """The linearity table: the study's R², and ours when ``linearity_r2.csv`` is present."""
    path = out / "linearity_r2.csv"
    study = [(f"{key} {name}", f"{vc:.2f}", f"{comp:.2f}")
             for key, (name, vc, comp) in STUDY_LINEARITY_R2.items()]
    if not path.is_file():
        return (["factor", "R² peak VC", "R² rib % compression"], [list(r) for r in study])
    ours = pd.read_csv(path).set_index("factor")
    rows = []
    for name, vc, comp in study:
        key = name.split()[0]
        mine = ours.loc[key] if key in ours.index else None
        rows.append([name, vc, _num(mine["r2_peak_vc"]) if mine is not None else "n/a",
                     comp, _num(mine["r2_chest_compression"]) if mine is not None else "n/a"])
    return (["factor", "R² peak VC (study)", "R² peak VC (oopdrake)",
             "R² rib % compression (study)", "R² chest % compression (oopdrake)"], rows)


_DESIGN_TEXT = {
    "face_centered_ccd": "a face-centred central composite design (the 2^k cube, the 2k axial "
                         "points on the faces and the centre point)",
    "box_behnken": "a Box–Behnken design (the edge mid-points and the centre point)",
    "latin_hypercube": "a Latin hypercube of space-filling points",
    "sobol": "a scrambled Sobol' sequence of space-filling points",
}


def _rsm_assumptions(meta: dict[str, Any]) -> list[Block]:
    """The model section of a response-surface batch (any design but the 2^k)."""
    design = str(meta.get("design"))
    return [
        Heading(2, "Model and assumptions"),
        Para(f"Each configuration is {_DESIGN_TEXT.get(design, design)}, one run per point. "
             "For each response the linear, two-factor-interaction and quadratic models are "
             "compared in a fit summary, and the one with the smallest PRESS (the sum of the "
             "squared leave-one-out prediction errors) is fitted and shown. The simulator is "
             "deterministic, so there is no pure error: replicated points would repeat a "
             "number, and no lack-of-fit test can be made. Effects, Lenth's limits and the "
             "half-normal plot are those of the two-level factorial terms."),
        Para("Coded equations use factors coded −1 (low) … +1 (high); actual equations use "
             "the factor values in the units of runs.csv (the scenario field units). A "
             "square such as A² is the coded factor squared in the coded equation and the "
             "actual value squared in the actual one."),
    ]


def _assumptions(factors: Sequence[Factor], meta: dict[str, Any], out: Path) -> list[Block]:
    if meta.get("design", "full_factorial") != "full_factorial":
        return _rsm_assumptions(meta)
    k = len(factors)
    centre = int(meta.get("center_points") or 0)
    n = 2**k
    residual = (f"The design has {centre} centre point(s), which give {centre} residual "
                "degree(s) of freedom; the statistics that need them are shown where defined."
                if centre else
                "With as many coefficients as runs the model reproduces every run exactly: "
                "there are no residual degrees of freedom, so no error variance, standard "
                "errors, t or F tests, adjusted or predicted R² can be estimated (shown as "
                "n/a).")
    blocks: list[Block] = [
        Heading(2, "Model and assumptions"),
        Para(f"Each configuration is a single-replicate 2{_superscript(k)} full factorial "
             f"({n} runs) "
             f"fitted by least squares with the saturated model: the intercept, all {k} main "
             f"effects and all interactions ({n} coefficients for {n} runs). {residual}"),
        Para("Active effects are judged with Lenth's (1989) method instead: the pseudo standard "
             "error PSE from the smaller effects, the margin of error ME (individual, "
             "t(0.975, m/3)·PSE) and the simultaneous margin SME. Effects beyond ME on the "
             "half-normal plot and the Pareto chart are probably active, beyond SME active "
             "for the whole family. Effect = 2 × coded coefficient; % contribution = 100 · "
             "SS(term) / corrected total SS. The simulations are deterministic, so Lenth's "
             "'error' is the size of the inactive higher-order effects, not run-to-run noise."),
        Para("Two levels per factor assume the response is roughly linear in each factor "
             "between its levels: curvature is not estimable without centre points, and "
             "predictions between the levels (contours, surfaces) interpolate that linear-"
             "with-interactions model. The study checked the assumption with one-factor sweeps "
             "on the Heidelberg model (docs/study.md §4, R² of straight-line fits below); treat "
             "predictions away from the corners with the caution these R² values suggest."),
        Table(*_linearity_rows(out)),
        Para("oopdrake's values come from `python scenarios/linearity.py --out DIR` (5 levels "
             "per factor on the Heidelberg test at 2 cm, others nominal), when it was run."),
        *([Figure("linearity.png", "Linearity check: peak VC and chest compression against "
                  "each factor, with straight-line fits")]
          if (out / "linearity.png").is_file() else []),
        Para("Coded equations use factors coded −1 (low) … +1 (high); actual equations use "
             "the factor values in the units of runs.csv (the scenario field units)."),
    ]
    return blocks


def _design_blocks(factors: Sequence[Factor], runs: pd.DataFrame) -> list[Block]:
    rows = [[f.key, f.name or "", f.field, _num(f.low), _num(f.high), f.unit or ""]
            for f in factors]
    blocks: list[Block] = [Heading(3, "Factors"),
                           Table(["key", "name", "field", "low", "high", "unit"], rows)]
    design_rows = []
    for r in runs.itertuples(index=False):
        row = [str(r.label), str(r.std_order), str(r.run_order)]
        for f in factors:
            value = float(getattr(r, f.key))
            row.append(_num(float(f.to_coded(value)), "+.3g"))
        row += [_num(getattr(r, f.key)) for f in factors]
        design_rows.append(row)
    blocks += [Heading(3, "Design (standard order; run order randomised if seeded)"),
               Table(["label", "std", "run", *[f"{f.key} coded" for f in factors],
                      *[f.key for f in factors]], design_rows)]
    return blocks


def _run_blocks(factors: Sequence[Factor], runs: pd.DataFrame,
                responses: Sequence[str]) -> list[Block]:
    cols = ["label", *[f.key for f in factors], "status", *responses]
    rows = []
    for _, r in runs.iterrows():
        row = [str(r["label"]), *[_num(r[f.key]) for f in factors], str(r["status"])]
        row += [_num(r[c]) for c in responses]
        rows.append(row)
    blocks: list[Block] = [Heading(3, "Runs"), Table(cols, rows)]
    failed = runs[runs["status"] != "ok"]
    if len(failed):
        blocks.append(Para(f"{len(failed)} failed run(s), excluded from every fit below:"))
        blocks.append(Table(["label", "status", "reason"],
                            [[str(r["label"]), str(r["status"]), str(r["reason"]) or "—"]
                             for _, r in failed.iterrows()]))
    else:
        blocks.append(Para("All runs finished (status ok)."))
    return blocks


def _iarv_blocks(factors: Sequence[Factor], runs: pd.DataFrame) -> list[Block]:
    cols = [c for c in runs.columns if str(c).startswith(IARV_PREFIX)]
    if MAX_IARV in runs.columns:
        cols.append(MAX_IARV)
    cols = [c for c in cols if pd.to_numeric(runs[c], errors="coerce").notna().any()]
    blocks: list[Block] = [Heading(3, "Injury values as % of the IARVs")]
    if not cols:
        blocks.append(Para("No %IARV columns (iarv_pct_*) for this configuration (a bag-only "
                           "run or no dummy): nothing to flag."))
        return blocks
    warn, over = FLAG_PCT
    rows, flags = [], {}
    flagged: dict[str, list[str]] = {"warn": [], "over": []}
    for i, (_, r) in enumerate(runs.iterrows()):
        row = [str(r["label"]), *[_num(r[f.key]) for f in factors], str(r["status"])]
        hits = {"warn": [], "over": []}
        for c in cols:
            value = _float(r[c])
            text = _num(value, ".4g")
            if math.isfinite(value) and value >= warn:
                level = "over" if value >= over else "warn"
                flags[(i, len(row))] = level
                text += " (≥100 %)" if level == "over" else " (≥80 %)"
                if c != MAX_IARV:
                    hits[level].append(f"{c.removeprefix(IARV_PREFIX)} {value:.0f} %")
            row.append(text)
        rows.append(row)
        for level in ("warn", "over"):
            if hits[level]:
                flagged[level].append(f"{r['label']} ({', '.join(hits[level])})")
    names = [c.removeprefix(IARV_PREFIX) for c in cols]
    blocks.append(Table(["label", *[f.key for f in factors], "status", *names], rows, flags))
    blocks.append(Para("Runs reaching 80–100 % of an IARV: "
                       + ("; ".join(flagged["warn"]) or "none") + ". Runs at or above 100 % "
                       "of an IARV: " + ("; ".join(flagged["over"]) or "none") + "."))
    return blocks


def _risk_blocks(factors: Sequence[Factor], runs: pd.DataFrame) -> list[Block]:
    """The AIS3+ probabilities of each run, extrapolated curves marked."""
    regions = [c for c in ("head", "neck", "chest", "joint")
               if f"{RISK_PREFIX}{c}" in runs.columns
               and pd.to_numeric(runs[f"{RISK_PREFIX}{c}"], errors="coerce").notna().any()]
    if not regions:
        return []
    blocks: list[Block] = [Heading(3, "Probability of an AIS3+ injury")]
    rows = []
    marked = set()
    for _, r in runs.iterrows():
        extrapolated = str(r.get(RISK_EXTRAPOLATED, "") or "")
        extrapolated = set(extrapolated.split(",")) if extrapolated not in ("", "nan") else set()
        row = [str(r["label"]), *[_num(r[f.key]) for f in factors], str(r["status"])]
        for region in regions:
            value = _float(r[f"{RISK_PREFIX}{region}"])
            text = "n/a" if not math.isfinite(value) else f"{100 * value:.1f} %"
            if region in extrapolated or (region == "joint" and extrapolated):
                text += " *"
                marked.add(region)
            row.append(text)
        rows.append(row)
    blocks.append(Table(["label", *[f.key for f in factors], "status", *regions], rows))
    blocks.append(Para(
        "NHTSA NCAP risk curves (73 FR 40016, 2008; Eppinger et al. 1999): HIC15, Nij and the "
        "peak upper-neck force, the peak chest deflection, and their joint probability 1 − Π(1 "
        "− P). They were derived for adult Hybrid III dummies in frontal loading; * marks a "
        "value taken from another dummy's curve (the children, the SID-IIs head and lateral "
        "ribs, the 50th-percentile human model): an extrapolation, to rank designs rather than "
        "to quote" + (f" (here: {', '.join(sorted(marked))})" if marked else "") + "."))
    return blocks


def _response_blocks(config: str, fit: ResponseFit, fig_dir: Path, rel: str,
                     labels: dict[str, str], eq_rows: list[dict[str, Any]]) -> list[Block]:
    blocks: list[Block] = [Heading(3, f"Response {fit.response}")]
    blocks += [Para(n) for n in fit.notes]
    result = fit.result
    if result is None:
        blocks.append(Para(f"Not fitted: {fit.reason}."))
        return blocks
    if fit.orders:
        blocks.append(Para(f"Fit summary. {FIT_SUMMARY_NOTE}"))
        blocks.append(Table(*fit_summary_table(fit.orders)))
    blocks += [Para(f"Model {result.formula} on {result.n_runs} runs, residual df "
                    f"{result.residual_df}."),
               Para("Coded equation (factors −1 … +1):"), Equation(result.equation("coded")),
               Para("Actual equation (factor values in the units of runs.csv):"),
               Equation(result.equation("actual"))]
    for term in ["Intercept", *result.terms]:
        eq_rows.append({"config": config, "response": result.response, "term": term,
                        "coded": result.coded[term], "actual": result.actual[term]})
    rows = [[e.term, _num(e.coded_coef, ".5g"), _num(e.effect, ".5g"), _num(e.sum_sq, ".4g"),
             _num(e.pct_contribution, ".2f"), _num(e.t_lenth, ".3g")]
            for e in result.effects]
    blocks.append(Table(["term", "coded coefficient", "effect", "SS", "% contribution",
                         "t (Lenth)"], rows))
    lt = result.lenth
    if lt.pse is None:
        blocks.append(Para(f"Lenth: n/a (needs at least 3 effects, have {lt.n_effects})."))
    else:
        active = [e.term for e in result.screening if lt.me is not None and
                  abs(e.effect) > lt.me]
        blocks.append(Para(
            f"Lenth (m = {lt.n_effects} effects, d = {lt.df:.3g}, alpha = {lt.alpha:g}): "
            f"PSE = {_num(lt.pse, '.4g')}, ME = {_num(lt.me, '.4g')}, SME = "
            f"{_num(lt.sme, '.4g')}; |effect| > ME: {', '.join(active) or 'none'}. "
            f"R² = {_num(result.r_squared, '.4g')}, adjusted R² = "
            f"{_num(result.adj_r_squared, '.4g')}, predicted R² = "
            f"{_num(result.pred_r_squared, '.4g')}."))
    notes: list[str] = []
    indices = _sobol(result, notes)
    if indices:
        blocks.append(Para("Global sensitivity on the fitted surface (each factor uniform over "
                           "its range): Sobol' first-order index S1, the share of the "
                           "response's variance a factor causes alone, and total index ST, "
                           "alone and through its interactions (± 95 % bootstrap)."))
        blocks.append(Table(["factor", "S1", "ST"], [
            [labels.get(i.factor, i.factor), f"{_num(i.first_order, '.3f')} ± "
             f"{_num(i.first_order_conf, '.2f')}", f"{_num(i.total, '.3f')} ± "
             f"{_num(i.total_conf, '.2f')}"] for i in indices]))
    blocks += _figures(result, fig_dir, rel, labels, notes, indices)
    blocks += [Para(n) for n in notes]
    return blocks


# ----------------------------------------------------------------------------- rendering


def _md_cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def render_markdown(blocks: Sequence[Block]) -> str:
    """The blocks as GitHub-flavoured Markdown (figures as links to the PNG files)."""
    lines: list[str] = []
    for b in blocks:
        if isinstance(b, Heading):
            lines += [f"{'#' * b.level} {b.text}", ""]
        elif isinstance(b, Para):
            lines += [b.text, ""]
        elif isinstance(b, Equation):
            lines += ["```", b.text, "```", ""]
        elif isinstance(b, Table):
            lines.append("| " + " | ".join(_md_cell(c) for c in b.columns) + " |")
            lines.append("|" + "---|" * len(b.columns))
            for i, row in enumerate(b.rows):
                cells = []
                for j, c in enumerate(row):
                    cell = _md_cell(c)
                    cells.append(f"**{cell}**" if (i, j) in b.flags else cell)
                lines.append("| " + " | ".join(cells) + " |")
            lines.append("")
        elif isinstance(b, Figure):
            lines += [f"![{b.caption}]({b.path})", "", f"*{b.caption}*", ""]
    return "\n".join(lines).rstrip() + "\n"


_CSS = """
body { font-family: system-ui, sans-serif; max-width: 1100px; margin: 2em auto; padding: 0 1em;
       color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1em; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 2px 8px; text-align: right; }
th { background: #eee; text-align: center; } td.t { text-align: left; }
td.warn { background: #ffe08a; } td.over { background: #ff9c8a; font-weight: bold; }
pre { background: #f6f6f6; padding: 0.5em; overflow-x: auto; }
figure { display: inline-block; margin: 0.5em; vertical-align: top; }
figure img { max-width: 520px; } figcaption { font-size: 0.85em; color: #555; max-width: 520px; }
"""


def render_html(blocks: Sequence[Block], title: str, root: Path) -> str:
    """The blocks as one self-contained HTML page (PNGs read from ``root`` and embedded)."""
    e = html.escape
    parts = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
             f"<title>{e(title)}</title><style>{_CSS}</style></head><body>"]
    for b in blocks:
        if isinstance(b, Heading):
            parts.append(f"<h{b.level}>{e(b.text)}</h{b.level}>")
        elif isinstance(b, Para):
            parts.append(f"<p>{e(b.text)}</p>")
        elif isinstance(b, Equation):
            parts.append(f"<pre>{e(b.text)}</pre>")
        elif isinstance(b, Table):
            parts.append("<table><thead><tr>" + "".join(f"<th>{e(c)}</th>" for c in b.columns)
                         + "</tr></thead><tbody>")
            for i, row in enumerate(b.rows):
                cells = []
                for j, c in enumerate(row):
                    cls = b.flags.get((i, j)) or ("" if _NUMBER.match(c) else "t")
                    attr = f' class="{cls}"' if cls else ""
                    cells.append(f"<td{attr}>{e(c)}</td>")
                parts.append("<tr>" + "".join(cells) + "</tr>")
            parts.append("</tbody></table>")
        elif isinstance(b, Figure) and b.embed:
            data = base64.b64encode(_embedded_png(root / b.path)).decode("ascii")
            parts.append(f'<figure><a href="{e(b.path)}"><img alt="{e(b.caption)}" '
                         f'src="data:image/png;base64,{data}"></a><figcaption>{e(b.caption)}'
                         " (click for full size)</figcaption></figure>")
        elif isinstance(b, Figure):
            parts.append(f'<p class="figlink">Figure: <a href="{e(b.path)}">{e(b.caption)}'
                         "</a></p>")
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"


# ----------------------------------------------------------------------------- the report


def write_report(out_dir: str | Path, responses: Sequence[str] | None = None) -> Path:
    """Write report.html, report.md, figures/ and equations.csv into ``out_dir``.

    ``responses`` (default :func:`default_responses`) are runs.csv columns to fit. Returns the
    path of report.html. Input mistakes (no runs.csv, unknown response) are UserErrors.
    """
    out = Path(out_dir)
    runs, factors, meta = read_batch(out)
    metrics = metric_columns(runs, factors)
    if responses:
        unknown = [r for r in responses if r not in runs.columns]
        if unknown:
            raise UserError(f"--response {', '.join(unknown)}: not in {out / 'runs.csv'} "
                            f"(metrics: {', '.join(metrics) or 'none'})")
        bad = [r for r in responses if r not in metrics]
        if bad:
            raise UserError(f"--response {', '.join(bad)}: not a metric column (metrics: "
                            f"{', '.join(metrics) or 'none'})")
        chosen = list(dict.fromkeys(responses))
    else:
        chosen = default_responses(runs, factors)
    labels = {f.key: f.label for f in factors}
    title = f"DoE report: {Path(str(meta.get('design_file', out.name))).stem}"

    n_failed = int((runs["status"] != "ok").sum())
    configs = list(dict.fromkeys(runs["config"]))
    blocks: list[Block] = [
        Heading(1, title),
        Para(f"{len(runs)} runs in {len(configs)} configuration(s) ({', '.join(configs)}), "
             f"{len(runs) - n_failed} ok, {n_failed} failed; responses: "
             f"{', '.join(chosen) or 'none'}. Source: {out / 'runs.csv'}."),
    ]
    if meta.get("overrides"):
        blocks.append(Para("Scenario overrides applied to every run: "
                           + ", ".join(meta["overrides"]) + "."))
    blocks += _assumptions(factors, meta, out)
    blocks += _optimum_blocks(out, labels)

    fig_root = out / "figures"
    tmp_figs = Path(tempfile.mkdtemp(prefix=".figures.", dir=out))
    eq_rows: list[dict[str, Any]] = []
    try:
        for config in configs:
            sub = runs[runs["config"] == config].copy()
            if "std_order" in sub.columns:
                sub = sub.sort_values("std_order", kind="stable")
            ok = sub[sub["status"] == "ok"]
            present = [r for r in chosen
                       if pd.to_numeric(ok[r], errors="coerce").notna().any()] if len(ok) else []
            absent = [r for r in chosen if r not in present]
            blocks.append(Heading(2, f"Configuration {config}"))
            blocks += _design_blocks(factors, sub)
            blocks += _run_blocks(factors, sub, chosen)
            blocks += _iarv_blocks(factors, sub)
            blocks += _risk_blocks(factors, sub)
            if absent:
                blocks.append(Para("Not fitted (no finite value in any ok run of this "
                                   f"configuration): {', '.join(absent)}."))
            fig_dir = tmp_figs / _safe(config)
            fig_dir.mkdir(parents=True, exist_ok=True)
            for response in present:
                fit = fit_one(ok, factors, response, str(meta.get("design", "full_factorial")))
                blocks += _response_blocks(config, fit, fig_dir, f"figures/{_safe(config)}",
                                           labels, eq_rows)
        # figures/ now complete: swap it in, then render (the HTML embeds them from disk)
        if fig_root.exists():
            old = Path(tempfile.mkdtemp(prefix=".figures.old.", dir=out))
            os.replace(fig_root, old / "figures")
            os.replace(tmp_figs, fig_root)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp_figs, fig_root)
        fig_root.chmod(0o755)
    finally:
        shutil.rmtree(tmp_figs, ignore_errors=True)
    equations = pd.DataFrame(eq_rows, columns=["config", "response", "term", "coded", "actual"])
    write_text_atomic(out / "equations.csv", equations.to_csv(index=False))
    write_text_atomic(out / "report.md", render_markdown(blocks))
    html_path = out / "report.html"
    write_text_atomic(html_path, render_html(blocks, title, out))
    return html_path
