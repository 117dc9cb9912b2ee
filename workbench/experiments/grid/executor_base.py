"""What every executor of the grid runner shares: the :class:`Task` it runs, the
:class:`Executor` interface (``start(work, n)``, ``run(tasks, deliver, lose)``, ``close(abort)``)
and how local workers start (:func:`default_start_method`). The executors themselves:
:mod:`.executors` (serial, processes) and :mod:`.dask_cluster` (Dask)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Sequence

__all__ = ["Task", "Work", "Executor", "default_start_method"]

Work = Callable[[Any], dict]


@dataclass(frozen=True)
class Task:
    """One run of a grid: ``key`` names its file ``runs/<key>.json``; ``payload`` is the
    picklable argument of the worker function."""

    key: str
    payload: Any


def default_start_method() -> str:
    """How local workers start: "fork" where the OS has it, else "spawn".

    Measured on the 2-core development machine: 2 Dask workers are ready in ≈ 0.3 s with fork
    (the workers inherit the already-imported CasADi/workbench) against ≈ 3 s with spawn (a
    fresh interpreter per worker importing everything), which would eat most of a short grid's
    parallel gain.
    """
    import multiprocessing
    return "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"


class Executor:
    """Runs tasks: ``start(work, n)``, then ``run(tasks, deliver, lose)`` calls
    ``deliver(task, record)`` per finished run and ``lose(task, reason)`` per run the
    infrastructure lost; ``close()`` always. A KeyboardInterrupt leaves ``run`` at once."""

    name = "executor"

    def execution(self) -> dict[str, Any]:
        """How the grid runs (written into a sweep's config.json)."""
        raise NotImplementedError

    def start(self, work: Work, n_tasks: int) -> None:
        self.work = work

    def run(self, tasks: Sequence[Task], deliver: Callable[[Task, dict], None],
            lose: Callable[[Task, str], None]) -> None:
        raise NotImplementedError

    def close(self, abort: bool = False) -> None:
        """Release the workers (``abort``: at once, after an interruption)."""
