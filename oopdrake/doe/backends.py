"""Where a batch's runs execute: the worker task and the local or Dask backends, no Drake here.

:func:`execute_run` is the task a worker gets (one run into its folder; Drake is imported
there, in the worker process). :func:`run_local` runs tasks on a spawn-context process pool
whose workers exit when their batch process is gone, retrying the runs in flight when a worker
dies; :func:`run_dask` runs them on a Dask ``distributed`` cluster (:func:`dask_client`).
"""

from __future__ import annotations

import contextlib
import errno
import os
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any

from oopdrake.errors import UserError

__all__ = ["TaskFn", "dask_client", "execute_run", "run_dask", "run_local", "write_failure"]

TaskFn = Callable[[dict[str, Any]], dict[str, Any]]


def write_failure(out_dir: str | Path, name: str, reason: str,
                  overrides: Sequence[str] = ()) -> None:
    """Write a ``status: failed`` summary.json (atomically) for a run that left no results."""
    from oopdrake.results import summary_dict, write_results

    summary = summary_dict(name, "failed", reason, {}, {})
    summary["overrides"] = list(overrides)
    with contextlib.suppress(Exception):  # best effort: runs.csv records the failure anyway
        write_results(Path(out_dir), summary, None)


def _reason(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    if isinstance(exc, UserError):
        return text or "invalid scenario"
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


#: errno values of a full output disk (no space, quota exceeded).
_DISK_FULL = (errno.ENOSPC, errno.EDQUOT)


def _disk_full(exc: BaseException) -> bool:
    """Whether an exception is the output disk running full."""
    return isinstance(exc, OSError) and exc.errno in _DISK_FULL


def execute_run(task: dict[str, Any]) -> dict[str, Any]:
    """Worker task: one ``run_to_folder``; returns ``{"index", "status", "reason"}``.

    Never raises for a failing run: an exception becomes ``status: failed`` with its reason (and
    a failed summary.json in the run folder). Drake is imported here, in the worker process.
    Design points of one configuration start from the worker's one settle of it
    (``share_settle``, default on: the same numbers as runs of their own).
    """
    index = task.get("index")
    try:
        from oopdrake.runner import run_to_folder

        _, summary = run_to_folder(task["scenario"], task["overrides"], task["out_dir"],
                                   name=task.get("name"),
                                   share_settle=task.get("share_settle", True))
        return {"index": index, "status": summary["status"],
                "reason": summary.get("reason", "")}
    except Exception as exc:  # noqa: BLE001 - every failure is recorded, the batch goes on
        reason = _reason(exc)
        if _disk_full(exc):  # nothing more can be written: the batch stops (see _run_locked)
            return {"index": index, "status": "failed", "reason": reason, "disk_full": True}
        write_failure(task["out_dir"], task.get("name", ""), reason, task["overrides"])
        return {"index": index, "status": "failed", "reason": reason}


# ----------------------------------------------------------------------------- backends


def _spawn_context():
    import multiprocessing

    return multiprocessing.get_context("spawn")


#: How often a pool worker checks that its batch process is still there, s.
PARENT_POLL_S = 0.5


def _watch_parent(parent_pid: int) -> None:
    """Pool-worker initializer: exit as soon as the batch process that started this worker is
    gone (killed with SIGKILL, by the OOM killer, or crashed), instead of finishing a run
    nobody will collect. Run folders appear atomically, so a worker stopped mid-run leaves
    nothing half-written."""
    import threading
    import time

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(PARENT_POLL_S)
        os._exit(1)

    threading.Thread(target=watch, name="oopdrake-parent-watch", daemon=True).start()


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """Terminate the pool's worker processes (their runs in flight are lost, the finished ones
    are on disk) and release the pool."""
    for process in list(getattr(pool, "_processes", {}).values()):
        with contextlib.suppress(Exception):
            process.terminate()
    pool.shutdown(wait=True, cancel_futures=True)


def run_local(tasks: Sequence[dict[str, Any]], workers: int,
              on_done: Callable[[dict[str, Any], dict[str, Any]], None],
              task_fn: TaskFn = execute_run,
              is_done: Callable[[dict[str, Any]], bool] | None = None) -> None:
    """Run tasks on a local process pool (spawn), at most ``workers`` in flight.

    When a worker process dies (BrokenProcessPool), the runs in flight are retried one at a
    time on a fresh pool after the others; a run that breaks the pool while running alone is
    reported failed. ``is_done(task)`` (optional) skips a retried task whose results appeared.
    """
    pending = deque(tasks)
    suspects: deque[dict[str, Any]] = deque()
    inflight: dict[Future, tuple[dict[str, Any], bool]] = {}
    pool: ProcessPoolExecutor | None = None
    try:
        while pending or suspects or inflight:
            if pool is None:
                pool = ProcessPoolExecutor(max_workers=max(1, workers), mp_context=_spawn_context(),
                                           initializer=_watch_parent, initargs=(os.getpid(),))
            if pending:
                while pending and len(inflight) < workers:
                    task = pending.popleft()
                    inflight[pool.submit(task_fn, task)] = (task, False)
            elif suspects and not inflight:
                task = suspects.popleft()
                if is_done is not None and is_done(task):
                    on_done(task, {"index": task.get("index"), "status": "ok", "reason": ""})
                    continue
                inflight[pool.submit(task_fn, task)] = (task, True)
            done, _ = wait(list(inflight), return_when=FIRST_COMPLETED)
            broken = False
            for fut in done:
                task, solo = inflight.pop(fut)
                try:
                    outcome = fut.result()
                except BrokenProcessPool as exc:
                    broken = True
                    _crashed(task, solo, exc, suspects, on_done)
                except Exception as exc:  # noqa: BLE001 - e.g. an unpicklable result
                    on_done(task, {"index": task.get("index"), "status": "failed",
                                   "reason": _reason(exc), "disk_full": _disk_full(exc)})
                else:
                    on_done(task, outcome)
            if broken:
                # every other run in flight dies with the pool: collect them, start afresh
                for fut in list(inflight):
                    task, solo = inflight.pop(fut)
                    try:
                        on_done(task, fut.result())
                    except BrokenProcessPool as exc:
                        _crashed(task, solo, exc, suspects, on_done)
                    except Exception as exc:  # noqa: BLE001
                        on_done(task, {"index": task.get("index"), "status": "failed",
                                       "reason": _reason(exc)})
                pool.shutdown(wait=True, cancel_futures=True)
                pool = None
    except BaseException:  # Ctrl-C, SIGTERM (see oopdrake.cli), an error: stop the workers
        if pool is not None:
            _stop_workers(pool)
            pool = None
        raise
    finally:
        if pool is not None:
            pool.shutdown(wait=not inflight, cancel_futures=True)


def _crashed(task: dict[str, Any], solo: bool, exc: BaseException,
             suspects: deque[dict[str, Any]],
             on_done: Callable[[dict[str, Any], dict[str, Any]], None]) -> None:
    if not solo:
        suspects.append(task)
        return
    reason = ("worker process crashed (killed, segmentation fault or out of memory) while "
              f"running this design point alone: {_reason(exc)}")
    write_failure(task["out_dir"], task.get("name", ""), reason, task["overrides"])
    on_done(task, {"index": task.get("index"), "status": "failed", "reason": reason})


def run_dask(tasks: Sequence[dict[str, Any]], client: Any,
             on_done: Callable[[dict[str, Any], dict[str, Any]], None],
             task_fn: TaskFn = execute_run) -> None:
    """Run tasks on a Dask ``distributed`` cluster (worker deaths are retried by Dask)."""
    from distributed import as_completed

    futures = {}
    for task in tasks:
        fut = client.submit(task_fn, task, pure=False,
                            key=f"oopdrake-run-{task.get('index')}-{os.urandom(4).hex()}")
        futures[fut] = task
    for fut in as_completed(list(futures)):
        task = futures[fut]
        try:
            outcome = fut.result()
        except Exception as exc:  # noqa: BLE001 - KilledWorker etc.: record, go on
            reason = f"Dask task failed: {_reason(exc)}"
            write_failure(task["out_dir"], task.get("name", ""), reason, task["overrides"])
            outcome = {"index": task.get("index"), "status": "failed", "reason": reason}
        on_done(task, outcome)
        fut.release()


@contextlib.contextmanager
def dask_client(scheduler: str | None, local_cluster: bool, workers: int) -> Iterator[Any]:
    """A ``distributed.Client`` on ``scheduler`` or on a fresh ``LocalCluster``."""
    from distributed import Client, LocalCluster

    if local_cluster:
        cluster = LocalCluster(n_workers=max(1, workers), threads_per_worker=1, processes=True,
                               dashboard_address=None)
        try:
            with Client(cluster) as client:
                yield client
        finally:
            cluster.close()
        return
    try:
        client = Client(scheduler, timeout=10)
    except (OSError, TimeoutError, ValueError) as exc:
        raise UserError(f"--scheduler {scheduler}: cannot connect ({_reason(exc)})") from None
    try:
        yield client
    finally:
        client.close()
