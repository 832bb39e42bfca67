"""Batches of design runs (oopdrake.doe.batch, `oopdrake doe`): pool, resume, kill, failures, Dask.

Every batch here simulates the free deployment at a short duration (design ``overrides``), so a
run costs a fraction of a second; most of the time is worker start-up (Drake import).
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from itertools import pairwise
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from oopdrake.cli import main
from oopdrake.doe.batch import (
    LEAD_COLUMNS,
    STATUS_COLUMNS,
    execute_run,
    execution_order,
    expected_cost,
    expected_parameters,
    load_batch_design,
    plan_runs,
    run_batch,
)
from oopdrake.doe.report import write_report
from oopdrake.errors import UserError

ROOT = Path(__file__).resolve().parents[1]
DESIGN = ROOT / "scenarios" / "free_bag_doe.yaml"
FREE = ROOT / "scenarios" / "free_deployment.yaml"
LABELS = ["(1)", "a", "b", "ab", "c", "ac", "bc", "abc"]


def _no_wall(table: pd.DataFrame) -> pd.DataFrame:
    return table[[c for c in table.columns if not c.startswith("wall_")]]


def _read(out: Path) -> pd.DataFrame:
    return pd.read_csv(out / "runs.csv")


def _assert_same_runs(a: pd.DataFrame, b: pd.DataFrame) -> None:
    pd.testing.assert_frame_equal(_no_wall(a), _no_wall(b), check_exact=True)


def _summaries(out: Path) -> dict[str, int]:
    """label -> mtime (ns) of each finished run's summary.json (not of a run still being
    written: its temporary ``.<label>.*`` folder, which pathlib's glob also matches, holds
    summary.json just before it is renamed into place)."""
    return {p.parent.name: p.stat().st_mtime_ns
            for p in (out / "runs" / "free_deployment").glob("*/summary.json")
            if not p.parent.name.startswith(".")}


def _design_2x2(tmp: Path, a: tuple[str, float, float], b: tuple[str, float, float],
                duration: float = 0.01) -> Path:
    path = tmp / "design_2x2.yaml"
    path.write_text(
        "factors:\n"
        f"  A: {{field: {a[0]}, low: {a[1]}, high: {a[2]}}}\n"
        f"  B: {{field: {b[0]}, low: {b[1]}, high: {b[2]}}}\n"
        f"configurations: [{FREE}]\n"
        f'overrides: ["duration_s={duration}"]\n', encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def baseline(tmp_path_factory: pytest.TempPathFactory):
    """The free bag design run once, uninterrupted, on a 2-worker local pool."""
    out = tmp_path_factory.mktemp("baseline") / "batch"
    return run_batch(DESIGN, out, workers=2, progress=False)


# ----------------------------------------------------------------------------- design file


def test_design_file_with_overrides_loads() -> None:
    batch = load_batch_design(DESIGN)
    assert batch.overrides == ("duration_s=0.03",)
    assert [f.key for f in batch.design.factors] == ["A", "B", "C"]
    assert [(f.low, f.high) for f in batch.design.factors] == [(1.4, 9.0), (0.14, 0.5),
                                                                (0.0, 0.01)]
    assert batch.design.configurations == [FREE]  # found beside the design file
    assert batch.design.path == DESIGN


def test_bad_overrides_are_user_errors(tmp_path: Path) -> None:
    path = tmp_path / "d.yaml"
    path.write_text("factors: {A: {field: airbag.mass_flow_scale, low: 1, high: 2}}\n"
                    f"configurations: [{FREE}]\noverrides: duration_s=0.03\n", encoding="utf-8")
    with pytest.raises(UserError, match="overrides must be a list"):
        load_batch_design(path)
    path.write_text("factors: {A: {field: airbag.nonsense, low: 1, high: 2}}\n"
                    f"configurations: [{FREE}]\noverrides: [duration_s=0.03]\n",
                    encoding="utf-8")
    with pytest.raises(UserError, match=r"factors\.A\.field.*nonsense") as info:
        load_batch_design(path)
    assert str(info.value).startswith(f"{path}: ")  # the file itself, not a temporary copy


def test_runs_execute_longest_expected_first(tmp_path: Path) -> None:
    """The paper design: every SID-IIs run (24 collision geometries) before the children's
    (15 each), and within equal costs the design's randomised run order; nothing is lost."""
    specs = plan_runs(load_batch_design(ROOT / "scenarios" / "paper_doe.yaml"), tmp_path)
    expected = {s.index: expected_parameters(s) for s in specs}
    order = execution_order(specs, expected)
    assert sorted(s.index for s in order) == [s.index for s in specs]
    assert [s.config for s in order[:8]] == ["twg_3_3_3_6_sid2s"] * 8
    costs = [expected_cost(expected[s.index]) for s in order]
    steps = 0.2 / 5e-5  # the TWG scenarios: 0.2 s at 5e-5 s
    assert costs[0] == pytest.approx(steps * 25) and costs[-1] == pytest.approx(steps * 16)
    assert costs == sorted(costs, reverse=True)
    for (a, ca), (b, cb) in pairwise(zip(order, costs, strict=True)):
        if ca == cb:
            assert (a.run_order, a.index) < (b.run_order, b.index)
    free = plan_runs(load_batch_design(DESIGN), tmp_path)  # no dummy: cost = steps
    assert expected_cost(expected_parameters(free[0])) == pytest.approx(0.03 / 5e-5)
    assert expected_cost(None) == 0.0


