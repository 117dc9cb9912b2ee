"""Claims a study declares about its aggregate table — as data — and their verdicts.

A study lists its claims (``StudyDefinition(claims=(...))``); :func:`judge_claims` judges each
on the study's aggregate (the mean over seeds of each condition × method × metric cell) once
per error measure, and returns the rows stored in ``study.json``'s "verdicts":
``{"claim", <role key>…, "error_on", "holds", "reason"}`` (holds: True, False, or None where the
runs it needs are missing or diverged). Every comparison follows the margin rule of
:func:`workbench.experiments.verdicts.better`.

Claims name methods directly (a string) or through a *role*:

* :class:`EachOf` — one verdict per method of its list that the study ran (the row names it
  under the role's key, e.g. ``"ukf": "ukf-thesis"``);
* :class:`FirstCompleted` — the first method of its list that the study ran and that completed
  in every condition (per error measure; e.g. FPI-1, else its warm-up variant).

A rival the study did not run is left out of a comparison (none left: missing); a claim's
subject that is missing makes the verdict missing; a claim none of whose conditions the study
ran is left out (nothing to judge). The judges behind the claims (:func:`outperforms`,
:func:`outperforms_everywhere`, :func:`grows_most`) are pure functions of the numbers.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Mapping, Sequence, Union

from workbench.experiments.verdicts import Verdict, better

__all__ = ["EachOf", "FirstCompleted", "Outperforms", "GrowsMost", "judge_claims", "cell_mean", "outperforms",
           "outperforms_everywhere", "grows_most"]

LABELS = {"mae_q": "MAE", "mse_q": "MSE", "mae_qd": "MAE", "mse_qd": "MSE"}


@dataclass(frozen=True)
class EachOf:
    """A role: one verdict per method of ``names`` the study ran, named under ``key`` in its row."""

    key: str
    names: tuple[str, ...]


@dataclass(frozen=True)
class FirstCompleted:
    """A role: the first method of ``names`` the study ran whose ``metric`` exists (not all runs
    diverged) in every condition of the study."""

    names: tuple[str, ...]
    metric: str = "mae_q"


Role = Union[str, EachOf, FirstCompleted]


@dataclass(frozen=True)
class Outperforms:
    """claim: ``winner`` is below every one of ``rivals`` on every metric of ``metrics`` in each
    of ``conditions`` (the ones the study ran). With one condition the reason lists every value
    (winner first), with several it lists the comparisons that fail."""

    claim: str
    winner: Role
    rivals: tuple[Role, ...]
    conditions: tuple[str, ...]
    metrics: tuple[str, ...] = ("mae_q", "mse_q")


@dataclass(frozen=True)
class GrowsMost:
    """claim: ``subject``'s ``metric`` grows most from the ``baseline`` condition to each of
    ``conditions`` — every one of ``rivals`` grows less (growth = metric(condition) /
    metric(baseline)); ``label`` names the metric in the reason."""

    claim: str
    subject: Role
    rivals: tuple[Role, ...]
    baseline: str
    conditions: tuple[str, ...]
    metric: str
    label: str


Claim = Union[Outperforms, GrowsMost]


# ---------------------------------------------------------------------------------------------- the judges
def outperforms(values: Mapping[str, Sequence[float | None]], winner: str, rivals: Sequence[str],
                metrics: Sequence[str]) -> Verdict:
    """``values[method]`` = the metrics of one condition; winner below every rival on each."""
    names = [winner, *rivals]
    if not rivals or any(v is None for m in names for v in values[m]):
        return Verdict.missing()
    holds = all(better(values[winner][i], values[r][i]) for r in rivals for i in range(len(metrics)))
    reason = "; ".join(f"{m}: " + ", ".join(f"{LABELS.get(k, k)} {v:.3g}" for k, v in zip(metrics, values[m]))
                       for m in names)
    return Verdict.check(holds, reason, **{m: list(values[m]) for m in names})


def outperforms_everywhere(values: Mapping[tuple[str, str, str], float | None], winner: str, rivals: Sequence[str],
                           conditions: Sequence[str], metrics: Sequence[str]) -> Verdict:
    """``values[(condition, metric, method)]``; winner below every rival on every metric in every condition."""
    failures, missing = [], False
    for c in conditions:
        for k in metrics:
            mine = values[(c, k, winner)]
            for r in rivals:
                theirs = values[(c, k, r)]
                if mine is None or theirs is None:
                    missing = True
                elif not better(mine, theirs):
                    failures.append(f"{c} {k}: {winner} {mine:.3g} vs {r} {theirs:.3g}")
    if missing or not conditions or not rivals:
        return Verdict.missing()
    return Verdict.check(not failures, "; ".join(failures) if failures else
                         f"{winner} below {', '.join(rivals)} on all {len(metrics)} metrics in {', '.join(conditions)}")


def grows_most(values: Mapping[tuple[str, str], float | None], subject: str, rivals: Sequence[str], baseline: str,
               conditions: Sequence[str], label: str) -> Verdict:
    """``values[(condition, method)]`` of one metric; every rival's growth from ``baseline`` to
    each condition is below the subject's."""
    growth, missing = {}, False
    for m in [subject, *rivals]:
        base = values[(baseline, m)]
        for c in conditions:
            v = values[(c, m)]
            if base is None or v is None or base <= 0:
                missing = True
            else:
                growth[(m, c)] = v / base
    if missing or not conditions or not rivals:
        return Verdict.missing()
    holds = all(better(growth[(f, c)], growth[(subject, c)]) for f in rivals for c in conditions)
    reason = "; ".join(f"{c}: " + ", ".join(f"{m} ×{growth[(m, c)]:.3g}" for m in [subject, *rivals])
                       for c in conditions)
    return Verdict.check(holds, f"{label} relative to {baseline} — " + reason)


