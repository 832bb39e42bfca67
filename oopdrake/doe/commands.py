"""The ``doe`` and ``report`` subcommands (argument parsing and printing only).

``oopdrake doe DESIGN.yaml --out DIR [--workers N] [--scheduler ADDRESS | --local-cluster]``
runs (or resumes) a batch (:mod:`oopdrake.doe.batch`) and then writes the report;
``oopdrake report DIR [--response COLUMN ...]`` writes the report of a batch folder
(:mod:`oopdrake.doe.report`); ``oopdrake optimize DESIGN.yaml --out DIR`` runs (or resumes) the
batch, finds the design point that best meets the file's goals on the fitted surfaces
(:mod:`oopdrake.doe.optimize`), simulates it in every configuration and writes
``DIR/optimum.json``. Heavy modules are imported when a command runs, not here.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

__all__ = [
    "configure_doe_parser",
    "configure_optimize_parser",
    "configure_report_parser",
    "register",
    "run_doe",
    "confirm",
    "run_optimize",
    "run_report",
]


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{value} must be >= 1")
    return value


def configure_doe_parser(parser: argparse.ArgumentParser) -> None:
    """Add the ``doe`` arguments to ``parser``."""
    parser.description = (
        "Run every configuration x design point of a design file, one results folder per run "
        "(DIR/runs/<config>/<label>/), then DIR/runs.csv and the report. Rerunning the same "
        "command resumes: finished runs are reused, missing, partial or failed ones run again."
    )
    parser.add_argument("design", type=Path, metavar="DESIGN.yaml", help="design file")
    parser.add_argument("--out", type=Path, default=None, metavar="DIR",
                        help="batch folder (default results/<design name>)")
    parser.add_argument("--workers", type=_positive_int, default=None, metavar="N",
                        help="parallel worker processes (default: the number of CPUs)")
    backend = parser.add_mutually_exclusive_group()
    backend.add_argument("--scheduler", metavar="ADDRESS", default=None,
                         help="run on this Dask distributed scheduler (e.g. tcp://host:8786); "
                              "its workers need oopdrake and the same file system")
    backend.add_argument("--local-cluster", action="store_true",
                         help="run on a local Dask cluster of N single-threaded processes")
    parser.add_argument("--no-report", action="store_true",
                        help="only run the batch and write runs.csv")
    parser.add_argument("--response", action="append", default=None, metavar="COLUMN",
                        help="report only this response (repeatable; default: every metric "
                             "except wall_*, balance errors and iarv_pct_*)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def run_doe(args: argparse.Namespace) -> int:
    """Execute ``oopdrake doe``; 0 if every run is ok, 1 if some failed (errors: UserError)."""
    from oopdrake.doe.batch import run_batch

    out = args.out if args.out is not None else Path("results") / Path(args.design).stem
    result = run_batch(args.design, out, workers=args.workers, scheduler=args.scheduler,
                       local_cluster=args.local_cluster, progress=not args.quiet)
    n = len(result.table)
    print(f"{n} runs: {n - result.failed} ok, {result.failed} failed "
          f"({result.reused} reused, {result.ran} run now)")
    for line in result.failures:
        print(f"  failed {line}")
    print(f"runs: {result.runs_csv}")
    if not args.no_report:
        from oopdrake.doe.report import write_report

        print(f"report: {write_report(out, args.response)}")
    return 0 if result.failed == 0 else 1


def configure_report_parser(parser: argparse.ArgumentParser) -> None:
    """Add the ``report`` arguments to ``parser``."""
    parser.description = (
        "Write DIR/report.html (self-contained), DIR/report.md with DIR/figures/, and "
        "DIR/equations.csv from the runs.csv of a batch folder."
    )
    parser.add_argument("dir", type=Path, metavar="DIR", help="batch folder (oopdrake doe --out)")
    parser.add_argument("--response", action="append", default=None, metavar="COLUMN",
                        help="response column to fit (repeatable; default: every metric except "
                             "wall_*, balance errors and iarv_pct_*)")


def run_report(args: argparse.Namespace) -> int:
    """Execute ``oopdrake report``; prints the report path."""
    from oopdrake.doe.report import write_report

    print(f"report: {write_report(args.dir, args.response)}")
    return 0


def configure_optimize_parser(parser: argparse.ArgumentParser) -> None:
    """Add the ``optimize`` arguments to ``parser``."""
    parser.description = (
        "Run or resume the batch of a design file, maximise the Derringer-Suich desirability "
        "of its goals on the fitted response surfaces, simulate the optimum in every "
        "configuration (confirmation runs) and write DIR/optimum.json: predicted, interval "
        "and simulated responses per configuration."
    )
    parser.add_argument("design", type=Path, metavar="DESIGN.yaml",
                        help="design file with a 'goals:' list")
    parser.add_argument("--out", type=Path, default=None, metavar="DIR",
                        help="batch folder (default results/<design name>)")
    parser.add_argument("--workers", type=_positive_int, default=None, metavar="N",
                        help="parallel worker processes (default: the number of CPUs)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def run_optimize(args: argparse.Namespace) -> int:
    """Execute ``oopdrake optimize``; 0 if the batch and the confirmation runs are ok."""
    import json
    import os

    from oopdrake.atomic import write_text_atomic
    from oopdrake.doe.batch import load_batch_design, run_batch
    from oopdrake.doe.optimize import inside_interval, optimize
    from oopdrake.doe.report import read_batch
    from oopdrake.errors import UserError

    batch = load_batch_design(args.design)
    if not batch.design.goals:
        raise UserError(f"{args.design}: no goals; add e.g. 'goals: [{{response: "
                        "max_iarv_pct, goal: minimize}]' to the design file")
    out = args.out if args.out is not None else Path("results") / Path(args.design).stem
    result = run_batch(args.design, out, workers=args.workers, progress=not args.quiet)
    print(f"{len(result.table)} runs: {result.failed} failed ({result.reused} reused, "
          f"{result.ran} run now)")
    runs, factors, _ = read_batch(out)
    try:
        best = optimize(runs, factors, batch.design.goals, batch.design.design)
    except UserError as exc:
        raise UserError(f"{args.design}: {exc} (the runs are kept in {out})") from None
    simulated = confirm(batch, best.levels, out, args.workers or os.cpu_count() or 1)
    responses = list(dict.fromkeys(g.response for g in batch.design.goals))
    configurations = {}
    outside = []
    for config, predicted in best.predicted.items():
        sim = simulated.get(config, {})
        configurations[config] = {"predicted": predicted, "interval": best.interval[config],
                                  "simulated": sim}
        for response in responses:
            band, value = best.interval[config].get(response), sim.get(response)
            if inside_interval(band, value) is False:
                outside.append(f"{config}/{response}: simulated {value:.4g} outside the "
                               f"prediction interval {band[0]:.4g} … {band[1]:.4g}")
    payload = {"factors": best.levels, "objective": best.objective,
               "goals": [g.to_dict() for g in batch.design.goals],
               "desirabilities": best.desirabilities, "configurations": configurations,
               "outside_prediction_interval": outside}
    path = write_text_atomic(out / "optimum.json", json.dumps(payload, indent=2,
                                                               allow_nan=False))
    levels = ", ".join(f"{k} = {v:.4g}" for k, v in best.levels.items())
    print(f"optimum: {levels} (desirability {best.objective:.3f})")
    for config, entry in configurations.items():
        for response, predicted in entry["predicted"].items():
            band = entry["interval"].get(response)
            text = "n/a" if band is None else f"{band[0]:.4g} … {band[1]:.4g}"
            print(f"  {config} {response}: predicted {predicted:.4g} "
                  f"[{text}], simulated {entry['simulated'].get(response, float('nan')):.4g}")
    for line in outside:
        print(f"  flagged {line}")
    print(f"optimum: {path}")
    return 0 if result.failed == 0 and len(simulated) == len(configurations) else 1


def confirm(batch: Any, levels: dict[str, float], out: Path, workers: int
            ) -> dict[str, dict[str, float]]:
    """Simulate the design point ``levels`` in every configuration (``DIR/optimum/<config>/``,
    reused when already there with these parameters); ``{config: metrics}`` of the ok runs."""
    from oopdrake.doe.backends import run_local
    from oopdrake.doe.batch import config_names, expected_parameters, point_spec, reusable_summary
    from oopdrake.results import read_summary

    design = batch.design
    specs = [point_spec(batch, i, config, name, "optimum", levels,
                        out.resolve() / "optimum" / name)
             for i, (config, name) in enumerate(zip(design.configurations,
                                                    config_names(design), strict=True))]
    todo = [s for s in specs if reusable_summary(s, expected_parameters(s)) is None]
    if todo:
        run_local([s.task() for s in todo], min(workers, len(todo)), lambda task, outcome: None)
    simulated = {}
    for spec in specs:
        summary = read_summary(spec.folder)
        if summary is not None and summary["status"] == "ok":
            simulated[spec.config] = {k: v for k, v in summary["metrics"].items()
                                      if isinstance(v, int | float)}
    return simulated


def register(sub: Any) -> None:
    """Add the ``doe`` and ``report`` subcommands to an argparse sub-parsers object."""
    doe = sub.add_parser("doe", help="run a design of experiments batch and its report")
    configure_doe_parser(doe)
    doe.set_defaults(func=run_doe)
    report = sub.add_parser("report", help="DoE report of a batch folder")
    configure_report_parser(report)
    report.set_defaults(func=run_report)
    optimize = sub.add_parser("optimize", help="optimise the bag on the fitted surfaces and "
                                               "confirm by simulation")
    configure_optimize_parser(optimize)
    optimize.set_defaults(func=run_optimize)