# ----------------------------------------------------------------------------- local pool


def test_batch_two_workers_runs_every_point(baseline) -> None:
    out = baseline.out_dir
    table = _read(out)
    assert (baseline.reused, baseline.ran, baseline.failed) == (0, 8, 0)
    assert len(table) == 8
    assert table["label"].tolist() == LABELS
    assert table["std_order"].tolist() == list(range(1, 9))
    assert sorted(table["run_order"]) == list(range(1, 9))
    assert table["run_order"].tolist() != list(range(1, 9))  # seeded: randomised
    expected_run_order = load_batch_design(DESIGN).design.table()["run_order"].tolist()
    assert table["run_order"].tolist() == expected_run_order
    assert (table["config"] == "free_deployment").all()
    for key, low, high in (("A", 1.4, 9.0), ("B", 0.14, 0.5), ("C", 0.0, 0.01)):
        high_in = np.array([key.lower() in lab for lab in LABELS])
        np.testing.assert_array_equal(table[key], np.where(high_in, high, low))
    assert (table["status"] == "ok").all()
    assert table["reason"].isna().all()
    assert np.isfinite(table["bag_peak_pressure_pa"]).all()
    columns = list(table.columns)
    assert columns[:10] == [*LEAD_COLUMNS, "A", "B", "C", *STATUS_COLUMNS]
    assert columns[-1] == "wall_time_s"
    assert {"bag_time_to_full_s", "bag_mass_balance_rel_error"} <= set(columns)
    # the physics: a higher mass flow (A) gives a higher peak pressure at the same B, C
    peak = dict(zip(table["label"], table["bag_peak_pressure_pa"], strict=True))
    for low in ("(1)", "b", "c", "bc"):
        high = "a" if low == "(1)" else "a" + low
        assert peak[high] > peak[low] + 1000.0, (low, high)
    # one results folder per run, with this point's parameters and the design's overrides
    for row in table.itertuples():
        summary = json.loads((out / row.folder / "summary.json").read_text())
        assert summary["status"] == "ok"
        assert summary["parameters"]["duration_s"] == 0.03
        bag = summary["parameters"]["airbag"]
        assert (bag["mass_flow_scale"], bag["strap_length_m"], bag["fabric_permeability"]) == (
            row.A, row.B, row.C)
        assert summary["metrics"]["bag_peak_pressure_pa"] == row.bag_peak_pressure_pa
        assert (out / row.folder / "channels.parquet").is_file()
    assert (out / "runs.csv").read_text() == baseline.table.to_csv(index=False)
    meta = json.loads((out / "design.json").read_text())
    assert [f["key"] for f in meta["factors"]] == ["A", "B", "C"]


