"""Batches of design runs: configurations × design points, one results folder per run.

``run_batch(design_path, out_dir)`` is the engine of ``oopdrake doe``:

* the design file is read with :func:`oopdrake.doe.design.load_design` (factor fields checked
  by :func:`oopdrake.scenario.check_field`), plus one batch-only key, ``overrides``: a list of
  ``dotted.key=value`` scenario overrides applied to every run before the factor levels (e.g.
  ``overrides: ["duration_s=0.03"]`` for a short, fast batch);
* every configuration scenario is loaded at the all-low and all-high corners (and the centre if
  the design has centre points) before anything runs; mistakes are :class:`UserError`\\ s and
  nothing is written;
* run ``config × point`` goes to ``DIR/runs/<config stem>/<label>/`` through
  :func:`oopdrake.runner.run_to_folder` in a worker process (pydrake objects do not pickle; each
  worker builds its own diagram and imports the simulator lazily, inside :func:`execute_run`);
* runs execute longest expected first (:func:`execution_order`; the recorded ``run_order``
  stays the design's);
* backends (:mod:`oopdrake.doe.backends`): a local ``ProcessPoolExecutor`` (spawn start
  method, Drake-thread safe), or a Dask ``distributed`` cluster (``scheduler`` address, or
  ``local_cluster=True``). The task function is the same; paths are absolute, so remote workers
  need the same (shared) file system.

Resume and crash safety
    ``run_to_folder`` writes a run folder atomically (summary.json last). Before a run is
    submitted, its folder is checked: a ``summary.json`` that parses, says ``status: ok`` and
    whose ``parameters`` equal the parameters of this design point (factor values within
    1e-12 relative, every other scenario field exactly) is reused; a missing, partial or
    mismatched one is run again, and so is a failed one. A run that raises, fails in the solver
    or whose worker process dies is recorded as failed (a ``summary.json`` with
    ``status: failed`` and the reason is written into its folder) and the batch goes on. With
    the local pool, the runs in flight when a worker dies are retried one at a time; a run that
    kills a worker while running alone is the culprit and is recorded as failed. ``DIR/runs.csv``
    is rebuilt from the run folders at the end, in configuration then standard order, and
    written atomically: a resumed batch gives the same table as an uninterrupted one (apart
    from the ``wall_`` timing columns). A lock file (``DIR/.doe.lock``) stops two batches
    writing into the same folder at once.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import json
import math
import os
import shutil
import sys
import tempfile
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd
import yaml

from oopdrake.atomic import write_text_atomic
from oopdrake.doe.backends import (
    TaskFn,
    _disk_full,
    dask_client,
    execute_run,
    run_dask,
    run_local,
)
from oopdrake.doe.design import Design, Factor, load_design
from oopdrake.errors import UserError
from oopdrake.results import read_summary
from oopdrake.yamltext import load as load_yaml
from oopdrake.yamltext import number_text

__all__ = [
    "BatchDesign",
    "BatchResult",
    "RunSpec",
    "execute_run",
    "load_batch_design",
    "plan_runs",
    "point_spec",
    "reusable_summary",
    "run_batch",
    "runs_table",
    "validate_configurations",
]

#: Columns of runs.csv before the factor columns, and between factors and metrics.
LEAD_COLUMNS = ("config", "label", "std_order", "run_order")
STATUS_COLUMNS = ("status", "reason", "folder")
#: Timing columns (not reproducible between batches) start with this prefix.
WALL_PREFIX = "wall_"
RUNS_CSV = "runs.csv"
DESIGN_JSON = "design.json"
RUNS_DIR = "runs"
LOCK_FILE = ".doe.lock"

# ----------------------------------------------------------------------------- design loading


@dataclass(frozen=True)
class BatchDesign:
    """A design file: the :class:`Design` plus the batch-wide scenario ``overrides``."""

    design: Design
    overrides: tuple[str, ...] = ()


def _check_overrides(path: Path, value: Any) -> tuple[str, ...]:
    if value is None:
        return ()
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise UserError(
            f"{path}: overrides must be a list of 'dotted.key=value' strings, e.g. "
            '["duration_s=0.03"]'
        )
    for entry in value:
        if "=" not in entry or not entry.split("=", 1)[0].strip():
            raise UserError(f"{path}: overrides: {entry!r} is not 'dotted.key=value'")
    return tuple(v.strip() for v in value)


def load_batch_design(path: str | Path) -> BatchDesign:
    """Read a design file for a batch: ``load_design`` plus the optional ``overrides`` list.

    ``load_design`` knows no ``overrides`` key, so when the file has one it is taken out and the
    rest is loaded from a temporary copy (relative configuration paths are resolved against the
    original file first; error messages name the original file).
    """
    from oopdrake.scenario import check_field

    path = Path(path)
    try:
        raw = load_yaml(path.read_text(encoding="utf-8"), str(path))
    except (OSError, UnicodeDecodeError, UserError):
        raw = None  # load_design reports the problem in its own words
    if not isinstance(raw, dict) or "overrides" not in raw:
        return BatchDesign(load_design(path, validate_field=check_field))
    overrides = _check_overrides(path, raw.pop("overrides"))
    configs = raw.get("configurations")
    if isinstance(configs, list):
        resolved = []
        for entry in configs:
            if isinstance(entry, str) and entry.strip():
                candidate = Path(entry.strip()).expanduser()
                beside = path.resolve().parent / candidate
                if not candidate.is_absolute() and not (Path.cwd() / candidate).is_file() \
                        and beside.is_file():
                    entry = str(beside)
            resolved.append(entry)
        raw["configurations"] = resolved
    with tempfile.TemporaryDirectory(prefix="oopdrake-design-") as tmp:
        copy = Path(tmp) / path.name
        copy.write_text(yaml.safe_dump(raw, sort_keys=False), encoding="utf-8")
        try:
            design = load_design(copy, validate_field=check_field)
        except UserError as exc:
            text = str(exc).replace(str(copy), str(path))
            text = text.replace(str(Path(tmp).resolve()), str(path.resolve().parent))
            raise UserError(text.replace(tmp, str(path.parent))) from None
    return BatchDesign(dataclasses.replace(design, path=path), overrides)


# ----------------------------------------------------------------------------- planning


def _level(factor: Factor, coded: float) -> float:
    """Actual level of a coded value: exactly ``low`` / ``high`` (no rounding), else between."""
    if coded == -1.0:
        return factor.low
    if coded == 1.0:
        return factor.high
    return float(factor.to_actual(coded))


@dataclass(frozen=True)
class RunSpec:
    """One run of a batch: configuration, design point and results folder."""

    index: int
    config: str
    scenario: Path
    label: str
    std_order: int
    run_order: int
    levels: dict[str, float]
    fields: dict[str, str]
    overrides: tuple[str, ...]
    folder: Path

    def task(self) -> dict[str, Any]:
        """The picklable task dict a worker gets (plain strings and lists only)."""
        return {
            "index": self.index,
            "scenario": str(self.scenario),
            "overrides": list(self.overrides),
            "out_dir": str(self.folder),
            "name": self.config,
        }


def _config_names(configurations: Sequence[Path], design_path: Path) -> list[str]:
    names = [Path(c).stem for c in configurations]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise UserError(
            f"{design_path}: configurations {', '.join(dup)}: two scenario files with the same "
            "name; run folders are named by the file name, rename one"
        )
    return names


def plan_runs(batch: BatchDesign, out_dir: str | Path) -> list[RunSpec]:
    """Every run of the batch in row order: configuration order, then standard order."""
    design = batch.design
    if not design.configurations:
        raise UserError(
            f"{design.path}: no configurations; add 'configurations: [scenario.yaml, ...]' "
            "to the design file"
        )
    out = Path(out_dir).resolve()
    names = config_names(design)
    table = design.table()
    labels = list(table["label"])
    counter = 0
    for i, lab in enumerate(labels):  # centre points: center_1, center_2, ...
        if lab == "center":
            counter += 1
            labels[i] = f"center_{counter}"
    specs: list[RunSpec] = []
    for config, name in zip(design.configurations, names, strict=True):
        for row, label in zip(table.itertuples(index=False), labels, strict=True):
            levels = {f.key: _level(f, float(getattr(row, f"{f.key}_coded")))
                      for f in design.factors}
            specs.append(point_spec(batch, len(specs), config, name, label, levels,
                                    out / RUNS_DIR / name / label,
                                    int(row.std_order), int(row.run_order)))
    return specs


def point_spec(batch: BatchDesign, index: int, config: Path, name: str, label: str,
               levels: dict[str, float], folder: Path, std_order: int = 0,
               run_order: int = 0) -> RunSpec:
    """The run of one design point (actual factor ``levels``) in one configuration: the
    batch's overrides, then each factor's field set to its level."""
    design = batch.design
    assignments = tuple(f"{f.field}={number_text(levels[f.key])}" for f in design.factors)
    return RunSpec(index=index, config=name, scenario=Path(config).resolve(), label=label,
                   std_order=std_order, run_order=run_order, levels=dict(levels),
                   fields={f.key: f.field for f in design.factors},
                   overrides=tuple(batch.overrides) + assignments, folder=folder)


def config_names(design: Design) -> list[str]:
    """The run-folder name of each configuration of a design (its file's stem)."""
    return _config_names(design.configurations, design.path)


def validate_configurations(batch: BatchDesign) -> None:
    """Load each configuration at the all-low and all-high corners (and centre); UserError."""
    from oopdrake.scenario import load_scenario

    design = batch.design
    corners = {"low": [f.low for f in design.factors], "high": [f.high for f in design.factors]}
    if design.center_points:
        corners["centre"] = [f.center for f in design.factors]
    for config in design.configurations:
        for corner, values in corners.items():
            sets = [f"{f.field}={number_text(v)}" for f, v in zip(design.factors, values,
                                                                    strict=True)]
            try:
                load_scenario(config, [*batch.overrides, *sets])
            except UserError as exc:
                raise UserError(f"{design.path}: at the {corner} corner ({', '.join(sets)}): "
                                f"{exc}") from None


@functools.cache
def _collision_geometries(dummy: str) -> int:
    """Number of collision geometries in a dummy's SDF file."""
    from oopdrake.occupant import dummies

    return dummies.get(dummy).sdf_path.read_text(encoding="utf-8").count("<collision")


def expected_cost(parameters: dict[str, Any] | None) -> float:
    """A rough relative cost of a run from its expected parameters, for scheduling only: plant
    steps × (1 + the dummy's collision geometries), since contact dominates a step (the SAP
    solve and the contact problem are ~80 % of a TWG run). 0 for an invalid design point."""
    if parameters is None:
        return 0.0
    steps = parameters["duration_s"] / parameters["plant"]["time_step"]
    dummy = parameters.get("dummy") or ""
    return steps * (1 + _collision_geometries(dummy)) if dummy else steps


def execution_order(todo: Sequence[RunSpec],
                    expected: dict[int, dict[str, Any] | None]) -> list[RunSpec]:
    """The runs to execute, longest expected first (then in the design's run order).

    With a few long runs in a small batch, a pool that meets the longest run last idles all
    but one worker until it ends; longest-first keeps the tail short. The order changes no
    result: every run is independent and deterministic. ``run_order`` in runs.csv stays the
    design's (randomised) order, the one a physical test series would follow.
    """
    return sorted(todo, key=lambda s: (-expected_cost(expected[s.index]), s.run_order, s.index))


def expected_parameters(spec: RunSpec) -> dict[str, Any] | None:
    """The ``parameters`` a finished run of ``spec`` has in summary.json (None if invalid)."""
    from oopdrake.scenario import load_scenario, scenario_parameters

    try:
        scenario = load_scenario(spec.scenario, spec.overrides)
    except UserError:
        return None
    return json.loads(json.dumps(scenario_parameters(scenario)))


# ----------------------------------------------------------------------------- summaries


def _get_dotted(mapping: Any, dotted: str) -> Any:
    for part in dotted.split("."):
        if not isinstance(mapping, dict) or part not in mapping:
            return None
        mapping = mapping[part]
    return mapping


def parameters_match(spec: RunSpec, summary: dict[str, Any],
                     expected: dict[str, Any] | None) -> bool:
    """True if the summary's parameters are this design point's (factors and other fields)."""
    params = summary.get("parameters", {})
    for key, field_path in spec.fields.items():
        value = _get_dotted(params, field_path)
        if isinstance(value, bool) or not isinstance(value, int | float):
            return False
        if not math.isclose(float(value), spec.levels[key], rel_tol=1e-12, abs_tol=1e-15):
            return False
    return expected is None or params == expected


def reusable_summary(spec: RunSpec, expected: dict[str, Any] | None) -> dict[str, Any] | None:
    """The run's summary if its folder holds a finished ``ok`` run of this design point."""
    summary = read_summary(spec.folder)
    if summary is None or summary["status"] != "ok" or expected is None:
        return None
    return summary if parameters_match(spec, summary, expected) else None


# ----------------------------------------------------------------------------- tables


def runs_table(batch: BatchDesign, specs: Sequence[RunSpec],
               rows: dict[int, dict[str, Any]]) -> pd.DataFrame:
    """runs.csv as a DataFrame: lead, factor, status and metric columns, wall_ columns last."""
    keys = [f.key for f in batch.design.factors]
    metric_names: list[str] = []
    for spec in specs:
        for name in rows[spec.index].get("metrics", {}):
            if name not in metric_names:
                metric_names.append(name)
    metric_names = [m for m in metric_names if not m.startswith(WALL_PREFIX)] + [
        m for m in metric_names if m.startswith(WALL_PREFIX)]
    records = []
    for spec in specs:
        row = rows[spec.index]
        out_root = spec.folder.parent.parent.parent
        record: dict[str, Any] = {
            "config": spec.config, "label": spec.label, "std_order": spec.std_order,
            "run_order": spec.run_order,
        }
        record.update({k: spec.levels[k] for k in keys})
        record["status"] = row["status"]
        record["reason"] = row.get("reason", "")
        record["folder"] = spec.folder.relative_to(out_root).as_posix()
        metrics = row.get("metrics", {})
        for name in metric_names:
            value = metrics.get(name)
            record[name] = math.nan if value is None else value
        records.append(record)
    columns = [*LEAD_COLUMNS, *keys, *STATUS_COLUMNS, *metric_names]
    return pd.DataFrame.from_records(records, columns=columns)


def write_runs_csv(table: pd.DataFrame, path: str | Path) -> Path:
    """Write runs.csv atomically (temporary file beside it, then rename)."""
    path = Path(path)
    write_text_atomic(path, table.to_csv(index=False))
    return path


def design_record(batch: BatchDesign, specs: Sequence[RunSpec]) -> dict[str, Any]:
    """The design as JSON (``DIR/design.json``; the report reads factors and levels from it)."""
    design = batch.design
    seen: dict[str, str] = {}
    for spec in specs:
        seen.setdefault(spec.config, str(spec.scenario))
    return {
        "design_file": str(design.path),
        "design": design.design,
        "center_points": design.center_points,
        "points": design.points,
        "seed": design.seed,
        "overrides": list(batch.overrides),
        "factors": [dataclasses.asdict(f) for f in design.factors],
        "configurations": [{"name": k, "scenario": v} for k, v in seen.items()],
    }


# ----------------------------------------------------------------------------- the batch


@dataclass
class BatchResult:
    """What a batch did: the run table and counts."""

    out_dir: Path
    runs_csv: Path
    table: pd.DataFrame
    reused: int = 0
    ran: int = 0
    failed: int = 0
    failures: list[str] = field(default_factory=list)


@contextlib.contextmanager
def _lock(out_dir: Path) -> Iterator[None]:
    """Exclusive lock on ``DIR/.doe.lock`` (released by the OS if the process dies)."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX: no locking
        yield
        return
    with open(out_dir / LOCK_FILE, "a+", encoding="utf-8") as fh:
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise UserError(f"--out {out_dir}: another batch is running in this folder") \
                from None
        try:
            yield
        finally:
            fcntl.flock(fh.fileno(), fcntl.LOCK_UN)


def _clean_partial(specs: Sequence[RunSpec]) -> None:
    """Remove the hidden temporary folders killed runs leave beside their run folders."""
    for spec in specs:
        parent = spec.folder.parent
        if not parent.is_dir():
            continue
        for tmp in parent.glob(f".{spec.label}.*"):
            if tmp.is_dir():
                shutil.rmtree(tmp, ignore_errors=True)


def _check_out(out_dir: Path) -> None:
    if out_dir.exists() and not out_dir.is_dir():
        raise UserError(f"--out {out_dir}: exists and is not a folder")


def run_batch(design_path: str | Path, out_dir: str | Path, workers: int | None = None,
              scheduler: str | None = None, local_cluster: bool = False,
              task_fn: TaskFn = execute_run, progress: bool = True) -> BatchResult:
    """Run (or resume) every run of a design file into ``out_dir``; writes ``runs.csv``.

    ``workers`` defaults to ``os.cpu_count()``. ``scheduler`` (a Dask scheduler address) or
    ``local_cluster`` select the Dask backend; otherwise a local process pool is used.
    ``task_fn`` is the worker function (module-level, picklable; default :func:`execute_run`).
    """
    if scheduler and local_cluster:
        raise UserError("--scheduler and --local-cluster are alternatives; give one")
    if workers is None:
        workers = os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise UserError(f"--workers {workers!r}: must be an integer >= 1")
    out = Path(out_dir)
    _check_out(out)
    batch = load_batch_design(design_path)
    specs = plan_runs(batch, out)
    validate_configurations(batch)
    expected = {s.index: expected_parameters(s) for s in specs}

    with contextlib.ExitStack() as stack:
        remote = stack.enter_context(dask_client(scheduler, False, workers)) if scheduler \
            else None  # connect before anything is written
        out.mkdir(parents=True, exist_ok=True)
        stack.enter_context(_lock(out))
        return _run_locked(batch, specs, expected, out, workers, remote, local_cluster,
                           task_fn, progress, Path(design_path).stem)


def _run_locked(batch: BatchDesign, specs: Sequence[RunSpec],
                expected: dict[int, dict[str, Any] | None], out: Path, workers: int,
                remote: Any, local_cluster: bool, task_fn: TaskFn, progress: bool,
                name: str) -> BatchResult:
    """The batch proper, with ``out`` locked: reuse, run, collect, write runs.csv."""
    _write_or_explain(out / DESIGN_JSON,
                      lambda path: write_text_atomic(
                          path, json.dumps(design_record(batch, specs), indent=2) + "\n"))
    _clean_partial(specs)
    rows: dict[int, dict[str, Any]] = {}
    todo: list[RunSpec] = []
    for spec in specs:
        summary = reusable_summary(spec, expected[spec.index])
        if summary is not None:
            rows[spec.index] = {"status": "ok", "reason": "", "metrics": summary["metrics"]}
        else:
            todo.append(spec)
    reused = len(rows)
    todo = execution_order(todo, expected)
    by_index = {s.index: s for s in specs}
    outcomes: dict[int, dict[str, Any]] = {}

    from tqdm import tqdm

    bar = tqdm(total=len(specs), initial=reused, unit="run", disable=not progress,
               desc=f"doe {name}", file=sys.stderr, dynamic_ncols=True)
    failed = 0

    def on_done(task: dict[str, Any], outcome: dict[str, Any]) -> None:
        nonlocal failed
        if outcome.get("disk_full"):
            kept = len(_finished_runs(specs))
            raise UserError(f"{out}: the disk is full (writing {task['out_dir']}: "
                            f"{outcome.get('reason', '')}); {kept} finished run(s) are kept: "
                            "free some space and rerun the same command to resume")
        outcomes[task["index"]] = outcome
        if outcome.get("status") != "ok":
            failed += 1
        bar.update(1)
        bar.set_postfix(failed=failed, reused=reused, refresh=False)

    def is_done(task: dict[str, Any]) -> bool:
        spec = by_index[task["index"]]
        return reusable_summary(spec, expected[spec.index]) is not None

    bar.set_postfix(failed=0, reused=reused, refresh=False)
    tasks = [s.task() for s in todo]
    try:
        if not tasks:
            pass
        elif remote is not None:
            run_dask(tasks, remote, on_done, task_fn)
        elif local_cluster:
            with dask_client(None, True, min(workers, len(tasks))) as client:
                run_dask(tasks, client, on_done, task_fn)
        else:
            run_local(tasks, min(workers, len(tasks)), on_done, task_fn, is_done)
    finally:
        bar.close()

    for spec in todo:
        rows[spec.index] = _row_after_run(spec, outcomes.get(spec.index), expected)
    _clean_partial(specs)
    table = runs_table(batch, specs, rows)
    path = _write_or_explain(out / RUNS_CSV, lambda path: write_runs_csv(table, path))
    bad = table[table["status"] != "ok"]
    failures = [f"{r.config}/{r.label}: {r.reason}" for r in bad.itertuples()]
    return BatchResult(out, path, table, reused=reused, ran=len(todo), failed=len(bad),
                       failures=failures)


def _finished_runs(specs: Sequence[RunSpec]) -> list[RunSpec]:
    """The runs whose results folder holds a finished, ok summary."""
    return [s for s in specs if (read_summary(s.folder) or {}).get("status") == "ok"]


def _write_or_explain(path: Path, write: Callable[[Path], Any]) -> Any:
    """``write(path)``; a full disk becomes a one-line UserError naming the file."""
    try:
        return write(path)
    except OSError as exc:
        if not _disk_full(exc):
            raise
        raise UserError(f"{path}: cannot be written, the disk is full ({exc.strerror}); the "
                        "finished runs are kept: free some space and rerun the same command"
                        ) from None


def _row_after_run(spec: RunSpec, outcome: dict[str, Any] | None,
                   expected: dict[int, dict[str, Any] | None]) -> dict[str, Any]:
    """Status, reason and metrics of a run executed in this batch, from its folder."""
    if outcome is None:
        return {"status": "failed", "reason": "the run did not complete", "metrics": {}}
    summary = read_summary(spec.folder)
    status = outcome.get("status", "failed")
    reason = outcome.get("reason", "") or ""
    if summary is not None and summary["status"] == status and summary["parameters"] and \
            parameters_match(spec, summary, expected[spec.index]):
        return {"status": status, "reason": summary.get("reason", reason) or "",
                "metrics": summary["metrics"]}
    if status == "ok":
        return {"status": "failed", "reason": "the run reported ok but its summary.json is "
                "missing or does not match the design point", "metrics": {}}
    return {"status": "failed", "reason": reason or "failed", "metrics": {}}
