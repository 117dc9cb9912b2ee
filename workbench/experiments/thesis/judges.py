"""The judges of the thesis' claims: each a pure function of the numbers the runs measured
(read from the metric homes and the summaries by :mod:`.claims`), returning a
:class:`~workbench.experiments.verdicts.Verdict` whose reason says what was measured and whose
reading states the threshold that "much", "≈", "precise" … were read as. Testable on synthetic
numbers on both sides of each threshold.
"""
from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np

from workbench.experiments.verdicts import Verdict, better, close, over_readings, times_lower, within
from workbench.metrics.identification import peak_error, worst_relative_error

__all__ = ["toy_projection", "toy_final", "toy_cheaper", "toy_beta", "ik_simple", "ik_complex", "furuta_precise",
           "furuta_forces", "lugre_precise", "lugre_z", "scara_sets", "scara_alpha", "scara_du", "ik_rhc_rates",
           "ik_rhc_relaxed", "windup", "no_windup", "small_unaffected", "affine_helps", "affine_very_slow",
           "filters_claim", "pso_tracking", "pso_combinations", "r3_parameters", "r3_ranges"]


def _g(x: float | None) -> str:
    return "n/a" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.3g}"


def _vec(xs: Sequence[float]) -> str:
    return "[" + ", ".join(_g(float(x)) for x in xs) + "]"


# ---------------------------------------------------------------------------------------------- §2.1.1
def toy_projection(costs: Sequence[float]) -> Verdict:
    """f after the Newton–Raphson projection (sequential / single / G_β) ≈ 140: within (120, 160)."""
    return Verdict.check(all(within(c, 120, 160, closed=False) for c in costs),
                         f"f after the projection {' / '.join(_g(c) for c in costs)} (sequential / single / G_β)",
                         "Table 2.1 settings; start at the unconstrained minimum", costs=list(costs))


def toy_final(final: Sequence[float], max_violation: float, f_star: float,
              kkt: Sequence[tuple[float, float]]) -> Verdict:
    """Final f ≈ 50 (within 5 %) under the thesis' stop |G| ≤ ε; and, with the KKT test, (cost,
    violation) of every reduction at IPOPT's f* (1e-6 relative) and feasible (1e-6)."""
    thesis_rule = all(abs(c - 50) / 50 < 0.05 for c in final)
    kkt_rule = all(abs(c - f_star) <= 1e-6 * max(1, abs(f_star)) and v <= 1e-6 for c, v in kkt)
    ours = (f"final f {' / '.join(_g(c) for c in final)} at max|g| up to {_g(max_violation)} (thesis' stop |G| ≤ ε); "
            f"with the KKT test all three reach IPOPT's f* = {f_star:.6g} (violation ≤ 1e-6)")
    return over_readings({"stop at |G| ≤ ε (Table 2.1)": thesis_rule, "KKT termination": kkt_rule}, ours,
                         final=list(final), f_star=f_star)


def toy_cheaper(ratio: float) -> Verdict:
    """Time per iteration single / sequential below 1."""
    return Verdict.check(ratio < 1.0, f"time per iteration single / sequential = {ratio:.2f}",
                         "medians over rounds, one process (ratios, not absolute µs)", ratio=ratio)


def toy_beta(ratio: float) -> Verdict:
    """G_β's time per iteration over G's: "costlier" = slower by more than the margin (5 %)."""
    return Verdict.check(better(1.0, ratio), f"time per iteration G_β / G = {ratio:.2f}",
                         "costlier = more than 5 % slower", ratio=ratio)


# ---------------------------------------------------------------------------------------------- §2.2, §3.4
def ik_simple(low: float, high: float, steps: int) -> Verdict:
    """The position error range of the simple trajectory within ±0.5 mm."""
    return Verdict.check(max(abs(low), abs(high)) <= 0.5e-3,
                         f"position error {low * 1e3:.3g} … {high * 1e3:.3g} mm over {steps} steps",
                         "next-pose target (a reading); 'small' = within 0.5 mm", low=low, high=high)


