"""Verdicts: one type for every judgement the workbench makes of a claim — the comparison's
(did a method converge), a study's (does one controller beat another on the aggregate) and the
thesis audit's (does the thesis' outcome hold here).

A :class:`Verdict` is an outcome — :data:`HOLDS`, :data:`FAILS`, :data:`DEPENDS` (holds under
one named reading of an ambiguous setup, not under another), :data:`MISSING` (inconclusive:
runs missing, diverged or failed) or :data:`NOT_TESTABLE` (the claim cannot be tested as the
experiment is set up) — with its reason (what was measured, in words), the reading it was judged
under and the numbers it rests on.

A *judge* is a pure function of numbers returning a Verdict, so it can be tested on synthetic
numbers on both sides of its threshold. The judges are built from the combinators here:

* the margin rule, stated once (:mod:`workbench.metrics.margin`): "a is better (lower) than b"
  needs a·:data:`MARGIN` < b, so a difference under 5 % is a tie, not a verdict (:func:`better`);
* :func:`times_lower` ("k× below"), :func:`within` (a band), :func:`close` (relative distance);
* :meth:`Verdict.check` (one condition), :func:`over_readings` (one condition per named reading),
  :func:`all_hold` (every part must hold), :meth:`Verdict.missing`, :meth:`Verdict.not_testable`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Iterable, Mapping

from workbench.metrics.margin import MARGIN, better

__all__ = ["Verdict", "HOLDS", "FAILS", "DEPENDS", "MISSING", "NOT_TESTABLE", "OUTCOMES", "MARGIN", "better",
           "times_lower", "within", "close", "finite", "over_readings", "all_hold"]

HOLDS = "holds"
FAILS = "fails"
DEPENDS = "depends on reading"
MISSING = "missing"
NOT_TESTABLE = "not testable as set up"
OUTCOMES = (HOLDS, FAILS, DEPENDS, MISSING, NOT_TESTABLE)



@dataclass(frozen=True)
class Verdict:
    """outcome: one of :data:`OUTCOMES`; reason: what was measured, in words (a thesis row's
    "ours", a study verdict's "reason"); reading: the reading and the threshold it was judged
    under; numbers: the numbers it rests on; readings: for :data:`DEPENDS` (and every verdict
    over named readings) each reading's own outcome."""

    outcome: str
    reason: str = ""
    reading: str = ""
    numbers: Mapping[str, Any] = field(default_factory=dict)
    readings: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.outcome not in OUTCOMES:
            raise ValueError(f"outcome: expected one of {', '.join(OUTCOMES)}, got {self.outcome!r}")

    @classmethod
    def check(cls, ok: bool, reason: str = "", reading: str = "", **numbers: Any) -> "Verdict":
        """:data:`HOLDS` if ``ok`` else :data:`FAILS`."""
        return cls(HOLDS if ok else FAILS, reason, reading, numbers)

    @classmethod
    def missing(cls, reason: str = "missing runs", reading: str = "n/a", **numbers: Any) -> "Verdict":
        """Inconclusive: the runs it needs are missing, diverged or failed (``reason`` says which)."""
        return cls(MISSING, reason, reading, numbers)

    @classmethod
    def not_testable(cls, reason: str, reading: str = "", **numbers: Any) -> "Verdict":
        """The claim cannot be tested as the experiment is set up; ``reason`` says why."""
        return cls(NOT_TESTABLE, reason, reading, numbers)

    @property
    def holds(self) -> bool | None:
        """True (holds), False (fails), None (anything else: depends, missing, not testable)."""
        return {HOLDS: True, FAILS: False}.get(self.outcome)

    @property
    def decided(self) -> bool:
        """Whether the numbers decided it (holds, fails or depends on reading)."""
        return self.outcome in (HOLDS, FAILS, DEPENDS)

    def with_reason(self, reason: str) -> "Verdict":
        return replace(self, reason=reason)

    def with_reading(self, reading: str) -> "Verdict":
        return replace(self, reading=reading)


# ---------------------------------------------------------------------------------------------- comparisons
def times_lower(a: float, b: float, factor: float) -> bool:
    """a is at least ``factor`` times below b: a·factor ≤ b."""
    return a * factor <= b


def within(x: float, low: float, high: float, *, closed: bool = True) -> bool:
    """low ≤ x ≤ high (``closed=False``: low < x < high); False for NaN."""
    return (low <= x <= high) if closed else (low < x < high)


def close(a: float, b: float, relative: float) -> bool:
    """|a − b| ≤ ``relative``·a (a > 0: the reference; a tiny a is floored at 1e-300)."""
    return abs(a - b) / max(a, 1e-300) <= relative


# ---------------------------------------------------------------------------------------------- combinations
def over_readings(results: Mapping[str, "bool | Verdict"], reason: str = "", suffix: str = "",
                  **numbers: Any) -> Verdict:
    """One verdict over named readings of an ambiguous setup (name → holds?): :data:`HOLDS` if
    every reading holds, :data:`FAILS` if none does, else :data:`DEPENDS`. The reading text
    names each ("name: holds; other: fails") followed by ``suffix``. No reading at all, or one
    given as a Verdict that is not decided, makes the whole :data:`MISSING`."""
    if not results:
        return Verdict.missing(reason or "nothing to judge", **numbers)
    held: dict[str, bool] = {}
    for name, value in results.items():
        if isinstance(value, Verdict):
            if value.holds is None:
                return Verdict.missing(reason or f"{name}: {value.reason}", **numbers)
            value = value.holds
        held[name] = bool(value)
    outcome = HOLDS if all(held.values()) else FAILS if not any(held.values()) else DEPENDS
    each = {k: HOLDS if v else FAILS for k, v in held.items()}
    reading = "; ".join(f"{k}: {v}" for k, v in each.items()) + suffix
    return Verdict(outcome, reason, reading, numbers, each)


def all_hold(parts: Iterable[Verdict], reason: str = "", reading: str = "", **numbers: Any) -> Verdict:
    """:data:`HOLDS` if every part holds, :data:`MISSING` if a part is undecided (missing or not
    testable), else :data:`FAILS`; no parts: :data:`FAILS`."""
    parts = list(parts)
    if any(p.outcome in (MISSING, NOT_TESTABLE) for p in parts):
        return Verdict.missing(reason or next(p.reason for p in parts if p.outcome in (MISSING, NOT_TESTABLE)),
                               **numbers)
    return Verdict.check(bool(parts) and all(p.outcome == HOLDS for p in parts), reason, reading, **numbers)


def finite(*values: float | None) -> bool:
    """Every value is a finite number (not None, not NaN)."""
    return all(v is not None and isinstance(v, (int, float)) and math.isfinite(v) for v in values)