def test_resume_reruns_only_missing_partial_and_mismatched(baseline, tmp_path: Path) -> None:
    out = tmp_path / "batch"
    shutil.copytree(baseline.out_dir, out)
    runs = out / "runs" / "free_deployment"
    (runs / "b" / "summary.json").unlink()  # a folder without summary.json: partial
    text = (runs / "ac" / "summary.json").read_text()
    (runs / "ac" / "summary.json").write_text(text[: len(text) // 2])  # truncated JSON
    summary = json.loads((runs / "abc" / "summary.json").read_text())
    summary["parameters"]["airbag"]["mass_flow_scale"] = 5.0  # another design point
    (runs / "abc" / "summary.json").write_text(json.dumps(summary))
    (out / "runs.csv").unlink()
    before = _summaries(out)
    time.sleep(0.01)

    result = run_batch(DESIGN, out, workers=2, progress=False)

    assert (result.reused, result.ran, result.failed) == (5, 3, 0)
    after = _summaries(out)
    assert set(after) == set(LABELS)
    changed = {label for label in LABELS if after[label] != before.get(label)}
    assert changed == {"b", "ac", "abc"}
    _assert_same_runs(_read(out), _read(baseline.out_dir))
    # nothing left to do: a second resume reuses everything and changes nothing
    again = run_batch(DESIGN, out, workers=2, progress=False)
    assert (again.reused, again.ran) == (8, 0)
    assert _summaries(out) == after


def test_killed_batch_resumes_to_the_same_results(baseline, tmp_path: Path) -> None:
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "oopdrake.cli", "doe", str(DESIGN), "--out", str(out),
           "--workers", "2", "--no-report", "--quiet"]
    proc = subprocess.Popen(cmd, cwd=ROOT, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 300  # a guard against a hang, not a speed check
        while not _summaries(out) and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.02)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the CLI and its worker processes
        proc.wait(timeout=30)
    done_at_kill = _summaries(out)
    assert 1 <= len(done_at_kill) < 8, done_at_kill
    assert not (out / "runs.csv").exists()

    rerun = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert rerun.returncode == 0, rerun.stderr
    assert f"{len(done_at_kill)} reused" in rerun.stdout
    table = _read(out)
    assert table["label"].tolist() == LABELS  # every run exactly once
    assert (table["status"] == "ok").all()
    _assert_same_runs(table, _read(baseline.out_dir))
    runs = out / "runs" / "free_deployment"
    assert sorted(p.name for p in runs.iterdir()) == sorted(LABELS)  # no leftovers
    for label, mtime in done_at_kill.items():  # finished runs were reused, not redone
        assert _summaries(out)[label] == mtime


def _live_in_group(pgid: int) -> list[int]:
    """Processes of a process group that are still running (zombies excluded)."""
    live = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] not in ("Z", "X"):
            live.append(int(stat.parent.name))
    return live


def _doe_command(design: Path, out: Path) -> list[str]:
    return [sys.executable, "-m", "oopdrake.cli", "doe", str(design), "--out", str(out),
            "--workers", "2", "--no-report", "--quiet"]


def _start_batch(design: Path, out: Path) -> subprocess.Popen:
    """`oopdrake doe` in its own session, once its first run is on disk (its workers are then
    busy with the next ones)."""
    proc = subprocess.Popen(_doe_command(design, out), cwd=ROOT, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 300  # a guard against a hang, not a speed check
    while not _summaries(out) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.02)
    assert proc.poll() is None and _summaries(out), "the batch did not start"
    return proc


