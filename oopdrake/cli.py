"""The ``oopdrake`` command: run | fit | doe | report | optimize.

User errors print one line on stderr and exit with code 2; a run that fails in the solver writes
its results folder with status "failed" and exits with code 1.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from oopdrake.errors import UserError


def _run_command(args: argparse.Namespace) -> int:
    """``oopdrake run SCENARIO.yaml``: simulate one scenario and write its results folder."""
    from oopdrake import replay
    from oopdrake.results import check_out_dir
    from oopdrake.runner import run_to_folder
    from oopdrake.scenario import load_scenario

    scenario = load_scenario(args.scenario, args.set or [])  # user errors before any server
    out = Path(args.out) if args.out else Path("results") / Path(args.scenario).stem
    check_out_dir(out)
    if args.record and Path(args.record).is_dir():
        raise UserError(f"--record {args.record}: is a folder, expected an .html file")
    meshcat = None
    if args.meshcat or args.record:
        meshcat = replay.make_meshcat()
        if args.meshcat:
            print(f"Meshcat: {meshcat.web_url()}", flush=True)
        if args.record:
            replay.start_recording(meshcat)
    result, summary = run_to_folder(
        args.scenario, args.set or [], out, meshcat=meshcat, scenario=scenario,
        realtime_rate=args.realtime_rate if args.meshcat and not args.record else 0.0,
        publish_period_s=replay.FRAME_PERIOD_S if args.record else None,
        all_channels=args.all_channels, isomme=args.isomme)
    name = summary["scenario"]
    if args.record:
        replay.write_html(Path(args.record), replay.slowed_html(meshcat))
        print(f"replay: {args.record}")
    print(f"{name}: {result.status}" + (f" ({result.reason})" if result.reason else ""))
    for key in ("bag_peak_pressure_pa", "bag_time_to_full_s", "wall_time_s"):
        if key in result.metrics:
            print(f"  {key} = {result.metrics[key]:.6g}")
    print(f"results: {out}")
    if args.meshcat and sys.stdin.isatty():
        print("Serving Meshcat; press Ctrl-C to stop.", flush=True)
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
    return 0 if result.status == "ok" else 1


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand."""
    parser = argparse.ArgumentParser(prog="oopdrake", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="simulate one scenario")
    run.add_argument("scenario", help="scenario YAML file")
    run.add_argument("--set", action="append", metavar="KEY=VALUE",
                     help="override a scenario field (dotted name), repeatable")
    run.add_argument("--out", help="results folder (default results/<scenario name>)")
    run.add_argument("--meshcat", action="store_true", help="serve the run live on localhost")
    run.add_argument("--realtime-rate", type=float, default=0.02,
                     help="playback rate of the live view (default 0.02: 50× slow motion)")
    run.add_argument("--record", metavar="FILE.html", help="write an offline HTML replay")
    run.add_argument("--isomme", action="store_true",
                     help="also export the dummy channels as ISO-MME (isomme/)")
    run.add_argument("--all-channels", action="store_true",
                     help="also store every panel's travel, velocity and contact patch area in "
                     "channels.parquet")
    run.set_defaults(func=_run_command)
    from oopdrake.doe import commands as doe_commands
    from oopdrake.doe import fit_command

    fit = sub.add_parser("fit", help="fit regression equations to a run table")
    fit_command.configure_parser(fit)
    fit.set_defaults(func=fit_command.run)
    doe_commands.register(sub)  # doe, report, optimize
    schema = sub.add_parser("schema", help="print every scenario field, its default and range "
                                           "(Markdown)")
    schema.set_defaults(func=_schema_command)
    return parser


def _schema_command(args: argparse.Namespace) -> int:
    """Print the scenario schema (the table in docs/scenario.md)."""
    from oopdrake.scenario import schema_markdown

    print(schema_markdown(), end="")
    return 0


def _terminate_as_interrupt(signum: int, frame: object) -> None:
    """SIGTERM (a job scheduler's cancel, ``kill``) stops a command as Ctrl-C does: finished
    runs are kept, workers are stopped, a rerun resumes."""
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script."""
    import signal
    import threading

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _terminate_as_interrupt)
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # argparse prints its own one-line usage error
        return int(e.code or 0) if isinstance(e.code, int) else 2
    try:
        return int(args.func(args) or 0)
    except UserError as e:
        print(f"oopdrake: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("oopdrake: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
