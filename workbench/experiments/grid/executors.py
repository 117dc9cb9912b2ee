"""Executors of the grid runner (:mod:`.grid`), chosen by name from :data:`EXECUTORS`:

* ``serial`` — every run in this process (the reference path);
* ``processes`` — local worker processes, one task at a time each; a worker that dies mid-run is
  replaced and its run retried; the workers ignore SIGINT (the driver stops them) and die with
  the driver even when it is killed with SIGKILL (Linux ``PR_SET_PDEATHSIG``, and a thread
  watching the parent elsewhere);
* ``dask`` — ``dask.distributed``: a LocalCluster, or any scheduler (the way to more than one
  machine; :mod:`.dask_cluster`). Dask's own worker processes watch their parent the same way.

An executor is started (``start(work, n)``), runs tasks (``run(tasks, deliver, lose)``) and is
closed (``close(abort)``); a KeyboardInterrupt leaves ``run`` at once and ``close(abort=True)``
stops the workers without waiting for the runs in flight.
"""
from __future__ import annotations

import _thread
import contextlib
import os
import re
import signal
import sys
import threading
import time
import traceback
from collections import deque
from typing import Any, Callable, Iterator

from workbench.core.boundary import interrupt
from workbench.core.registry import Registry
from workbench.experiments.grid.dask_cluster import DaskExecutor
from workbench.experiments.grid.executor_base import Executor, Task, Work, default_start_method

__all__ = ["Task", "Work", "Executor", "SerialExecutor", "ProcessExecutor", "DaskExecutor", "EXECUTORS",
           "make_executor", "default_start_method"]

_ADDRESS = re.compile(r"^(?:[a-z][a-z0-9+.-]*://[^\s/:][^\s]*|[^\s:/]+(?::\d{1,5})?)$")


@contextlib.contextmanager
def _interrupt_guard() -> Iterator[Callable[[], bool]]:
    """Ctrl-C for work running in this process. CasADi turns a KeyboardInterrupt raised inside a
    solve into a failed solve and carries on, so a run that saw Ctrl-C is never trusted: the
    handler records the hit and, until the run has stopped, repeats the interrupt every 0.2 s
    (one of them lands in Python code between solves). Yields ``hit() -> bool``."""
    if threading.current_thread() is not threading.main_thread() or signal.getsignal(signal.SIGINT) in (
            signal.SIG_IGN, None):
        yield lambda: False  # not ours to handle (a worker that ignores SIGINT stays so)
        return
    state: dict[str, Any] = {"hit": False, "armed": True, "nag": None}
    stop = threading.Event()

    def nag() -> None:
        while not stop.wait(0.2):
            _thread.interrupt_main()

    def handler(signum, frame):  # noqa: ARG001
        if not state["armed"]:
            return
        interrupt.note()  # a solve's check sees it too
        if not state["hit"]:
            state["hit"] = True
            state["nag"] = threading.Thread(target=nag, name="grid-interrupt", daemon=True)
            state["nag"].start()
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield lambda: state["hit"]
    finally:
        state["armed"] = False
        stop.set()
        if state["nag"] is not None:
            state["nag"].join()
        with contextlib.suppress(KeyboardInterrupt):
            time.sleep(0.01)  # a last repeated interrupt lands here, on the disarmed handler
        signal.signal(signal.SIGINT, previous)


class SerialExecutor(Executor):
    """Every run in this process, one after the other (the reference path: same function, same
    records as on workers)."""

    name = "serial"

    def execution(self) -> dict[str, Any]:
        return {"mode": "serial"}

    def run(self, tasks, deliver, lose) -> None:
        with _interrupt_guard() as hit:
            for task in tasks:
                try:
                    record = self.work(task.payload)
                except Exception as exc:  # noqa: BLE001 — the work function failed itself: not a result
                    if hit():
                        raise KeyboardInterrupt from None
                    lose(task, f"{type(exc).__name__}: {exc}")
                    continue
                if hit():  # the run saw Ctrl-C (and may have carried on): discard it
                    raise KeyboardInterrupt
                deliver(task, record)


def _die_with_parent(parent: int) -> None:
    """In a worker: end when the driver ends, even by SIGKILL."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes
            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass

    def watch() -> None:  # everywhere (and for a parent that died before prctl): poll the parent
        while True:
            if os.getppid() != parent:
                os._exit(1)
            time.sleep(0.25)

    threading.Thread(target=watch, name="watch-parent", daemon=True).start()


def _worker_main(conn, work: Work, parent: int) -> None:
    """A ``processes`` worker: run the tasks the driver sends until it sends None or goes away."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the driver's to handle
    _die_with_parent(parent)
    while True:
        try:
            message = conn.recv()
        except (EOFError, OSError):
            return
        if message is None:
            return
        key, payload = message
        try:
            reply = ("ok", key, work(payload))
        except BaseException as exc:  # noqa: BLE001 — reported to the driver as a lost run
            reply = ("failed", key, f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=5)}")
        try:
            conn.send(reply)
        except Exception as exc:  # noqa: BLE001 — e.g. an unpicklable result
            conn.send(("failed", key, f"result not sendable: {type(exc).__name__}: {exc}"))