# ---------------------------------------------------------------------------------------------- on a study
def cell_mean(summary: dict, err: str, cond: str, method: str, metric: str) -> float | None:
    """The mean over seeds of one cell of ``summary["aggregate"]`` (None: absent or all diverged)."""
    cell = summary["aggregate"].get(err, {}).get(cond, {}).get(method)
    if cell is None or cell["diverged"] == cell["runs"]:
        return None
    return cell[metric]["mean"]


def _roles(claim: Claim) -> list[Role]:
    return [claim.winner, *claim.rivals] if isinstance(claim, Outperforms) else [claim.subject, *claim.rivals]


def _resolve(role: Role, summary: dict, err: str, binding: Mapping[str, str]) -> str | None:
    """The method a role stands for in this study and error measure (None: not run)."""
    methods = summary["methods"]
    if isinstance(role, EachOf):
        return binding.get(role.key)
    if isinstance(role, FirstCompleted):
        return next((m for m in role.names if m in methods and all(
            cell_mean(summary, err, c, m, role.metric) is not None for c in summary["conditions"])), None)
    return role if role in methods else None


def _judge(claim: Claim, summary: dict, err: str, binding: Mapping[str, str]) -> Verdict | None:
    run = [c for c in claim.conditions if c in summary["conditions"]]
    if not run:
        return None  # the study ran none of its conditions: nothing to judge
    subject = _resolve(claim.winner if isinstance(claim, Outperforms) else claim.subject, summary, err, binding)
    rivals = [m for m in (_resolve(r, summary, err, binding) for r in claim.rivals) if m is not None]
    if subject is None:
        return Verdict.missing()
    if isinstance(claim, GrowsMost):
        values = {(c, m): cell_mean(summary, err, c, m, claim.metric)
                  for c in [claim.baseline, *run] for m in [subject, *rivals]}
        return grows_most(values, subject, rivals, claim.baseline, run, claim.label)
    if len(claim.conditions) == 1:
        values = {m: [cell_mean(summary, err, run[0], m, k) for k in claim.metrics] for m in [subject, *rivals]}
        return outperforms(values, subject, rivals, claim.metrics)
    values = {(c, k, m): cell_mean(summary, err, c, m, k) for c in run for k in claim.metrics
              for m in [subject, *rivals]}
    return outperforms_everywhere(values, subject, rivals, run, claim.metrics)


def judge_claims(claims: Sequence[Claim], summary: dict, error_measures: Sequence[str] = ("true", "estimate")
                 ) -> list[dict]:
    """Every claim judged on a study's summary (its "methods", "conditions" and "aggregate"), per
    error measure and per method of each :class:`EachOf` role (a claim without one: once per
    error measure), in that order; see the module docstring for the rows."""
    each = list(dict.fromkeys(r for c in claims for r in _roles(c) if isinstance(r, EachOf)))
    choices = [[(role.key, m) for m in summary["methods"] if m in role.names] for role in each]
    bindings = [dict(b) for b in itertools.product(*choices)]
    out = []
    for err in error_measures:
        for i, binding in enumerate(bindings):
            for claim in claims:
                roles = [r for r in _roles(claim) if isinstance(r, EachOf)]
                if not roles and i:
                    continue
                verdict = _judge(claim, summary, err, binding)
                if verdict is not None:
                    out.append({"claim": claim.claim, **{r.key: binding[r.key] for r in roles}, "error_on": err,
                                "holds": verdict.holds, "reason": verdict.reason})
    return out