def ik_complex(jumps: Sequence[Mapping[str, int]], steps: int) -> Verdict:
    """At least one joint-rate jump (:func:`workbench.metrics.ik.detect_jumps`) on the complex trajectory."""
    ours = f"{len(jumps)} joint-rate jumps over {steps} steps" + (
        f" (first at step {jumps[0]['step']}, joint {jumps[0]['joint']})" if jumps else "")
    return Verdict.check(bool(jumps), ours, "jump = a rate change 10× the joint's median change (our criterion)",
                         jumps=len(jumps))


def ik_rhc_rates(max_joint_rate: float, low: float, high: float) -> Verdict:
    """Joint rates "≈ ±10": the largest between 5 and 20 rad/s."""
    return Verdict.check(within(max_joint_rate, 5.0, 20.0),
                         f"max joint rate {_g(max_joint_rate)} rad/s, position error {low * 1e3:.3g} … {high * 1e3:.3g} mm",
                         "'≈ ±10' = between 5 and 20", max_joint_rate=max_joint_rate)


def ik_rhc_relaxed(basic_rate: float, basic_range: Sequence[float], relaxed_rate: float,
                   relaxed_range: Sequence[float]) -> Verdict:
    """The relaxed setting: smaller joint rates and a larger position error than the basic one."""
    eb, ex = max(abs(v) for v in basic_range), max(abs(v) for v in relaxed_range)
    return Verdict.check(relaxed_rate < basic_rate and ex > eb,
                         f"basic: rate {_g(basic_rate)}, error {eb * 1e3:.3g} mm; relaxed: rate {_g(relaxed_rate)}, "
                         f"error {ex * 1e3:.3g} mm", "fast motion, Table 3.6", basic_rate=basic_rate,
                         relaxed_rate=relaxed_rate)


# ---------------------------------------------------------------------------------------------- §3.3 closed loops
def furuta_precise(rms: Mapping[str, tuple[Sequence[float], Sequence[float]]]) -> Verdict:
    """Per reading (the penalty C_F): (adaptive, non-adaptive) RMS(q^O − q); "precise" = 10× below
    the non-adaptive CTC on every joint."""
    out, parts = {}, []
    for label, (a, n) in rms.items():
        a, n = np.asarray(a, float), np.asarray(n, float)
        out[label] = bool(np.all(times_lower(a, n, 10)))
        still = " (trivially: the penalised optimum applies no force, q^O stays at rest)" if not np.any(n) else ""
        parts.append(f"{label}: RMS(q^O − q) adaptive {_vec(a)} vs non-adaptive {_vec(n)} rad{still}")
    return over_readings(out, "; ".join(parts), " (precise = 10× below the non-adaptive CTC)")


def furuta_forces(forces: Mapping[str, tuple[Sequence[float], Sequence[float]]]) -> Verdict:
    """Per reading: (max |F| exerted, max |F| of the optimisation); "much smaller" = ratio ≤ 0.55."""
    out, parts = {}, []
    for label, (exerted, optimized) in forces.items():
        exerted, optimized = np.asarray(exerted, float), np.asarray(optimized, float)
        ratio = exerted / np.where(optimized > 0, optimized, np.nan)
        out[label] = bool(np.all(np.isfinite(ratio)) and np.all(ratio <= 0.55))
        what = f"ratio {_vec(ratio)}" if np.all(np.isfinite(ratio)) else "no optimised force to compare with"
        parts.append(f"{label}: max|F| exerted {_vec(exerted)} vs optimisation {_vec(optimized)} N·m ({what})")
    return over_readings(out, "; ".join(parts) + " — the tracking model is ×0.5 and the optimisation's ×2 of the "
                         "exact masses", " (much smaller = at most about half, ratio ≤ 0.55)")


def lugre_precise(adaptive: Sequence[float], non_adaptive: Sequence[float]) -> Verdict:
    """RMS(q^O − q) adaptive 10× below the non-adaptive CTC on every joint, despite LuGre friction."""
    a, n = np.asarray(adaptive, float), np.asarray(non_adaptive, float)
    return Verdict.check(bool(np.all(times_lower(a, n, 10))), f"RMS(q^O − q) adaptive {_vec(a)} vs non-adaptive "
                         f"{_vec(n)} rad", "LuGre on both joints (Table 3.3); precise = 10× below the non-adaptive CTC")


