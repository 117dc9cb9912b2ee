"""The judges of the thesis' claims: pure functions of measured numbers returning
``(verdict, reason)``.

A verdict is one of :data:`VERDICTS`:

* ``"holds"`` / ``"fails"`` — the claim, read as the row states it, is / is not what the numbers show;
* ``"not testable as set up"`` — the setup cannot show the effect (the reason says why) and the
  thesis gives no way to make it show;
* ``"depends on reading"`` — only for a claim judged under several readings of an ambiguous
  setup, some holding and some not (:func:`over_readings`); one reading's row never carries it.

Every threshold is an argument with its default stated in the docstring; the claims
(:mod:`.claims`) fix them before the runs and quote the passage each reads. Nothing here reads a
result object, so every judge is tested on synthetic numbers on both sides of its threshold
(tests/test_thesis_judges.py).
"""
from __future__ import annotations

import math
from typing import Iterable, Mapping, Sequence

import numpy as np

__all__ = ["HOLDS", "FAILS", "DEPENDS", "NOT_TESTABLE", "VERDICTS", "Judgement", "verdict_of", "over_readings",
           "all_of", "within", "below", "above", "ratio_at_least", "each_at_most_fraction", "comparable",
           "jump_at_lower_limit", "windup", "bounded_by_limits", "distortion_by_threshold", "better_everywhere",
           "deformation_little", "ordering", "g"]

HOLDS, FAILS, DEPENDS, NOT_TESTABLE = "holds", "fails", "depends on reading", "not testable as set up"
VERDICTS = (HOLDS, FAILS, DEPENDS, NOT_TESTABLE)
Judgement = tuple[str, str]


