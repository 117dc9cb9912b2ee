"""Verdicts of a study on a thesis' claims, from its aggregate table (:func:`.study.aggregate`).

Each judge returns ``(holds, reason)`` with ``holds`` None when runs are missing (a cell absent,
or every run of it diverged). A comparison counts only when the difference exceeds
:data:`MARGIN`: "a better than b" needs a·MARGIN < b, so differences under 5 % are ties, not
verdicts.
"""
from __future__ import annotations

from typing import Sequence

__all__ = ["MARGIN", "better", "cell_mean", "outperforms", "outperforms_everywhere", "grows_least"]

MARGIN = 1.05
LABELS = {"mae_q": "MAE", "mse_q": "MSE", "mae_qd": "MAE", "mse_qd": "MSE"}


def better(a: float, b: float, margin: float = MARGIN) -> bool:
    """a is lower than b by more than the margin."""
    return a * margin < b


def cell_mean(summary: dict, err: str, cond: str, method: str, metric: str) -> float | None:
    """The mean over seeds of one cell of ``summary["aggregate"]`` (None: absent or all diverged)."""
    cell = summary["aggregate"].get(err, {}).get(cond, {}).get(method)
    if cell is None or cell["diverged"] == cell["runs"]:
        return None
    return cell[metric]["mean"]


def outperforms(summary: dict, err: str, cond: str, winner: str, rivals: Sequence[str],
                metrics: Sequence[str] = ("mae_q", "mse_q")) -> tuple[bool | None, str]:
    """``winner`` below every rival on every metric in one condition; the reason lists the values
    ("m: MAE …, MSE …; …", winner first)."""
    names = [winner, *rivals]
    vals = {m: [cell_mean(summary, err, cond, m, k) for k in metrics] for m in names}
    if not rivals or any(v is None for vs in vals.values() for v in vs):
        return None, "missing runs"
    holds = all(better(vals[winner][i], vals[r][i]) for r in rivals for i in range(len(metrics)))
    reason = "; ".join(f"{m}: " + ", ".join(f"{LABELS.get(k, k)} {v:.3g}" for k, v in zip(metrics, vals[m]))
                       for m in names)
    return holds, reason


def outperforms_everywhere(summary: dict, err: str, conditions: Sequence[str], winner: str, rivals: Sequence[str],
                           metrics: Sequence[str]) -> tuple[bool | None, str]:
    """``winner`` below every rival on every metric in every condition; the reason lists the
    comparisons that fail (or says it is below them all)."""
    failures, missing = [], False
    for c in conditions:
        for k in metrics:
            mine = cell_mean(summary, err, c, winner, k)
            for r in rivals:
                theirs = cell_mean(summary, err, c, r, k)
                if mine is None or theirs is None:
                    missing = True
                elif not better(mine, theirs):
                    failures.append(f"{c} {k}: {winner} {mine:.3g} vs {r} {theirs:.3g}")
    if missing or not conditions or not rivals:
        return None, "missing runs"
    return not failures, ("; ".join(failures) if failures else
                          f"{winner} below {', '.join(rivals)} on all {len(metrics)} metrics in {', '.join(conditions)}")


def grows_least(summary: dict, err: str, baseline: str, conditions: Sequence[str], methods: Sequence[str],
                against: str, metric: str, label: str) -> tuple[bool | None, str]:
    """Each of ``methods`` grows less than ``against`` from the ``baseline`` condition to every
    one of ``conditions`` (growth = metric(condition) / metric(baseline)); i.e. ``against``'s
    error grows most. ``label`` names the metric in the reason."""
    growth, missing = {}, False
    for m in [against, *methods]:
        base = cell_mean(summary, err, baseline, m, metric)
        for c in conditions:
            v = cell_mean(summary, err, c, m, metric)
            if base is None or v is None or base <= 0:
                missing = True
            else:
                growth[(m, c)] = v / base
    if missing or not conditions or not methods:
        return None, "missing runs"
    holds = all(better(growth[(f, c)], growth[(against, c)]) for f in methods for c in conditions)
    reason = "; ".join(f"{c}: " + ", ".join(f"{m} ×{growth[(m, c)]:.3g}" for m in [against, *methods]) for c in conditions)
    return holds, f"{label} relative to {baseline} — " + reason