def lugre_z(low: float, high: float) -> Verdict:
    """Stick-slip visible in the LuGre state z: it changes sign."""
    return Verdict.check(low < 0 < high, f"z ranges {low:.3g} … {high:.3g} (sign changes with the sliding "
                         "direction: hysteresis)", "'visible' = z changes sign; the friction figure shows the loop",
                         low=low, high=high)


def scara_sets(set_1: Sequence[float], set_2: Sequence[float]) -> Verdict:
    """RMS(q^O − q) of set 2 within 20 % of set 1's on every joint."""
    a, b = np.asarray(set_1, float), np.asarray(set_2, float)
    return Verdict.check(all(close(x, y, 0.2) for x, y in zip(a, b)), f"RMS(q^O − q) set 1 {_vec(a)} vs set 2 {_vec(b)}",
                         "≈ = within 20 % per joint; set 2 runs the same simulated time")


def scara_alpha(median_1e_2: float, median_1e_1: float, max_dq: float) -> Verdict:
    """Median solve time with α_min 1e-2 over that with 1e-1: "much cheaper" = 2× or more."""
    ratio = median_1e_2 / median_1e_1 if median_1e_1 else float("nan")
    return Verdict.check(ratio >= 2.0, f"median solve α_min 1e-2: {median_1e_2 * 1e3:.3g} ms, α_min 1e-1: "
                         f"{median_1e_1 * 1e3:.3g} ms (ratio {ratio:.2f}); max |Δq^O| between the two runs {max_dq:.2g} rad",
                         "α_min read as gradient-newton's step_stop; 'much cheaper' = 2× or more", ratio=ratio)


def scara_du(rms_495: Sequence[float], rms_500: Sequence[float]) -> Verdict:
    """RMS(q^N − q^O) summed over the joints: Δ_u = 500 at most half of Δ_u = 495's."""
    d495, d500 = np.asarray(rms_495, float), np.asarray(rms_500, float)
    return Verdict.check(float(np.sum(d495)) > 2 * float(np.sum(d500)), f"RMS(q^N − q^O) Δ_u 495 {_vec(d495)} vs 500 "
                         f"{_vec(d500)}", "α_min 0.1 (§3.3.2 II/III), (3.33) as printed; 'far less' = half or less, "
                         "summed over joints")


def windup(integral_on: float, integral_off: float, deformed_on: float, deformed_off: float) -> Verdict:
    """Windup without the scheme: max |e_Int| over 5× its clamp 0.05 and max |q̈^Def| 10× the scheme's."""
    return Verdict.check(integral_off > 5 * 0.05 and deformed_off > 10 * deformed_on,
                         f"big amplitude: max|e_Int| {_g(integral_off)} without the scheme vs {_g(integral_on)} with; "
                         f"max|q̈^Def| {_g(deformed_off)} vs {_g(deformed_on)}",
                         "ω = 5 rad/s (a reading); windup = e_Int 5× its clamp and q̈^Def 10× the scheme's")


def no_windup(with_scheme: float, without: float) -> Verdict:
    """RMS(q^N − q) with the anti-windup scheme below that without it, at big amplitude."""
    return Verdict.check(with_scheme < without, f"big amplitude: RMS(q^N − q) {with_scheme:.3g} m with the scheme vs "
                         f"{without:.3g} m without", "ω = 5 rad/s (a reading)")


def small_unaffected(with_scheme: float, without: float) -> Verdict:
    """At small amplitude the RMS(q^N − q) with the scheme within 20 % of that without."""
    return Verdict.check(abs(with_scheme - without) <= 0.2 * without,
                         f"small amplitude: RMS(q^N − q) {with_scheme:.3g} m with the scheme vs {without:.3g} m without",
                         "unaffected = within 20 %; σ(x) = x/(1+|x|) in the limits")


