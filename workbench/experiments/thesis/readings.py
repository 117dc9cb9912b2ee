"""What a thesis claim is made of here: a :class:`Claim` (the outcome in words and what the
thesis reports) judged under one or more :class:`Reading` s — each the setup, the passage it
rests on (quoted, with its number), the criterion fixed before the runs, the runs it needs and
an ``evaluate`` that measures the numbers and hands them to a pure judge of :mod:`.judges`
(a :class:`~workbench.experiments.verdicts.Verdict`). One reading is one row of
``workbench reproduce``; a claim's verdict over its readings is :func:`~.judges.claim_outcome`. The accessors below read the results of :mod:`.runs`.
"""
from __future__ import annotations

import io
from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from workbench.experiments.verdicts import Verdict

__all__ = ["Reading", "Claim", "metrics", "summary_of", "vector", "log_signal", "run_log", "npz_array"]


@dataclass(frozen=True)
class Reading:
    """name: the reading in a few words; passage: the thesis' words it rests on, quoted with their
    section/figure/equation; criterion: the threshold, fixed before the runs; runs: keys of
    :data:`~.runs.RUNS`; evaluate(results) -> Verdict, its reason the row's "ours" (the measured
    numbers) and its outcome holds, fails or not testable;
    timing: the verdict rests on measured times (ratios in one process), so it can change with
    the machine's load (the stored tiny table does not pin it)."""

    name: str
    passage: str
    criterion: str
    runs: tuple[str, ...]
    evaluate: Callable[[Mapping[str, Any]], Verdict]
    timing: bool = False

    def text(self) -> str:
        """The row's reading column: the reading, the passage, the criterion."""
        return f"{self.name} — {self.passage}; {self.criterion}"


@dataclass(frozen=True)
class Claim:
    """experiment: its name; claim: the outcome in words; thesis: what the thesis reports;
    readings: one row each."""

    experiment: str
    claim: str
    thesis: str
    readings: tuple[Reading, ...]

    def __post_init__(self) -> None:
        if not self.readings:
            raise ValueError(f"claim {self.claim!r}: at least one reading")

    @property
    def runs(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(k for r in self.readings for k in r.runs))


def metrics(result, variant: str = "adaptive") -> dict:
    """A closed-loop run's metrics.json entry for ``variant``."""
    return result.artifacts["metrics.json"][variant]


def summary_of(result, variant: str | None = None) -> dict:
    s = result.summary
    return s[variant] if variant is not None and variant in s else s


def vector(result, key: str, variant: str | None = None) -> np.ndarray:
    return np.asarray(summary_of(result, variant)[key], float)


def log_signal(result, name: str, log: str | None = None) -> np.ndarray:
    """One signal of a run's log (``log``: a named log of ``result.logs``; None: the main log)."""
    return np.asarray(run_log(result, log)[name], float)


def run_log(result, log: str | None = None):
    """A run's log (``log``: a named log of ``result.logs``; None: the main log), for the metrics."""
    return result.log if log is None else result.logs[log]


def npz_array(result, artifact: str, name: str) -> np.ndarray:
    """One array of a run's ``.npz`` artifact (e.g. ``qdot`` of ``log-receding-horizon.npz``)."""
    with np.load(io.BytesIO(result.artifacts[artifact])) as data:
        return np.asarray(data[name])


def first(seq: Sequence, default=None):
    return seq[0] if seq else default
