"""The compile budget: compile a Function only where its solves pay for its compile time.

Inside :func:`compile_budget` (per thread) a Function whose library is not cached is compiled only
if its estimated compile time fits in what is left of the budget (:func:`over_budget` says why
not). The estimate is the size of its C source over the compiler's throughput for those flags
(:func:`estimate_seconds`), measured on every compile of this machine (:func:`record_rate`) and
kept in the cache folder as ``compile_rates.json``; before the first measurement,
:data:`DEFAULT_RATES`. The C size itself is estimated before any code is generated from the
Function's serialization (:data:`C_PER_SERIALIZED`). Builds that run in parallel threads hold
:data:`SYMBOLIC_LOCK`, which they let go only while the compiler runs.
"""
from __future__ import annotations

import json
import threading
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Sequence

from workbench.core.io import atomic_write_text

__all__ = ["DEFAULT_RATES", "C_PER_SERIALIZED", "compile_budget", "note_compile", "estimate_seconds", "record_rate",
           "over_budget", "SYMBOLIC_LOCK"]

_BUDGET = threading.local()  # .remaining [s] of the current thread's compile budget, if any; .log its compiles

#: Compiler throughput [bytes of C per second] by flags before this machine has measured its own
#: (gcc 12, this project's 2-core machine: a 1.9 MB whole solve at -O1 in ≈ 9 s, at -O3 -march=native ≈ 40 s).
DEFAULT_RATES = {"-O1": 2.0e5, "-O2": 1.0e5, "-O3 -march=native": 5.0e4}

#: C source bytes per byte of a Function's serialization (measured: 0.24 for the chain's Riccati
#: whole solve, 0.27 for its dense Newton one) — the size estimate made before any code is generated
C_PER_SERIALIZED = 0.26


@contextmanager
def compile_budget(seconds: float = float("inf")):
    """Inside the block (this thread), compile a Function only where its estimated compile time fits
    in what is left of ``seconds`` (each compile spends its estimate; ∞: every one); cached
    libraries always load. Yields the list of this thread's CompileInfo made inside."""
    previous = getattr(_BUDGET, "remaining", None), getattr(_BUDGET, "log", None)
    _BUDGET.remaining, _BUDGET.log = max(0.0, float(seconds)), []
    try:
        yield _BUDGET.log
    finally:
        _BUDGET.remaining, _BUDGET.log = previous


def note_compile(info: Any) -> None:
    """Add one CompileInfo to the list of the thread's innermost :func:`compile_budget`, if any."""
    if getattr(_BUDGET, "log", None) is not None:
        _BUDGET.log.append(info)


def _rates_file(folder: Path) -> Path:
    return folder / "compile_rates.json"


def _rates(folder: Path) -> dict[str, float]:
    try:
        return {**DEFAULT_RATES, **json.loads(_rates_file(folder).read_text())}
    except (OSError, ValueError):
        return dict(DEFAULT_RATES)


def estimate_seconds(source_bytes: int, flags: Sequence[str], folder: Path) -> float:
    """Seconds the compiler is expected to take for ``source_bytes`` of C with ``flags``: the size over
    the throughput measured for those flags in ``folder`` (the slowest known rate for unknown flags)."""
    rates = _rates(folder)
    rate = rates.get(" ".join(flags), min(rates.values()))
    return source_bytes / rate


def record_rate(folder: Path, flags: tuple[str, ...], source_bytes: int, seconds: float) -> None:
    """Fold one measured compile into the throughput of ``flags`` (a running mean, rounded; sources
    under 20 kB say more about process start-up than throughput and are left out)."""
    if source_bytes < 20_000 or seconds <= 0:
        return
    key, rates = " ".join(flags), _rates(folder)
    rates[key] = round(0.5 * rates.get(key, source_bytes / seconds) + 0.5 * source_bytes / seconds)
    try:
        atomic_write_text(_rates_file(folder), json.dumps(rates, indent=1))
    except OSError:  # a read-only cache still compiles; it just does not learn
        pass


def over_budget(est_bytes: float, flags: tuple[str, ...], folder: Path) -> str:
    """Why a Function of ``est_bytes`` of C is not worth compiling under the thread's budget ("" when
    it is, or there is no budget; a compile that fits spends its estimate)."""
    remaining = getattr(_BUDGET, "remaining", None)
    if remaining is None:
        return ""
    estimate = estimate_seconds(int(est_bytes), flags, folder)
    if estimate > remaining:
        return (f"≈ {est_bytes / 1e6:.2g} MB of C, an estimated {estimate:.1f} s to compile with {' '.join(flags)}, "
                f"more than the {remaining:.1f} s its solves would save")
    _BUDGET.remaining = remaining - estimate
    return ""


class _SymbolicLock:
    """One thread at a time in CasADi's symbolics, which are not thread-safe while its calls
    release the GIL (two parallel builds corrupted memory: ``malloc_consolidate(): unaligned
    fastbin chunk``). ``held()`` is re-entrant; ``released()`` lets go around the compiler
    subprocess, which touches no CasADi object, so that compilations still overlap."""

    def __init__(self) -> None:
        self._lock, self._local = threading.Lock(), threading.local()

    @contextmanager
    def held(self):
        depth = getattr(self._local, "depth", 0)
        self._lock.acquire() if depth == 0 else None
        self._local.depth = depth + 1
        try:
            yield
        finally:
            self._local.depth = depth
            self._lock.release() if depth == 0 else None

    @contextmanager
    def released(self):
        depth = getattr(self._local, "depth", 0)
        self._lock.release() if depth else None
        try:
            yield
        finally:
            self._lock.acquire() if depth else None


#: held by every build that may run beside another (the comparison's parallel builds)
SYMBOLIC_LOCK = _SymbolicLock()