# ---------------------------------------------------------------------------------------------- chapter 4
def affine_helps(adaptive_better: Mapping[str, bool]) -> Verdict:
    """Every (condition, motion fast/slow) verdict of the study: the adaptive controller better."""
    ok = {k: bool(v) for k, v in adaptive_better.items()}
    return Verdict.check(bool(ok) and all(ok.values()),
                         "; ".join(f"{k}: {'adaptive better' if v else 'not better'}" for k, v in ok.items()),
                         "MAE and MSE of the true position error, 5 % margin; motions fast/slow = ω 2 / 0.5 rad/s "
                         "(readings)")


def affine_very_slow(pid_better: Mapping[str, bool]) -> Verdict:
    """Per very-slow condition (a reading each): plain PID better than the adaptive controller."""
    out = {k: bool(v) for k, v in pid_better.items()}
    return over_readings(out, "; ".join(f"{k}: {'PID better' if v else 'PID not better'}" for k, v in out.items()),
                         "; very slow = ω 0.05 rad/s (a reading)")


def filters_claim(verdicts: Sequence[Mapping]) -> Verdict:
    """One of the study's claims over its UKF configurations (each a reading): the study's
    verdicts on the true state ({"ukf", "holds", "reason"}); none decided: missing."""
    out = {v["ukf"]: bool(v["holds"]) for v in verdicts if v["holds"] is not None}
    if not out:
        return Verdict.missing("missing runs")
    verdict = over_readings(out, "; ".join(f"{v['ukf']}: {v['reason']}" for v in verdicts)[:400])
    return verdict.with_reading("UKF configuration — " + verdict.reading)


# ---------------------------------------------------------------------------------------------- chapter 5
def pso_tracking(error_range: Sequence[float] | None, settle: float) -> Verdict:
    """The online run's q^N − q after ``settle`` within ±0.05 m (None: the run stopped)."""
    ours = "stopped" if error_range is None else f"q^N − q in {error_range[0]:.3g} … {error_range[1]:.3g} m after {settle:g} s"
    peak = peak_error(None if error_range is None else [error_range])
    return Verdict.check(peak is not None and peak <= 0.05, ours, "sinusoid, shift 0 (readings)", peak=peak)


def pso_combinations(combinations: Mapping[str, float], parameters: Mapping[str, float]) -> Verdict:
    """Relative errors: every combination within 10 %, some individual parameter not."""
    worst_c, worst_p = worst_relative_error(combinations), worst_relative_error(parameters)
    return Verdict.check(worst_c <= 0.1 and worst_p > 0.1, f"worst relative error: combinations {worst_c:.2g}, "
                         f"individual parameters {worst_p:.2g}", "identified = within 10 %; combinations k/m, b/m, "
                         "a²b/m, 1/m of (5.1a)", worst_combination=worst_c, worst_parameter=worst_p)


def r3_parameters(relative_errors: Mapping[str, float]) -> Verdict:
    """'Almost exactly' identified: every relative error within 1 %."""
    return Verdict.check(worst_relative_error(relative_errors) <= 0.01,
                         ", ".join(f"{k} {v:+.2%}" for k, v in relative_errors.items()),
                         "'almost exactly' = every parameter within 1 %")


def r3_ranges(ranges: Mapping[str, Sequence[Sequence[float]] | None]) -> Verdict:
    """Peak |q^N − q| of the identification run, the non-adaptive and the adaptive CTC (identified
    model): the adaptive one below the non-adaptive one."""
    p = {k: peak_error(ranges[k]) for k in ("identification", "ctc_identified", "adaptive_ctc_identified")}
    ok = None not in p.values() and p["adaptive_ctc_identified"] < p["ctc_identified"]
    return Verdict.check(ok, f"max |q^N − q|: identification {_g(p['identification'])}, non-adaptive CTC "
                         f"{_g(p['ctc_identified'])}, adaptive CTC {_g(p['adaptive_ctc_identified'])} rad",
                         "judged on the ordering (adaptive CTC below non-adaptive); magnitudes depend on the teaching "
                         "trajectory, which the thesis gives only in figures", **p)
