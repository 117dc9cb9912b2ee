"""Sizes before a run: what a run will ask of the machine, estimated from its sizes alone.

Before anything is built, every run the API starts (a comparison, an experiment, a study, a
sweep, an identification) is turned into an :class:`Estimate` — memory and time, from its
steps, seeds, grid size and horizon and a per-unit cost (a lower bound measured on the
2-core development machine: a control step or an RHC solve ≥ 10 µs, a logged step ≈ 400 B,
an NLP of a horizon HL with n_u controls ≈ (HL·n_u)² dense Hessian entries) — and
:func:`check_resources` prints it when it is large (≥ 10 min or ≥ 1 GB) and refuses it, as a
ValueError naming the sizes, when it exceeds what the machine can hold: more than half its
memory, or more than :data:`TIME_LIMIT_S` — unless ``force``. The estimate is coarse (its
purpose is to stop ``--steps 1000000000`` before a MemoryError or a day of computing, not to
predict a run time); the line says what it counted.
"""
from __future__ import annotations

import math
import os
import sys
from dataclasses import dataclass
from typing import Any, Iterable

__all__ = ["Estimate", "check_resources", "estimate_options", "estimate_compare", "machine_memory", "TIME_LIMIT_S",
           "SECONDS_PER_UNIT", "BYTES_PER_STEP", "SCALE_FIELDS", "DURATION_FIELDS"]

#: a run estimated to take longer than this is refused unless forced [s] (one day)
TIME_LIMIT_S = 24 * 3600.0
#: the least time of one unit of work (one control step, one RHC solve) [s]
SECONDS_PER_UNIT = 1e-5
#: memory of one logged step (a closed loop's signals, a comparison's record row) [B]
BYTES_PER_STEP = 400.0
#: option fields that multiply a run's work (a generic reading of any options class; a class may
#: override :meth:`Options.estimate`)
SCALE_FIELDS = ("steps", "seeds", "samples", "particles", "iterations", "iterations_per_step", "rounds", "horizon")
#: option fields that are a duration [s]: steps = duration / dt (the options' ``dt``, else 1 ms)
DURATION_FIELDS = ("t_end", "duration")
LOGGED_FIELDS = ("steps",) + DURATION_FIELDS  # fields whose steps are kept in memory (the log)


@dataclass(frozen=True)
class Estimate:
    """What a run is expected to need: ``memory_bytes``, ``seconds`` (a lower bound), and
    ``counted`` — the sizes it was computed from, as text ("50 steps × 9 methods, HL 6")."""

    what: str
    memory_bytes: float
    seconds: float
    counted: str
    field: str = "size"  # the size that dominates, named first in a refusal

    def line(self) -> str:
        return (f"estimate for {self.what}: ≈ {_bytes(self.memory_bytes)} of memory, ≥ {_duration(self.seconds)} "
                f"({self.counted})")


def _bytes(n: float) -> str:
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.0f} B"


def _duration(s: float) -> str:
    for unit, size in (("d", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if s >= size:
            return f"{s / size:.3g} {unit}"
    return f"{s:.2g} s"


def machine_memory() -> float:
    """Memory this process may use [B]: MemAvailable of /proc/meminfo, else the physical memory."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return 8e9


def check_resources(estimate: Estimate, force: bool = False, stream: Any = None) -> Estimate:
    """Print ``estimate`` when it is large, refuse it (ValueError) when the machine cannot hold
    it, unless ``force`` (then it is only printed)."""
    if not isinstance(force, bool):
        raise ValueError(f"force: expected True or False, got {force!r}")
    limit = machine_memory() / 2
    over = []
    if estimate.memory_bytes > limit:
        over.append(f"≈ {_bytes(estimate.memory_bytes)} of memory, more than half of the {_bytes(2 * limit)} "
                    "available")
    if estimate.seconds > TIME_LIMIT_S:
        over.append(f"≥ {_duration(estimate.seconds)}, more than the {_duration(TIME_LIMIT_S)} limit")
    if over and not force:
        raise ValueError(f"{estimate.field}: {estimate.what} would need {' and '.join(over)} ({estimate.counted}); use smaller sizes, "
                         "or --force (force=True) to run it anyway")
    if over or estimate.memory_bytes >= 1e9 or estimate.seconds >= 600:
        print(estimate.line(), file=stream or sys.stderr)
    return estimate


def _product(values: Iterable[float]) -> float:
    out = 1.0
    for v in values:
        out *= float(v)
    return out


def estimate_options(options: Any, what: str, exclude: tuple[str, ...] = ()) -> Estimate:
    """The estimate of a run of an options dataclass: its method ``estimate()`` where it has one,
    else the generic reading — work = the product of its size fields (:data:`SCALE_FIELDS`, and
    the durations of :data:`DURATION_FIELDS` over its ``dt``), memory = the logged steps ×
    :data:`BYTES_PER_STEP` plus a dense horizon Hessian."""
    own = getattr(options, "estimate", None)
    if callable(own):
        return own(what)
    return generic_estimate(options, what, exclude)


def generic_estimate(options: Any, what: str, exclude: tuple[str, ...] = ()) -> Estimate:
    values = options.to_dict() if hasattr(options, "to_dict") else dict(options)
    dt = values.get("dt")
    dt = float(dt) if isinstance(dt, (int, float)) and not isinstance(dt, bool) and dt > 0 else 1e-3
    sizes: dict[str, float] = {}
    for name in SCALE_FIELDS:
        v = values.get(name)
        if name not in exclude and isinstance(v, int) and not isinstance(v, bool) and v > 0:
            sizes[name] = float(v)
    for name in DURATION_FIELDS:
        v = values.get(name)
        if name not in exclude and isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0:
            sizes[f"{name}/dt"] = max(1.0, float(v) / dt)
    logged = max([sizes.get(n, 0.0) for n in ("steps",)] + [sizes.get(f"{n}/dt", 0.0) for n in DURATION_FIELDS] + [1.0])
    horizon = sizes.get("horizon", 0.0)
    memory = logged * BYTES_PER_STEP + 8.0 * 4 * horizon ** 2
    counted = " × ".join(f"{v:.3g} {k}" for k, v in sizes.items()) or "default sizes"
    largest = max(sizes, key=sizes.get).split("/")[0] if sizes else "size"
    return Estimate(what, memory, SECONDS_PER_UNIT * _product(sizes.values()), counted, largest)


def estimate_compare(what: str, steps: int, methods: int, horizon: int | None = None, controls: int = 1,
                     parameters: int = 0) -> Estimate:
    """A comparison: ``steps`` replayed instances (each ``parameters`` numbers) solved by
    ``methods`` methods and once by the reference method; per method an NLP of ``horizon`` ×
    ``controls`` controls (its dense Hessian the largest part)."""
    n_u = float(horizon or 1) * float(controls)
    memory = steps * (8.0 * parameters + (methods + 1) * BYTES_PER_STEP) + methods * 8.0 * 4 * n_u ** 2
    seconds = SECONDS_PER_UNIT * steps * (methods + 1) * max(1.0, (horizon or 1) / 6.0)
    counted = f"{steps} steps × {methods + 1} solves each" + (f", HL {horizon}" if horizon else "")
    hessians = methods * 8.0 * 4 * n_u ** 2
    return Estimate(what, memory, seconds, counted, "horizon" if hessians > memory / 2 else "steps")
