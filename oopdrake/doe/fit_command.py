"""``oopdrake fit``: regression equations, effects and Lenth limits from a run table (CSV).

Example::

    oopdrake fit runs.csv --factor A=1.4:9.0 --factor B=14:50 --factor C=0:0.01 \\
        --response peak_rib_mm [--terms "A+B+C+A:B+A:C" | --terms quadratic] [--json]
    oopdrake fit runs.csv --factor ... --response peak_rib_mm --fit-summary

Every input mistake raises :class:`oopdrake.errors.UserError` (the CLI prints it as one line and
exits with code 2); :func:`run` returns 0 on success.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path

import pandas as pd

from oopdrake.doe.analysis import FitResult, fit_reduced, fit_response
from oopdrake.doe.rsm import backward_elimination, fit_summary, format_fit_summary
from oopdrake.errors import UserError

__all__ = ["configure_parser", "parse_factor", "read_runs", "run"]

_FACTOR_SPEC = re.compile(r"^\s*([A-Za-z][A-Za-z0-9_]*)\s*=\s*(.+?)\s*$")


def configure_parser(parser: argparse.ArgumentParser) -> None:
    """Add the ``fit`` arguments to ``parser`` (a sub-parser made by the CLI)."""
    parser.description = (
        "Fit a response of a run table on its factors (coded and actual units): equations, "
        "effects, Lenth's PSE/ME/SME, R-squared and ANOVA; --fit-summary compares the linear, "
        "two-factor-interaction and quadratic models."
    )
    parser.add_argument("runs", type=Path, metavar="RUNS.csv",
                        help="run table: one column per factor (actual values) and responses")
    parser.add_argument("--factor", action="append", default=[], metavar="KEY=LOW:HIGH",
                        required=True,
                        help="a factor column and its low/high levels, e.g. A=1.4:9.0; repeat "
                             "for each factor (the levels define the -1/+1 coding)")
    parser.add_argument("--response", required=True, metavar="COLUMN",
                        help="response column to fit")
    model = parser.add_mutually_exclusive_group()
    model.add_argument("--terms", default=None, metavar="TERMS",
                       help="model terms (patsy), e.g. 'A+B+C+A:B+A:C', 'A*B+C' or with "
                            "squares 'A+B+A:B+A^2', or a named model: linear, 2fi, "
                            "quadratic; default: the full model with all interactions")
    model.add_argument("--reduce", choices=("me", "sme", "backward"), default=None,
                       help="fit the hierarchical reduced model: effects with |effect| above "
                            "Lenth's ME (or SME) plus the parents hierarchy needs, or "
                            "'backward': backward elimination from the quadratic model "
                            "(p > 0.1 out), keeping hierarchy")
    model.add_argument("--fit-summary", action="store_true",
                       help="compare the linear, 2FI and quadratic models (sequential F, "
                            "adjusted and predicted R-squared, PRESS) instead of fitting one")
    parser.add_argument("--add-parents", action="store_true",
                        help="add the parent terms a non-hierarchical --terms list lacks "
                             "(default: report an error)")
    parser.add_argument("--alpha", type=float, default=0.05,
                        help="significance level for ME/SME and the limits (default 0.05)")
    parser.add_argument("--json", action="store_true",
                        help="print the result as JSON instead of text")
    parser.add_argument("--plots", type=Path, default=None, metavar="DIR",
                        help="also save half-normal, Pareto, contour, surface, interaction and "
                             "cube plots (PNG) into DIR")


def parse_factor(spec: str) -> tuple[str, float, float]:
    """``"A=1.4:9.0"`` -> ``("A", 1.4, 9.0)``; anything else is a UserError."""
    match = _FACTOR_SPEC.match(spec or "")
    if not match or ":" not in match.group(2):
        raise UserError(
            f"--factor {spec!r}: expected KEY=LOW:HIGH, e.g. A=1.4:9.0 (KEY is the column name)"
        )
    key, levels = match.group(1), match.group(2)
    parts = levels.split(":")
    if len(parts) != 2:
        raise UserError(f"--factor {spec!r}: expected exactly two levels LOW:HIGH")
    values = []
    for name, text in zip(("LOW", "HIGH"), parts, strict=True):
        try:
            value = float(text.strip())
        except ValueError:
            raise UserError(
                f"--factor {spec!r}: {name} = {text.strip()!r} is not a number"
            ) from None
        if not math.isfinite(value):
            raise UserError(f"--factor {spec!r}: {name} = {text.strip()!r} must be finite")
        values.append(value)
    low, high = values
    if low == high:
        raise UserError(f"--factor {spec!r}: LOW == HIGH; the two levels must differ")
    return key, low, high


def read_runs(path: Path) -> pd.DataFrame:
    """Read the run table CSV; missing/empty/unparsable files are UserErrors."""
    path = Path(path)
    if not path.exists():
        raise UserError(f"{path}: run table not found")
    if path.is_dir():
        raise UserError(f"{path}: is a directory, expected a CSV run table")
    try:
        table = pd.read_csv(path)
    except pd.errors.EmptyDataError:
        raise UserError(f"{path}: the run table is empty") from None
    except (pd.errors.ParserError, UnicodeDecodeError, ValueError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise UserError(f"{path}: cannot parse the CSV ({first})") from None
    except OSError as exc:
        raise UserError(f"{path}: cannot read the run table ({exc.strerror or exc})") from None
    if table.empty:
        raise UserError(f"{path}: the run table has a header but no runs")
    table.columns = [str(c).strip() for c in table.columns]
    return table


def _can_encode(text: str) -> bool:
    encoding = getattr(sys.stdout, "encoding", None) or "utf-8"
    try:
        text.encode(encoding)
    except (UnicodeEncodeError, LookupError):
        return False
    return True


def _save_plots(result: FitResult, folder: Path) -> list[Path]:
    from oopdrake.doe import plots  # matplotlib only when asked for

    folder.mkdir(parents=True, exist_ok=True)
    stem = folder / result.response
    saved = [
        plots.half_normal_plot(result, f"{stem}_half_normal.png"),
        plots.pareto_chart(result, f"{stem}_pareto.png"),
    ]
    keys = result.keys
    if len(keys) >= 2:
        x, y = keys[0], keys[1]
        saved.append(plots.contour_plot(result, f"{stem}_contour_{x}{y}.png", x, y))
        saved.append(plots.surface_plot(result, f"{stem}_surface_{x}{y}.png", x, y))
        saved.append(plots.interaction_plot(result, f"{stem}_interaction_{x}{y}.png", x, y))
    if len(keys) >= 3:
        saved.append(plots.cube_plot(result, f"{stem}_cube.png", keys[:3]))
    return saved


def run(args: argparse.Namespace) -> int:
    """Execute ``oopdrake fit``; prints text or JSON, returns 0 (errors raise UserError)."""
    specs = list(getattr(args, "factor", None) or [])
    if not specs:
        raise UserError("--factor KEY=LOW:HIGH is required (once per factor)")
    factors: dict[str, tuple[float, float]] = {}
    for spec in specs:
        key, low, high = parse_factor(spec)
        if key in factors:
            raise UserError(f"--factor {spec!r}: factor {key} is given more than once")
        factors[key] = (low, high)
    alpha = float(getattr(args, "alpha", 0.05))
    if not 0.0 < alpha < 1.0:
        raise UserError(f"--alpha {alpha:g}: must be between 0 and 1")
    runs = read_runs(args.runs)
    for key in [*factors, args.response]:
        if key not in runs.columns:
            cols = ", ".join(runs.columns)
            raise UserError(f"{args.runs}: no column {key!r} (columns: {cols})")
    if getattr(args, "fit_summary", False):
        try:
            rows = fit_summary(runs, factors, args.response)
        except UserError as exc:
            raise UserError(f"{args.runs}: {exc}") from None
        if getattr(args, "json", False):
            print(json.dumps({"response": args.response,
                              "models": [r.to_dict() for r in rows]}, indent=2,
                             allow_nan=False))
        else:
            print(format_fit_summary(args.response, rows, unicode=_can_encode("²")))
        return 0
    try:
        reduce = getattr(args, "reduce", None)
        if reduce == "backward":
            result = backward_elimination(runs, factors, args.response)
        elif reduce:
            result = fit_reduced(runs, factors, args.response, criterion=reduce, alpha=alpha)
        else:
            result = fit_response(
                runs, factors, args.response, getattr(args, "terms", None),
                add_parents=bool(getattr(args, "add_parents", False)), alpha=alpha,
            )
    except UserError as exc:
        raise UserError(f"{args.runs}: {exc}") from None
    saved: list[Path] = []
    plot_dir = getattr(args, "plots", None)
    if plot_dir is not None:
        saved = _save_plots(result, Path(plot_dir))
    if getattr(args, "json", False):
        payload = result.to_dict()
        if saved:
            payload["plots"] = [str(p) for p in saved]
        print(json.dumps(payload, indent=2, allow_nan=False))
    else:
        print(result.summary(unicode=_can_encode("−·²")))
        for p in saved:
            print(f"saved {p}")
    return 0