def g(x) -> str:
    """A number for a reason text (3 significant digits; n/a for None/NaN)."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    return f"{float(x):.3g}"


def _vec(xs) -> str:
    return "[" + ", ".join(g(float(x)) for x in np.ravel(xs)) + "]"


def verdict_of(ok: bool) -> str:
    return HOLDS if ok else FAILS


def over_readings(verdicts: Mapping[str, str]) -> str:
    """The claim's verdict over its readings: the common verdict where they agree; "depends on
    reading" where some hold and some fail; readings that are not testable are left out (all
    of them not testable: "not testable as set up")."""
    testable = [v for v in verdicts.values() if v != NOT_TESTABLE]
    if not testable:
        return NOT_TESTABLE
    if all(v == HOLDS for v in testable):
        return HOLDS
    if all(v == FAILS for v in testable):
        return FAILS
    return DEPENDS


def all_of(parts: Iterable[Judgement]) -> Judgement:
    """Several conditions of one reading: not testable if any is, else holds only if all hold."""
    parts = list(parts)
    if not parts:
        raise ValueError("all_of: no judgements")
    reason = "; ".join(r for _, r in parts)
    if any(v == NOT_TESTABLE for v, _ in parts):
        return NOT_TESTABLE, reason
    return verdict_of(all(v == HOLDS for v, _ in parts)), reason


def within(values: Sequence[float], low: float, high: float, what: str) -> Judgement:
    """Every value in [low, high]."""
    vals = np.atleast_1d(np.asarray(values, float))
    ok = bool(vals.size) and bool(np.all((vals >= low) & (vals <= high)))
    return verdict_of(ok), f"{what} {_vec(vals)} {'within' if ok else 'not all within'} [{g(low)}, {g(high)}]"


def below(value: float, limit: float, what: str, strict: bool = True) -> Judgement:
    """value < limit (≤ with ``strict=False``)."""
    ok = value < limit if strict else value <= limit
    return verdict_of(bool(ok) and math.isfinite(value)), f"{what} {g(value)} {'<' if strict else '≤'} {g(limit)}: " \
                                                         f"{'yes' if ok else 'no'}"


def above(value: float, limit: float, what: str) -> Judgement:
    """value > limit."""
    ok = math.isfinite(value) and value > limit
    return verdict_of(ok), f"{what} {g(value)} > {g(limit)}: {'yes' if ok else 'no'}"


def ratio_at_least(numerator: float, denominator: float, factor: float, what: str) -> Judgement:
    """numerator / denominator ≥ factor (e.g. "much cheaper" = the slow one's time 2× or more)."""
    ratio = numerator / denominator if denominator > 0 else float("nan")
    ok = math.isfinite(ratio) and ratio >= factor
    return verdict_of(ok), f"{what} ratio {g(ratio)} (needs ≥ {g(factor)})"


def each_at_most_fraction(values: Sequence[float], references: Sequence[float], fraction: float,
                          what: str) -> Judgement:
    """Every values[i] ≤ fraction × references[i] (e.g. adaptive error 10× below the non-adaptive:
    fraction 0.1)."""
    v, r = np.asarray(values, float).ravel(), np.asarray(references, float).ravel()
    if v.shape != r.shape or not v.size:
        raise ValueError(f"{what}: {v.size} values against {r.size} references")
    if not np.any(r > 0):
        return NOT_TESTABLE, f"{what} {_vec(v)} vs {_vec(r)}: the reference is zero, nothing to compare"
    ok = bool(np.all(np.isfinite(v)) and np.all(v <= fraction * r))
    return verdict_of(ok), f"{what} {_vec(v)} vs {_vec(r)} ({'each' if ok else 'not each'} ≤ {g(fraction)}×)"


def comparable(a: Sequence[float], b: Sequence[float], rel: float, what: str) -> Judgement:
    """|a − b| ≤ rel·|b| component by component (≈)."""
    a, b = np.asarray(a, float).ravel(), np.asarray(b, float).ravel()
    if a.shape != b.shape or not a.size:
        raise ValueError(f"{what}: {a.size} values against {b.size}")
    dev = np.abs(a - b) / np.maximum(np.abs(b), 1e-300)
    ok = bool(np.all(dev <= rel))
    return verdict_of(ok), f"{what}: largest relative difference {g(float(dev.max()))} (≈ needs ≤ {g(rel)})"


def jump_at_lower_limit(events: Sequence[Mapping], jumps: Sequence[Mapping], window: int = 3) -> Judgement:
    """§2.2.3: a rate jump "when the realized trajectory for any joint hits the lower permitted
    limits". events: {"step", "joint", "limit"} where a realized joint left its safe range;
    jumps: {"step", "joint"} of the rate-jump criterion. Holds if some jump (any joint: the
    jumps of Figs. 2.17/2.18 show in every joint's rate) lies within ``window`` steps after a
    lower-limit event; not testable if no joint reaches a lower limit."""
    lower = [e for e in events if e["limit"] == "lower"]
    if not lower:
        return NOT_TESTABLE, "no joint of the realized trajectory reaches its lower limit"
    hits = [(e, j) for e in lower for j in jumps if 0 <= j["step"] - e["step"] <= window]
    where = ", ".join(f"joint {e['joint']} at step {e['step']}" for e in lower)
    if hits:
        e, j = hits[0]
        return HOLDS, (f"lower-limit events: {where}; rate jump at step {j['step']} (joint {j['joint']}) "
                       f"within {window} steps of joint {e['joint']}'s")
    return FAILS, f"lower-limit events: {where}; no rate jump within {window} steps after any of them"


def windup(e_int_peak: float, e_int_max: float, deformation_peak: float, qdd_max: float,
           factor: float = 5.0) -> Judgement:
    """§3.5 windup without the scheme: the integrated error runs beyond ``factor`` × the scheme's
    clamp e_int,max and the deformed acceleration beyond the scheme's limit q̈_max (the limits the
    scheme would impose are the yardstick)."""
    ok = e_int_peak >= factor * e_int_max and deformation_peak > qdd_max
    return verdict_of(ok), (f"max|e_Int| {g(e_int_peak)} vs {g(factor)}×e_int,max = {g(factor * e_int_max)}; "
                            f"max|q̈^Def| {g(deformation_peak)} vs q̈_max {g(qdd_max)}")


def bounded_by_limits(e_int_peak: float, e_int_max: float, deformation_peak: float, qdd_max: float,
                      force_peak: float, Q_max: float, what: str = "q̈^Def") -> Judgement:
    """§3.5: "the integrated error term cannot diverge, the adaptive deformation cannot diverge,
    and the controller's drive is not overloaded" — each within the scheme's limit (1e-9
    relative slack for rounding)."""
    tol = 1 + 1e-9
    checks = ((e_int_peak, e_int_max, "max|e_Int|", "e_int,max"), (deformation_peak, qdd_max, f"max|{what}|", "q̈_max"),
              (force_peak, Q_max, "max|Q exerted|", "Q_max"))
    ok = all(v <= lim * tol for v, lim, _, _ in checks)
    return verdict_of(ok), "; ".join(f"{a} {g(v)} {'≤' if v <= lim * tol else '>'} {b} {g(lim)}"
                                     for v, lim, a, b in checks)


def distortion_by_threshold(free: Sequence[float], low: Sequence[float], high: Sequence[float],
                            scale: Sequence[float], considerable: float = 0.01,
                            far_less: float = 0.5) -> Judgement:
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
    return verdict_of(ok), "; ".join(parts)


def better_everywhere(winner: Mapping[str, float], rivals: Mapping[str, Mapping[str, float]],
                      margin: float = 1.05) -> Judgement:
    """``winner`` below every rival on every metric by more than ``margin`` (5 %: smaller
    differences are ties, not verdicts). winner: metric → value; rivals: name → metric → value.
    Not testable where a value is missing (a run absent or diverged)."""
    missing = [k for k, v in winner.items() if v is None] + [f"{r}:{k}" for r, vs in rivals.items()
                                                              for k, v in vs.items() if v is None]
    if missing or not rivals or not winner:
        return NOT_TESTABLE, f"missing runs ({', '.join(missing) or 'no rivals'})"
    losses = [f"{k}: {g(winner[k])} vs {r} {g(v[k])}" for r, v in rivals.items() for k in winner
              if not winner[k] * margin < v[k]]
    if losses:
        return FAILS, "not below: " + "; ".join(losses)
    return HOLDS, f"below {', '.join(rivals)} on {', '.join(winner)} by more than {g((margin - 1) * 100)} %"


def deformation_little(with_identification: Sequence[float], initial_model: Sequence[float],
                       fraction: float = 0.5) -> Judgement:
    """§5.1.2: "only little extent of adaptive deformation was necessary" with the identified
    model — per seed the relative deformation RMS(q̈^Def − q̈^Des)/RMS(q̈^Des) after the transient
    with online identification against the same controller on the initial approximate model;
    holds if the median over seeds of their ratio is ≤ ``fraction``."""
    a, b = np.asarray(with_identification, float).ravel(), np.asarray(initial_model, float).ravel()
    if a.shape != b.shape or not a.size:
        raise ValueError("deformation_little: one value per seed in each")
    if not (np.all(np.isfinite(a)) and np.all(b > 0)):
        return NOT_TESTABLE, "a run stopped or needed no deformation at all"
    ratio = float(np.median(a / b))
    return verdict_of(ratio <= fraction), (f"relative deformation with identification {_vec(a)} vs initial model "
                                           f"{_vec(b)}; median ratio {g(ratio)} (little needs ≤ {g(fraction)})")


def ordering(smaller: float | None, larger: float | None, what: str) -> Judgement:
    """smaller < larger (None: a run stopped, not testable)."""
    if smaller is None or larger is None:
        return NOT_TESTABLE, f"{what}: a run stopped"
    return verdict_of(smaller < larger), f"{what}: {g(smaller)} {'<' if smaller < larger else '≥'} {g(larger)}"