def _gone_within(pgid: int, seconds: float) -> list[int]:
    """Wait up to ``seconds`` for a process group to empty; what is left."""
    deadline = time.monotonic() + seconds
    while _live_in_group(pgid) and time.monotonic() < deadline:
        time.sleep(0.1)
    return _live_in_group(pgid)


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc (Linux)")
def test_sigterm_stops_the_batch_like_ctrl_c_and_the_rerun_resumes(tmp_path):
    """A job scheduler's cancel sends SIGTERM to the batch process alone: the batch stops as
    on Ctrl-C (exit 130, no runs.csv, finished runs kept), its workers with it, and a rerun
    reuses the finished runs and completes the others."""
    design = _design_2x2(tmp_path, ("airbag.mass_flow_scale", 1.4, 9.0),
                         ("airbag.strap_length_m", 0.14, 0.5), duration=0.02)
    out = tmp_path / "term"
    proc = _start_batch(design, out)
    proc.send_signal(signal.SIGTERM)
    try:
        assert proc.wait(timeout=60) == 130
        assert _gone_within(proc.pid, 10.0) == []
    finally:
        if _live_in_group(proc.pid):
            os.killpg(proc.pid, signal.SIGKILL)
    done = _summaries(out)
    assert 1 <= len(done) < 4 and not (out / "runs.csv").exists()
    rerun = subprocess.run(_doe_command(design, out), cwd=ROOT, capture_output=True,
                           text=True, timeout=600)
    assert rerun.returncode == 0, rerun.stderr
    assert f"{len(done)} reused" in rerun.stdout
    table = _read(out)
    assert table["label"].tolist() == ["(1)", "a", "b", "ab"]
    assert (table["status"] == "ok").all()
    for label, mtime in done.items():  # finished runs were reused, not redone
        assert _summaries(out)[label] == mtime


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc (Linux)")
def test_workers_stop_within_seconds_when_their_batch_is_killed(tmp_path):
    """kill -9 (or the OOM killer) on the batch process alone: its pool workers notice their
    parent is gone and exit within a couple of poll periods instead of running on as
    orphans (seen before: workers of a killed batch still running 12 minutes later)."""
    design = _design_2x2(tmp_path, ("airbag.mass_flow_scale", 1.4, 9.0),
                         ("airbag.strap_length_m", 0.14, 0.5), duration=0.02)
    proc = _start_batch(design, tmp_path / "killed_parent")
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    try:
        assert _gone_within(proc.pid, 10.0) == []
    finally:
        if _live_in_group(proc.pid):
            os.killpg(proc.pid, signal.SIGKILL)


def test_failed_run_is_recorded_and_the_batch_goes_on(tmp_path: Path, capsys) -> None:
    # all-low (0.005, 0.06) and all-high (0.1, 0.5) corners are valid; point a (0.1, 0.06)
    # has a folded depth beyond the straps, which only the run itself finds out
    design = _design_2x2(tmp_path, ("airbag.initial_depth_m", 0.005, 0.1),
                         ("airbag.strap_length_m", 0.06, 0.5))
    out = tmp_path / "batch"
    code = main(["doe", str(design), "--out", str(out), "--workers", "2", "--quiet"])
    assert code == 1
    printed = capsys.readouterr().out
    assert "4 runs: 3 ok, 1 failed" in printed and "report:" in printed
    table = _read(out)
    assert table["label"].tolist() == ["(1)", "a", "b", "ab"]
    status = dict(zip(table["label"], table["status"], strict=True))
    assert status == {"(1)": "ok", "a": "failed", "b": "ok", "ab": "ok"}
    failed = table.set_index("label").loc["a"]
    assert "initial_depth_m must be < airbag.strap_length_m" in failed["reason"]
    assert np.isnan(failed["bag_peak_pressure_pa"])
    ok = table[table["status"] == "ok"]
    assert np.isfinite(ok["bag_peak_pressure_pa"]).all()
    summary = json.loads((out / "runs" / "free_deployment" / "a" / "summary.json").read_text())
    assert summary["status"] == "failed" and "initial_depth_m" in summary["reason"]
    report = (out / "report.md").read_text()
    assert "1 failed run(s), excluded from every fit" in report
    assert "Not fitted: the 3 runs with a value cannot estimate the saturated model" in report


def crashing_task(task: dict) -> dict:
    """Worker function for the crash test: the process dies on design point 'a'."""
    if Path(task["out_dir"]).name == "a":
        os.kill(os.getpid(), signal.SIGKILL)
    return execute_run(task)