class ProcessExecutor(Executor):
    """Local worker processes, one task at a time each. A worker that dies mid-run (killed, a
    crash in C) is replaced and its run retried up to ``retries`` times, then counted lost."""

    name = "processes"

    def __init__(self, workers: int | None = None, start_method: str | None = None, retries: int = 2) -> None:
        self.workers = int(workers or os.cpu_count() or 1)
        self.start_method = start_method or default_start_method()
        self.retries = int(retries)
        self._procs: list = []

    def execution(self) -> dict[str, Any]:
        return {"mode": "processes", "workers": self.workers, "start_method": self.start_method}

    def start(self, work: Work, n_tasks: int) -> None:
        import multiprocessing
        self.work = work
        self._ctx = multiprocessing.get_context(self.start_method)
        self._slots: dict[Any, list] = {}  # connection → [process, task or None]
        for _ in range(min(self.workers, n_tasks)):
            self._spawn()

    def _spawn(self) -> None:
        parent_end, child_end = self._ctx.Pipe()
        proc = self._ctx.Process(target=_worker_main, args=(child_end, self.work, os.getpid()),
                                 name="workbench-grid-worker")
        proc.start()
        child_end.close()
        self._procs.append(proc)
        self._slots[parent_end] = [proc, None]

    def _retire(self, conn) -> None:
        proc, _ = self._slots.pop(conn)
        with contextlib.suppress(Exception):
            conn.close()
        if proc.is_alive():
            proc.kill()
        proc.join(1.0)

    def run(self, tasks, deliver, lose) -> None:
        from multiprocessing.connection import wait

        queue: deque[Task] = deque(tasks)
        attempts: dict[str, int] = {}

        def died(conn, task: Task | None) -> None:  # the worker died mid-run: a fresh one takes its task again
            code = self._slots[conn][0].exitcode
            self._retire(conn)
            if task is not None:
                attempts[task.key] = attempts.get(task.key, 0) + 1
                if attempts[task.key] <= self.retries:
                    queue.appendleft(task)
                else:
                    lose(task, f"its worker died {attempts[task.key]} times (exit code {code})")

        def top_up() -> None:  # every idle worker gets a task; dead ones are replaced while work is left
            for conn, slot in list(self._slots.items()):
                if slot[1] is None and queue:
                    slot[1] = queue.popleft()
                    try:
                        conn.send((slot[1].key, slot[1].payload))
                    except OSError:
                        died(conn, slot[1])
            while queue and len(self._slots) < self.workers:
                self._spawn()
                top_up()

        top_up()
        while any(slot[1] is not None for slot in self._slots.values()):
            sentinels = {slot[0].sentinel: conn for conn, slot in self._slots.items()}
            for r in wait(list(self._slots) + list(sentinels), timeout=1.0):
                conn = sentinels.get(r, r)
                if conn not in self._slots:
                    continue  # retired a moment ago (its pipe and its sentinel were both ready)
                task = self._slots[conn][1]
                if r is not conn:
                    died(conn, task)
                    continue
                try:
                    status, _, body = conn.recv()
                except (EOFError, OSError):
                    died(conn, task)
                    continue
                self._slots[conn][1] = None
                if status == "ok":
                    deliver(task, body)
                else:
                    lose(task, body.splitlines()[0] if body else status)
            top_up()

    def close(self, abort: bool = False) -> None:
        """Stop the workers: idle ones are asked to end (killed after 1 s), all of them killed
        at once on ``abort`` (an interruption: their runs are discarded anyway)."""
        slots = getattr(self, "_slots", {})
        if not abort:
            for conn in slots:
                with contextlib.suppress(Exception):
                    conn.send(None)
        deadline = time.monotonic() + (0.0 if abort else 1.0)
        for proc in self._procs:
            if not abort:
                proc.join(max(0.0, deadline - time.monotonic()))
            if proc.is_alive():
                proc.kill()
            proc.join(1.0)
        for conn in slots:
            with contextlib.suppress(Exception):
                conn.close()
        self._procs, self._slots = [], {}


EXECUTORS: Registry[Callable[..., Executor]] = Registry("executor", home=__name__)
EXECUTORS.add("serial", lambda workers=None, scheduler=None, start_method=None: SerialExecutor())
EXECUTORS.add("processes", lambda workers=None, scheduler=None, start_method=None:
              ProcessExecutor(workers, start_method))
EXECUTORS.add("dask", lambda workers=None, scheduler=None, start_method=None:
              DaskExecutor(workers, scheduler, start_method))


def make_executor(name: str | None = None, *, workers: int | None = None, scheduler: str | None = None,
                  start_method: str | None = None) -> Executor:
    """An executor by name (None: ``dask`` on a ``scheduler``, ``serial`` for one worker,
    else ``processes`` on ``workers`` local processes, default the CPU count)."""
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ValueError(f"workers: must be a positive integer, got {workers!r}")
    if scheduler is not None and (not isinstance(scheduler, str) or not _ADDRESS.match(scheduler.strip())):
        raise ValueError(f"scheduler: expected an address such as tcp://HOST:8786, got {scheduler!r}")
    if start_method is not None and start_method not in ("fork", "spawn", "forkserver"):
        raise ValueError(f"start_method: expected fork, spawn or forkserver, got {start_method!r}")
    if name is None:
        name = "dask" if scheduler else ("serial" if workers == 1 else "processes")
    if name not in EXECUTORS:
        raise ValueError(f"executor: unknown {name!r}; known: {', '.join(EXECUTORS.names())}")
    if scheduler and name != "dask":
        raise ValueError(f"scheduler: only the dask executor connects to a scheduler (executor {name!r})")
    return EXECUTORS.get(name)(workers=workers, scheduler=scheduler, start_method=start_method)
