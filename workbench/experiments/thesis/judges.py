"""The judges of the thesis' claims: pure functions of measured numbers returning a
:class:`~workbench.experiments.verdicts.Verdict` whose reason says what was measured.

A reading's verdict (one row of ``workbench reproduce``) is one of

* :data:`HOLDS` / :data:`FAILS` — the claim, read as the row states it, is / is not what the numbers show;
* :data:`NOT_TESTABLE` ("not testable as set up") — the setup cannot show the effect (the reason
  says why) and the thesis gives no way to make it show.

:data:`DEPENDS` ("depends on reading") is only a claim's verdict over its readings, some holding
and some not (:func:`claim_outcome`); one reading's row never carries it. A run that failed or a
judge that could not read its numbers is :data:`MISSING` (the row reads "fails", its reason says why).

Every threshold is an argument with its default stated in the docstring; the claims
(:mod:`.claims`) fix them before the runs and quote the passage each reads. "Better" is the margin
rule stated once (:func:`workbench.experiments.verdicts.better`: a difference under 5 % is a tie).
Nothing here reads a result object, so every judge is tested on synthetic numbers on both sides
of its threshold (tests/test_thesis_judges.py).
"""
from __future__ import annotations

import math
from typing import Iterable, Mapping, Sequence

import numpy as np

from workbench.experiments.verdicts import (DEPENDS, FAILS, HOLDS, MARGIN, MISSING, NOT_TESTABLE, Verdict, better,
                                            close, within as in_band)

__all__ = ["HOLDS", "FAILS", "DEPENDS", "MISSING", "NOT_TESTABLE", "Verdict", "claim_outcome", "all_of", "within",
           "below", "above", "ratio_at_least", "each_at_most_fraction", "comparable", "jump_at_lower_limit", "windup",
           "bounded_by_limits", "distortion_by_threshold", "better_everywhere", "deformation_little", "ordering", "g"]


