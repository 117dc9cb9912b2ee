"""The ``dask`` executor of the grid runner: ``dask.distributed`` on a LocalCluster, or on any
scheduler (the way to more than one machine). Dask's own worker processes watch their parent,
so they die with the driver."""
from __future__ import annotations

import contextlib
import os
import signal
import threading
from typing import Any, Iterator

from workbench.core.boundary import interrupt
from workbench.experiments.grid.executor_base import Executor, Work, default_start_method

__all__ = ["DaskExecutor", "connect", "SCHEDULER_TIMEOUT_S"]

#: how long to wait for a Dask scheduler to answer before saying it is unreachable [s]
SCHEDULER_TIMEOUT_S = 5.0


@contextlib.contextmanager
def _sigint_held() -> Iterator[None]:
    """SIGINT noted, not acted on, while local workers are forked: they inherit the handler, so
    their event loops leave SIGINT alone (asyncio takes it over only from Python's default) and
    a Ctrl-C in the terminal stops the driver alone, which then stops them. A Ctrl-C meanwhile is
    raised afterwards."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    hits: list[int] = []

    def held(signum, frame):  # noqa: ARG001
        interrupt.note()  # a solve's check sees it too
        hits.append(signum)

    previous = signal.signal(signal.SIGINT, held)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if hits:
        raise KeyboardInterrupt


def connect(address: str, timeout: float = SCHEDULER_TIMEOUT_S) -> Any:
    """A ``dask.distributed`` Client of the scheduler at ``address``, or a ValueError within
    ``timeout`` seconds saying it cannot be reached (one line, not a traceback)."""
    import logging

    from dask.distributed import Client

    logging.getLogger("distributed").setLevel(logging.CRITICAL)  # the connection errors: said below, once
    try:
        return Client(address, timeout=timeout)
    except (OSError, TimeoutError) as exc:
        raise ValueError(f"scheduler: cannot reach a dask scheduler at {address} within {timeout:g} s "
                         f"({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else 'no answer'})") from None


class DaskExecutor(Executor):
    """``dask.distributed``: an existing scheduler (``scheduler="tcp://HOST:8786"``; the workers
    need the workbench installed) or a LocalCluster of ``workers`` processes. A run lost to the
    infrastructure (a killed worker, a lost connection) is not a result: it reruns on resume."""

    name = "dask"

    def __init__(self, workers: int | None = None, scheduler: str | None = None, start_method: str | None = None) -> None:
        self.scheduler = scheduler
        self.workers = int(workers or os.cpu_count() or 1)
        self.start_method = start_method or default_start_method()
        self._cluster = self._client = None
        self._procs: list = []

    def execution(self) -> dict[str, Any]:
        if self.scheduler:
            return {"mode": "scheduler", "scheduler": self.scheduler}
        return {"mode": "local-cluster", "workers": self.workers, "start_method": self.start_method}

    def start(self, work: Work, n_tasks: int) -> None:
        import logging

        import dask
        from dask.distributed import Client, LocalCluster

        self.work = work
        with dask.config.set({"distributed.worker.multiprocessing-method": self.start_method}):
            if self.scheduler:
                self._client = connect(self.scheduler)
                return
            import multiprocessing
            before = set(multiprocessing.active_children())
            with _sigint_held():  # forked workers inherit a handler that is not Python's default: Ctrl-C is ours
                self._cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=True,
                                             dashboard_address=":0", silence_logs=logging.CRITICAL)
            self._procs = [p for p in multiprocessing.active_children() if p not in before]
            self._client = Client(self._cluster)

    def run(self, tasks, deliver, lose) -> None:
        from dask.distributed import as_completed

        futures = {self._client.submit(self.work, t.payload, key=f"run-{t.key}", pure=False): t for t in tasks}
        try:
            for fut in as_completed(futures):
                if fut.status == "finished":
                    deliver(futures[fut], fut.result())
                else:
                    try:
                        exc = fut.exception()
                    except Exception as e:  # noqa: BLE001
                        exc = e
                    lose(futures[fut], f"{type(exc).__name__}: {exc}")
                fut.release()
        except BaseException:
            with contextlib.suppress(Exception):  # a remote cluster stops computing what nobody will store
                self._client.cancel(list(futures))
            raise

    def close(self, abort: bool = False) -> None:
        """The cluster first: its workers stop before the client's connections go away. On
        ``abort`` a LocalCluster's worker processes are killed first (a graceful close would wait
        for the runs in flight, which nobody will store)."""
        if abort:
            for proc in getattr(self, "_procs", []):
                with contextlib.suppress(Exception):
                    proc.kill()
        with contextlib.ExitStack() as quiet:
            if abort:  # the nannies of killed workers complain; the interruption line says it all
                import logging
                quiet.enter_context(contextlib.redirect_stderr(open(os.devnull, "w")))
                logging.getLogger("distributed").setLevel(logging.CRITICAL)
            if self._cluster is not None:
                self._cluster.close(timeout=2 if abort else None)
            if self._client is not None:
                self._client.close(timeout=2 if abort else None)
        self._cluster = self._client = None
        self._procs = []
