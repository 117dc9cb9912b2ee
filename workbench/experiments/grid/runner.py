"""One resumable grid runner, for studies (:mod:`.study`) and sweeps (:mod:`.sweep`).

A grid is a list of :class:`Task` — a ``key`` naming the run's file ``OUT/runs/<key>.json`` and a
plain, picklable ``payload`` — and one module-level worker function ``work(payload) -> dict``
(it catches the errors of the run itself and returns them as data). :func:`run_grid`:

* reuses every stored run that still stands for its task (``reuse(task, record)``), so a
  resumed grid recomputes nothing that finished;
* hands the rest to an executor of :mod:`.executors` — ``serial`` (in this process),
  ``processes`` (local worker processes) or ``dask`` (a LocalCluster, or any
  ``dask.distributed`` scheduler: the way to more than one machine);
* writes each finished run atomically the moment it arrives (the driver writes; a remote
  worker needs no shared filesystem), so an interruption loses at most the runs in flight.

Interrupts: Ctrl-C stops the grid at once (the runs in flight are discarded, never stored half
done) and :func:`run_grid` returns with ``interrupted`` set; the ``processes`` workers ignore
SIGINT (the driver stops them) and die with the driver even when it is killed with SIGKILL
(Linux ``PR_SET_PDEATHSIG``, and a thread watching the parent elsewhere). Dask's own worker
processes watch their parent the same way.
"""
from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from workbench.core.io import atomic_write_json, to_jsonable
from workbench.experiments.grid.executors import (EXECUTORS, DaskExecutor, Executor, ProcessExecutor, SerialExecutor, Task,
                                             Work, default_start_method, make_executor)

__all__ = ["Task", "GridOutcome", "GridInterrupted", "Executor", "SerialExecutor", "ProcessExecutor",
           "DaskExecutor", "EXECUTORS", "make_executor", "run_grid", "default_start_method"]


@dataclass
class GridOutcome:
    """What one invocation did: ``total`` runs in the grid, ``reused`` (stored before),
    ``computed`` now, ``errors`` (computed runs that raised, stored as data), ``lost`` (runs the
    infrastructure lost, not stored, rerun next time), and ``records`` (key → record of every
    finished run, reused and new)."""

    folder: Path
    total: int
    reused: int = 0
    computed: int = 0
    errors: int = 0
    lost: int = 0
    wall_time_s: float = 0.0
    interrupted: bool = False
    records: dict[str, dict] = field(default_factory=dict)

    def resume_hint(self, command: str = "run the same command again") -> str:
        """The one line to print on an interruption."""
        return (f"interrupted: {len(self.records)} of {self.total} runs are stored in {self.folder / 'runs'}; "
                f"{command} to resume (finished runs are not recomputed)")


class GridInterrupted(KeyboardInterrupt):
    """Raised by a grid caller that cannot return a partial result (a study): its message is the
    one line saying how to resume; ``outcome`` says what was stored."""

    def __init__(self, outcome: GridOutcome, command: str = "run the same command again") -> None:
        super().__init__(outcome.resume_hint(command))
        self.outcome = outcome


def _stored(path: Path, schema: Mapping[str, Any] | None = None) -> dict | None:
    """The record stored at ``path`` if it reads back whole (through ``schema``), else None: an
    absent file is a run to do, and so is an unreadable one (empty, foreign, of another shape —
    never counted as done; a line on stderr says so)."""
    if not path.is_file():
        return None
    try:
        from workbench.core.boundary.schemas import read_json
        record = read_json(path, schema if schema is not None else {"type": "object"})
    except ValueError as exc:
        print(f"grid: {exc}; not a finished run (it is recomputed)", file=sys.stderr)
        return None
    return record


def run_grid(tasks: Sequence[Task], work: Work, folder: str | os.PathLike, *, executor: Executor | None = None,
             reuse: Callable[[Task, dict], bool] | None = None, is_error: Callable[[dict], bool] | None = None,
             stored: dict[str, dict] | None = None, limit: int | None = None,
             on_result: Callable[[Task, dict], None] | None = None, progress: bool = True,
             desc: str = "grid", schema: Mapping[str, Any] | None = None) -> GridOutcome:
    """Run (or resume) ``tasks`` with ``work`` in ``folder`` (see the module docstring).

    reuse(task, record): whether a stored record stands for the task (default: any readable
    record); stored: the records already read from ``runs/`` (key → record; None: read them
    here); is_error(record): whether a computed run raised (counted in ``errors``); limit:
    compute at most that many runs now (a controlled interruption, for tests and chunked work);
    on_result(task, record): called after each run is stored; schema: the JSON Schema a stored
    record must match to count as finished (default: any JSON object). Keys must be unique.
    """
    from tqdm.auto import tqdm

    folder = Path(folder)
    runs = folder / "runs"
    runs.mkdir(parents=True, exist_ok=True)
    keys = [t.key for t in tasks]
    if len(set(keys)) != len(keys):
        raise ValueError("tasks: two runs of the grid have the same key")
    executor = executor or make_executor()
    outcome = GridOutcome(folder, len(tasks))
    pending = []
    for task in tasks:
        record = stored.get(task.key) if stored is not None else _stored(runs / f"{task.key}.json", schema)
        if record is not None and (reuse is None or reuse(task, record)):
            outcome.records[task.key] = record
        else:
            pending.append(task)
    outcome.reused = len(outcome.records)
    if limit is not None:
        pending = pending[:max(int(limit), 0)]
    tic = time.perf_counter()
    bar = None

    def deliver(task: Task, record: dict) -> None:
        record = to_jsonable(record)  # exactly what a resumed run reads back
        atomic_write_json(runs / f"{task.key}.json", record)
        outcome.records[task.key] = record
        outcome.computed += 1
        outcome.errors += bool(is_error and is_error(record))
        if bar is not None:
            bar.update()
            if outcome.errors or outcome.lost:
                bar.set_postfix(errors=outcome.errors, lost=outcome.lost)
        if on_result is not None:
            on_result(task, record)

    def lose(task: Task, reason: str) -> None:
        outcome.lost += 1
        print(f"{desc}: run {task.key} lost ({reason}); it reruns on resume", file=sys.stderr)

    try:
        if pending:
            executor.start(work, len(pending))
        bar = tqdm(total=len(tasks), initial=outcome.reused, desc=desc, unit="run", mininterval=0.5,
                   disable=not progress)
        if pending:
            executor.run(pending, deliver, lose)
    except KeyboardInterrupt:
        outcome.interrupted = True
    finally:
        try:
            if pending:
                executor.close(abort=outcome.interrupted)
        except KeyboardInterrupt:  # a second Ctrl-C while stopping: stop harder
            outcome.interrupted = True
            executor.close(abort=True)
        finally:
            if bar is not None:
                bar.close()
            outcome.wall_time_s = time.perf_counter() - tic
    return outcome