def g(x) -> str:
    """A number for a reason text (3 significant digits; n/a for None/NaN)."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    return f"{float(x):.3g}"


def _vec(xs) -> str:
    return "[" + ", ".join(g(float(x)) for x in np.ravel(xs)) + "]"


def claim_outcome(outcomes: Mapping[str, str] | Iterable[str]) -> str:
    """A claim's verdict over its readings' outcomes: the common one where they agree;
    :data:`DEPENDS` where some hold and some fail; readings that are not testable (or missing)
    are left out, and all of them not testable gives :data:`NOT_TESTABLE`."""
    values = list(outcomes.values()) if isinstance(outcomes, Mapping) else list(outcomes)
    testable = [v for v in values if v not in (NOT_TESTABLE, MISSING)]
    if not testable:
        return NOT_TESTABLE
    if all(v == HOLDS for v in testable):
        return HOLDS
    if all(v == FAILS for v in testable):
        return FAILS
    return DEPENDS


def all_of(parts: Iterable[Verdict]) -> Verdict:
    """Several conditions of one reading (their reasons joined): not testable if any is (missing
    if any is missing), else holds only if all hold. Unlike
    :func:`workbench.experiments.verdicts.all_hold`, a part that cannot show the effect keeps
    "not testable" rather than becoming "missing"."""
    parts = list(parts)
    if not parts:
        raise ValueError("all_of: no judgements")
    reason = "; ".join(p.reason for p in parts)
    for outcome in (NOT_TESTABLE, MISSING):
        if any(p.outcome == outcome for p in parts):
            return Verdict(outcome, reason)
    return Verdict.check(all(p.outcome == HOLDS for p in parts), reason)


def within(values: Sequence[float], low: float, high: float, what: str) -> Verdict:
    """Every value in [low, high]."""
    vals = np.atleast_1d(np.asarray(values, float))
    ok = bool(vals.size) and all(in_band(float(v), low, high) for v in vals)
    return Verdict.check(ok, f"{what} {_vec(vals)} {'within' if ok else 'not all within'} [{g(low)}, {g(high)}]")


def below(value: float, limit: float, what: str, strict: bool = True) -> Verdict:
    """value < limit (≤ with ``strict=False``)."""
    ok = value < limit if strict else value <= limit
    return Verdict.check(bool(ok) and math.isfinite(value),
                         f"{what} {g(value)} {'<' if strict else '≤'} {g(limit)}: {'yes' if ok else 'no'}")


def above(value: float, limit: float, what: str) -> Verdict:
    """value > limit."""
    ok = math.isfinite(value) and value > limit
    return Verdict.check(ok, f"{what} {g(value)} > {g(limit)}: {'yes' if ok else 'no'}")


def ratio_at_least(numerator: float, denominator: float, factor: float, what: str) -> Verdict:
    """numerator / denominator ≥ factor (e.g. "much cheaper" = the slow one's time 2× or more)."""
    ratio = numerator / denominator if denominator > 0 else float("nan")
    ok = math.isfinite(ratio) and ratio >= factor
    return Verdict.check(ok, f"{what} ratio {g(ratio)} (needs ≥ {g(factor)})")


def each_at_most_fraction(values: Sequence[float], references: Sequence[float], fraction: float,
                          what: str) -> Verdict:
    """Every values[i] ≤ fraction × references[i] (e.g. adaptive error 10× below the non-adaptive:
    fraction 0.1)."""
    v, r = np.asarray(values, float).ravel(), np.asarray(references, float).ravel()
    if v.shape != r.shape or not v.size:
        raise ValueError(f"{what}: {v.size} values against {r.size} references")
    if not np.any(r > 0):
        return Verdict.not_testable(f"{what} {_vec(v)} vs {_vec(r)}: the reference is zero, nothing to compare")
    ok = bool(np.all(np.isfinite(v)) and np.all(v <= fraction * r))
    return Verdict.check(ok, f"{what} {_vec(v)} vs {_vec(r)} ({'each' if ok else 'not each'} ≤ {g(fraction)}×)")


def comparable(a: Sequence[float], b: Sequence[float], rel: float, what: str) -> Verdict:
    """|a − b| ≤ rel·b component by component (≈; b > 0 the reference, :func:`~workbench.experiments.verdicts.close`)."""
    a, b = np.asarray(a, float).ravel(), np.asarray(b, float).ravel()
    if a.shape != b.shape or not a.size:
        raise ValueError(f"{what}: {a.size} values against {b.size}")
    dev = np.abs(a - b) / np.maximum(np.abs(b), 1e-300)
    ok = all(close(float(y), float(x), rel) for x, y in zip(a, b))
    return Verdict.check(ok, f"{what}: largest relative difference {g(float(dev.max()))} (≈ needs ≤ {g(rel)})")


def jump_at_lower_limit(events: Sequence[Mapping], jumps: Sequence[Mapping], window: int = 3) -> Verdict:
    """§2.2.3: a rate jump "when the realized trajectory for any joint hits the lower permitted
    limits". events: {"step", "joint", "limit"} where a realized joint left its safe range;
    jumps: {"step", "joint"} of the rate-jump criterion. Holds if some jump (any joint: the
    jumps of Figs. 2.17/2.18 show in every joint's rate) lies within ``window`` steps after a
    lower-limit event; not testable if no joint reaches a lower limit."""
    lower = [e for e in events if e["limit"] == "lower"]
    if not lower:
        return Verdict.not_testable("no joint of the realized trajectory reaches its lower limit")
    hits = [(e, j) for e in lower for j in jumps if 0 <= j["step"] - e["step"] <= window]
    where = ", ".join(f"joint {e['joint']} at step {e['step']}" for e in lower)
    if hits:
        e, j = hits[0]
        return Verdict(HOLDS, f"lower-limit events: {where}; rate jump at step {j['step']} (joint {j['joint']}) "
                              f"within {window} steps of joint {e['joint']}'s")
    return Verdict(FAILS, f"lower-limit events: {where}; no rate jump within {window} steps after any of them")


def windup(e_int_peak: float, e_int_max: float, deformation_peak: float, qdd_max: float,
           factor: float = 5.0) -> Verdict:
    """§3.5 windup without the scheme: the integrated error runs beyond ``factor`` × the scheme's
    clamp e_int,max and the deformed acceleration beyond the scheme's limit q̈_max (the limits the
    scheme would impose are the yardstick)."""
    ok = e_int_peak >= factor * e_int_max and deformation_peak > qdd_max
    return Verdict.check(ok, f"max|e_Int| {g(e_int_peak)} vs {g(factor)}×e_int,max = {g(factor * e_int_max)}; "
                             f"max|q̈^Def| {g(deformation_peak)} vs q̈_max {g(qdd_max)}")


def bounded_by_limits(e_int_peak: float, e_int_max: float, deformation_peak: float, qdd_max: float,
                      force_peak: float, Q_max: float, what: str = "q̈^Def") -> Verdict:
    """§3.5: "the integrated error term cannot diverge, the adaptive deformation cannot diverge,
    and the controller's drive is not overloaded" — each within the scheme's limit (1e-9
    relative slack for rounding)."""
    tol = 1 + 1e-9
    checks = ((e_int_peak, e_int_max, "max|e_Int|", "e_int,max"), (deformation_peak, qdd_max, f"max|{what}|", "q̈_max"),
              (force_peak, Q_max, "max|Q exerted|", "Q_max"))
    ok = all(v <= lim * tol for v, lim, _, _ in checks)
    return Verdict.check(ok, "; ".join(f"{a} {g(v)} {'≤' if v <= lim * tol else '>'} {b} {g(lim)}"
                                       for v, lim, a, b in checks))


def distortion_by_threshold(free: Sequence[float], low: Sequence[float], high: Sequence[float],
                            scale: Sequence[float], considerable: float = 0.01,
                            far_less: float = 0.5) -> Verdict:
    """§3.3.2 III per joint: Δ_u = 495 "considerably corrupted the optimized trajectory" — its
    RMS(q^N − q^O) ``low`` at least ``considerable`` × the joint's nominal RMS ``scale`` and
    above the unpenalised optimisation's own ``free`` — and with 500 it "suffered far fewer
    distortions": ``high`` ≤ ``far_less`` × ``low``. Holds if every joint shows both."""
    f, lo, hi, sc = (np.asarray(x, float).ravel() for x in (free, low, high, scale))
    if not (f.shape == lo.shape == hi.shape == sc.shape) or not f.size:
        raise ValueError("distortion_by_threshold: one value per joint in each of free, low, high, scale")
    parts, ok = [], True
    for j in range(f.size):
        cons = lo[j] >= considerable * sc[j] and lo[j] > f[j]
        less = hi[j] <= far_less * lo[j]
        ok = ok and cons and less
        parts.append(f"joint {j + 1}: 495 {g(lo[j])} ({'considerable' if cons else 'not considerable'} against "
                     f"{g(considerable)}×{g(sc[j])} and the unpenalised {g(f[j])}), 500 {g(hi[j])} "
                     f"({'far less' if less else 'not far less'})")
    return Verdict.check(ok, "; ".join(parts))


def better_everywhere(winner: Mapping[str, float], rivals: Mapping[str, Mapping[str, float]],
                      margin: float = MARGIN) -> Verdict:
    """``winner`` below every rival on every metric by more than ``margin`` (the margin rule,
    :func:`~workbench.experiments.verdicts.better`: under 5 % is a tie, not a verdict). winner: metric → value; rivals: name → metric → value.
    Not testable where a value is missing (a run absent or diverged)."""
    missing = [k for k, v in winner.items() if v is None] + [f"{r}:{k}" for r, vs in rivals.items()
                                                              for k, v in vs.items() if v is None]
    if missing or not rivals or not winner:
        return Verdict.not_testable(f"missing runs ({', '.join(missing) or 'no rivals'})")
    losses = [f"{k}: {g(winner[k])} vs {r} {g(v[k])}" for r, v in rivals.items() for k in winner
              if not better(winner[k], v[k], margin=margin)]
    if losses:
        return Verdict(FAILS, "not below: " + "; ".join(losses))
    return Verdict(HOLDS, f"below {', '.join(rivals)} on {', '.join(winner)} by more than {g((margin - 1) * 100)} %")


def deformation_little(with_identification: Sequence[float], initial_model: Sequence[float],
                       fraction: float = 0.5) -> Verdict:
    """§5.1.2: "only little extent of adaptive deformation was necessary" with the identified
    model — per seed the relative deformation RMS(q̈^Def − q̈^Des)/RMS(q̈^Des) after the transient
    with online identification against the same controller on the initial approximate model;
    holds if the median over seeds of their ratio is ≤ ``fraction``."""
    a, b = np.asarray(with_identification, float).ravel(), np.asarray(initial_model, float).ravel()
    if a.shape != b.shape or not a.size:
        raise ValueError("deformation_little: one value per seed in each")
    if not (np.all(np.isfinite(a)) and np.all(b > 0)):
        return Verdict.not_testable("a run stopped or needed no deformation at all")
    ratio = float(np.median(a / b))
    return Verdict.check(ratio <= fraction, f"relative deformation with identification {_vec(a)} vs initial model "
                                            f"{_vec(b)}; median ratio {g(ratio)} (little needs ≤ {g(fraction)})")


def ordering(smaller: float | None, larger: float | None, what: str) -> Verdict:
    """smaller < larger (None: a run stopped, not testable)."""
    if smaller is None or larger is None:
        return Verdict.not_testable(f"{what}: a run stopped")
    return Verdict.check(smaller < larger, f"{what}: {g(smaller)} {'<' if smaller < larger else '≥'} {g(larger)}")
