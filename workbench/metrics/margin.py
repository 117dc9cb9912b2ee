"""The margin rule, stated once: "a is better (lower) than b" needs a·MARGIN < b, so a difference
under 5 % is a tie, not a verdict. Every judgement uses it — a study's claims, the thesis audit
(:mod:`workbench.experiments.verdicts`) — and so does every text that says "as fast"."""
from __future__ import annotations

__all__ = ["MARGIN", "better", "tie"]

#: "a better than b" needs a·MARGIN < b
MARGIN = 1.05


def better(a: float, b: float, margin: float = MARGIN) -> bool:
    """a is lower than b by more than the margin: a·margin < b."""
    return a * margin < b


def tie(a: float, b: float, margin: float = MARGIN) -> bool:
    """Neither is better than the other by more than the margin."""
    return not better(a, b, margin) and not better(b, a, margin)