def test_worker_crash_fails_only_that_run(tmp_path: Path) -> None:
    design = _design_2x2(tmp_path, ("airbag.mass_flow_scale", 1.4, 9.0),
                         ("airbag.strap_length_m", 0.14, 0.5))
    out = tmp_path / "batch"
    result = run_batch(design, out, workers=2, task_fn=crashing_task, progress=False)
    status = dict(zip(result.table["label"], result.table["status"], strict=True))
    assert status == {"(1)": "ok", "a": "failed", "b": "ok", "ab": "ok"}
    reason = result.table.set_index("label").loc["a", "reason"]
    assert "worker process crashed" in reason
    summary = json.loads((out / "runs" / "free_deployment" / "a" / "summary.json").read_text())
    assert summary["status"] == "failed"
    # the crash is not reused as finished: a rerun (normal worker) completes the run
    again = run_batch(design, out, workers=2, progress=False)
    assert (again.reused, again.ran, again.failed) == (3, 1, 0)


def full_disk_task(task: dict) -> dict:
    """Worker function for the disk-full test: from the third design point on, writing a run
    folder fails as on a full disk (ENOSPC), inside the real execute_run."""
    if task["index"] >= 2:
        import errno

        import oopdrake.runner

        def no_space(*args, **kwargs):
            raise OSError(errno.ENOSPC, "No space left on device")

        oopdrake.runner.write_results = no_space
    return execute_run(task)


def test_full_disk_stops_the_batch_with_one_clear_line_and_keeps_finished_runs(tmp_path,
                                                                                capsys):
    design = _design_2x2(tmp_path, ("airbag.mass_flow_scale", 1.4, 9.0),
                         ("airbag.strap_length_m", 0.14, 0.5))
    out = tmp_path / "batch"
    with pytest.raises(UserError) as info:
        run_batch(design, out, workers=1, task_fn=full_disk_task, progress=False)
    message = str(info.value)
    assert str(out) in message and "disk is full" in message and "rerun" in message
    assert len(message.splitlines()) == 1
    kept = _summaries(out)
    assert set(kept) == {"(1)", "a"}  # the two runs before the disk filled, intact
    assert not (out / "runs.csv").exists()
    runs = out / "runs" / "free_deployment"
    assert sorted(p.name for p in runs.iterdir()) == ["(1)", "a"]  # nothing half-written
    # space freed: the same command resumes and completes
    again = run_batch(design, out, workers=2, progress=False)
    assert (again.reused, again.ran, again.failed) == (2, 2, 0)
    for label, mtime in kept.items():
        assert _summaries(out)[label] == mtime


def test_dask_local_cluster_gives_the_same_runs(baseline, tmp_path: Path) -> None:
    pytest.importorskip("distributed")
    out = tmp_path / "dask"
    result = run_batch(DESIGN, out, workers=2, local_cluster=True, progress=False)
    assert result.failed == 0
    _assert_same_runs(_read(out), _read(baseline.out_dir))


def test_report_of_a_batch(baseline, tmp_path: Path) -> None:
    out = tmp_path / "batch"
    shutil.copytree(baseline.out_dir, out)
    # bag_time_to_full_s is bookkeeping (not fitted by default): ask for it explicitly
    page = write_report(out, responses=["bag_peak_pressure_pa", "bag_time_to_full_s"])
    html = page.read_text()
    md = (out / "report.md").read_text()
    equations = pd.read_csv(out / "equations.csv")
    fitted = set(equations["response"])
    assert "bag_peak_pressure_pa" in fitted and "bag_time_to_full_s" not in fitted
    assert "Not fitted: the 4 runs with a value" in md  # A low never fills the bag in 30 ms
    assert not any(r.startswith(("wall_", "iarv_pct_")) or "balance" in r for r in fitted)
    assert (equations.groupby("response").size() == 8).all()
    peak = equations[equations["response"] == "bag_peak_pressure_pa"].set_index("term")
    assert peak.loc["A", "coded"] > 0  # more gas, more pressure
    links = [part.split(")")[0] for part in md.split("](")[1:]]
    embedded = [k for k in links if any(kind in k for kind in ("half_normal", "contour_",
                                                               "sobol", "cube"))]
    assert html.count("data:image/png;base64,") == len(embedded) > 0  # the rest are linked
    for link in links:
        assert (out / link).is_file() and f'href="{link}"' in html
