"""The thesis' claims, one :class:`Claim` each, and the runs that measure them (:data:`RUNS`).

Every outcome the thesis reports for its experiments (../shared/EXPERIMENTS.md) is a claim: the
experiment, the claim in words, what the thesis reports, the keys of the runs that measure it
and a ``judge`` that turns their results into what the workbench measures, a verdict —
``"holds"``, ``"fails"`` or ``"depends on reading"`` (the claim holds under one named reading of
an ambiguous setup and not under another) — and the reading. The thresholds ("much", "≈",
"precise") are stated in each judge's reading. Run sizes: ``full`` the thesis' setups, ``quick``
shortened runs, ``tiny`` the smallest that still exercises every judge (the tests).
:mod:`workbench.experiments.thesis.reproduce` runs them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np

__all__ = ["Claim", "Run", "RUNS", "CLAIMS", "SIZES", "VERDICTS"]

SIZES = ("tiny", "quick", "full")
VERDICTS = ("holds", "fails", "depends on reading")


@dataclass(frozen=True)
class Run:
    """One run some claims need: an experiment (or a study) with options per size."""

    kind: str  # "experiment" | "study"
    name: str
    sizes: Mapping[str, Mapping[str, Any]]
    common: Mapping[str, Any] = field(default_factory=dict)

    def options(self, size: str) -> dict[str, Any]:
        return {**self.common, **self.sizes.get(size, {})}

    def command(self, size: str) -> str:
        from workbench.experiments.problems import find_experiment
        from workbench.experiments.options import command_line
        from workbench.experiments.grid.study import find_study

        if self.kind == "study":
            return command_line(f"workbench study {self.name}", find_study(self.name).options, self.options(size))
        return command_line(f"workbench simulate {self.name}", find_experiment(self.name).options, self.options(size))


def _sz(tiny: dict, quick: dict, full: dict | None = None) -> dict:
    return {"tiny": tiny, "quick": quick, "full": full or {}}


RUNS: dict[str, Run] = {
    "toy": Run("experiment", "toy-gram-schmidt", _sz({"rounds": 1}, {"rounds": 3})),
    "toy-kkt": Run("experiment", "toy-gram-schmidt", _sz({"rounds": 1}, {"rounds": 1}, {"rounds": 1}),
                   {"termination": "kkt"}),
    "ik-simple": Run("experiment", "arm-ik-reduced-gradient", _sz({"steps": 60}, {"steps": 300}),
                     {"trajectory": "simple", "baseline": False}),
    "ik-complex": Run("experiment", "arm-ik-reduced-gradient", _sz({"steps": 80}, {"steps": 1000}),
                      {"trajectory": "complex", "baseline": False}),
    "furuta": Run("experiment", "furuta-adaptive-rhc", _sz({"steps": 200}, {"steps": 2000}),
                  {"compare_adaptive": True}),
    "furuta-penalty": Run("experiment", "furuta-adaptive-rhc", _sz({"steps": 200, "jit": False}, {"steps": 2000}),
                          {"compare_adaptive": True, "penalty": 1000.0}),
    "lugre": Run("experiment", "furuta-lugre", _sz({"steps": 150, "max_iter": 10, "jit": False}, {"steps": 2000}),
                 {"compare_adaptive": True}),
    "scara-1": Run("experiment", "scara-heavy-rhc", _sz({"steps": 100, "jit": "off"}, {"steps": 1000}), {"set": 1}),
    "scara-2": Run("experiment", "scara-heavy-rhc", _sz({"steps": 200, "jit": "off"}, {"steps": 2000}), {"set": 2}),
    "scara-alpha-0.1": Run("experiment", "scara-heavy-rhc", _sz({"steps": 100, "jit": "off"}, {"steps": 1000}),
                           {"set": 1, "alpha_min": 0.1}),
    "scara-du-495": Run("experiment", "scara-heavy-rhc", _sz({"steps": 60, "jit": "off", "max_iter": 5},
                                                             {"steps": 1000}), {"set": 1, "alpha_min": 0.1,
                                                                                "delta_u": 495.0}),
    "scara-du-500": Run("experiment", "scara-heavy-rhc", _sz({"steps": 60, "jit": "off", "max_iter": 5},
                                                             {"steps": 1000}), {"set": 1, "alpha_min": 0.1,
                                                                                "delta_u": 500.0}),
    "ik-rhc": Run("experiment", "arm-ik-rhc", _sz({"steps": 100}, {"steps": 1000}), {"motion": "fast"}),
    "ik-rhc-relaxed": Run("experiment", "arm-ik-rhc", _sz({"steps": 100}, {"steps": 1000}),
                          {"motion": "fast", "relaxed": True}),
    "vdp-big": Run("experiment", "vdp-saturation", _sz({"steps": 2000}, {"steps": 5000}), {"amplitude": "big"}),
    "vdp-big-off": Run("experiment", "vdp-saturation", _sz({"steps": 2000}, {"steps": 5000}),
                       {"amplitude": "big", "antiwindup": False}),
    "vdp-small": Run("experiment", "vdp-saturation", _sz({"steps": 2000}, {"steps": 5000}), {"amplitude": "small"}),
    "vdp-small-off": Run("experiment", "vdp-saturation", _sz({"steps": 2000}, {"steps": 5000}),
                         {"amplitude": "small", "antiwindup": False}),
    "noise-affine": Run("experiment", "vdp-noise-affine", _sz({"t_end": 1.5, "transient": 0.5},
                                                             {"t_end": 5.0, "transient": 1.0})),
    "filters": Run("study", "vdp-filters-vs-ukf",
                   _sz({"t_end": 1.5, "transient": 0.5, "seeds": 1, "methods": ("fpi-1-warmup", "fpi-2", "ukf-thesis"),
                        "conditions": ("no noise", "gaussian 1e-4", "logistic 1e-4")},
                       {"t_end": 4.0, "transient": 1.0, "seeds": 2,
                        "methods": ("fpi-1-warmup", "fpi-2", "ukf-thesis", "ukf-standard")})),
    "pso-online": Run("experiment", "vdp-pso-online", _sz({"duration": 2.5, "settle": 1.0}, {"duration": 6.0}),
                      {"baselines": False}),
    "pso-offline": Run("experiment", "robot3-pso-offline", _sz({"duration": 1.0, "iterations": 100},
                                                             {"duration": 4.0, "iterations": 600}),
                       {"baselines": False}),
}


@dataclass(frozen=True)
class Claim:
    """experiment: its name; claim: the outcome in words; thesis: what the thesis reports;
    runs: keys of :data:`RUNS`; judge(results) -> (ours, verdict, reading)."""

    experiment: str
    claim: str
    thesis: str
    runs: tuple[str, ...]
    judge: Callable[[dict[str, Any]], tuple[str, str, str]]


# ---------------------------------------------------------------------------------------------- helpers
def _verdict(ok: bool) -> str:
    return "holds" if ok else "fails"


def _readings(results: dict[str, bool]) -> tuple[str, str]:
    """(verdict, reading) over named readings: holds/fails if all agree, else 'depends on reading'."""
    if all(results.values()):
        return "holds", "; ".join(f"{k}: holds" for k in results)
    if not any(results.values()):
        return "fails", "; ".join(f"{k}: fails" for k in results)
    return "depends on reading", "; ".join(f"{k}: {'holds' if v else 'fails'}" for k, v in results.items())


def _g(x: float) -> str:
    return "n/a" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.3g}"


def _vec(xs: Sequence[float]) -> str:
    return "[" + ", ".join(_g(float(x)) for x in xs) + "]"


def _metrics(result) -> dict:
    return result.artifacts.get("metrics.json", {})


def _rms(result, variant: str, key: str = "rms_error_optimized") -> np.ndarray:
    s = result.summary[variant] if variant in result.summary else result.summary
    return np.asarray(s[key], float)


# ---------------------------------------------------------------------------------------------- judges
def _toy_projection(r):
    v = r["toy"].summary["variants"]
    costs = [v[k]["cost_after_projection"] for k in ("sequential", "single", "single-beta-1.1")]
    return (f"f after the projection {' / '.join(_g(c) for c in costs)} (sequential / single / G_β)",
            _verdict(all(120 < c < 160 for c in costs)), "Table 2.1 settings; start at the unconstrained minimum")


def _toy_final(r):
    v, k = r["toy"].summary["variants"], r["toy-kkt"].summary["variants"]
    f_star = r["toy"].summary["reference_ipopt"]["cost"]
    final = [v[x]["cost_final"] for x in v]
    viol = max(v[x]["max_violation"] for x in v)
    thesis_rule = all(abs(c - 50) / 50 < 0.05 for c in final)
    kkt = all(abs(k[x]["cost_final"] - f_star) <= 1e-6 * max(1, abs(f_star)) and k[x]["max_violation"] <= 1e-6
              for x in k)
    ours = (f"final f {' / '.join(_g(c) for c in final)} at max|g| up to {_g(viol)} (thesis' stop |G| ≤ ε); "
            f"with the KKT test all three reach IPOPT's f* = {f_star:.6g} (violation ≤ 1e-6)")
    verdict, reading = _readings({"stop at |G| ≤ ε (Table 2.1)": thesis_rule, "KKT termination": kkt})
    return ours, verdict, reading


def _toy_cheaper(r):
    v = r["toy"].summary["variants"]
    ratio = v["single"]["time_per_iteration_ratio_to_sequential"]
    return (f"time per iteration single / sequential = {ratio:.2f}", _verdict(ratio < 1.0),
            "medians over rounds, one process (ratios, not absolute µs)")


def _toy_beta(r):
    v = r["toy"].summary["variants"]
    ratio = v["single-beta-1.1"]["time_per_iteration_ratio_to_sequential"] / v["single"][
        "time_per_iteration_ratio_to_sequential"]
    return f"time per iteration G_β / G = {ratio:.2f}", _verdict(ratio > 1.05), "costlier = more than 5 % slower"


def _ik_simple(r):
    s = r["ik-simple"].summary
    lo, hi = s["position_error_range_m"]
    ours = f"position error {lo * 1e3:.3g} … {hi * 1e3:.3g} mm over {s['steps']} steps"
    return ours, _verdict(max(abs(lo), abs(hi)) <= 0.5e-3), "next-pose target (a reading); 'small' = within 0.5 mm"


def _ik_complex(r):
    s = r["ik-complex"].summary
    jumps = s["jumps"]
    ours = f"{len(jumps)} joint-rate jumps over {s['steps']} steps" + (
        f" (first at step {jumps[0]['step']}, joint {jumps[0]['joint']})" if jumps else "")
    return ours, _verdict(bool(jumps)), "jump = a rate change 10× the joint's median change (our criterion)"


def _furuta_precise(r):
    out, parts = {}, []
    for key, label in (("furuta", "C_F = 0"), ("furuta-penalty", "C_F = 1000")):
        a, n = _rms(r[key], "adaptive"), _rms(r[key], "non_adaptive")
        out[label] = bool(np.all(a * 10 <= n))
        still = " (trivially: the penalised optimum applies no force, q^O stays at rest)" if not np.any(n) else ""
        parts.append(f"{label}: RMS(q^O − q) adaptive {_vec(a)} vs non-adaptive {_vec(n)} rad{still}")
    verdict, reading = _readings(out)
    return "; ".join(parts), verdict, reading + " (precise = 10× below the non-adaptive CTC)"


def _furuta_forces(r):
    out, parts = {}, []
    for key, label in (("furuta", "C_F = 0"), ("furuta-penalty", "C_F = 1000")):
        exerted = np.asarray(r[key].summary["adaptive"]["max_abs_force"], float)
        optimized = np.asarray(_metrics(r[key])["adaptive"]["max_abs_force_optimized"], float)
        ratio = exerted / np.where(optimized > 0, optimized, np.nan)
        out[label] = bool(np.all(np.isfinite(ratio)) and np.all(ratio <= 0.55))
        what = f"ratio {_vec(ratio)}" if np.all(np.isfinite(ratio)) else "no optimised force to compare with"
        parts.append(f"{label}: max|F| exerted {_vec(exerted)} vs optimisation {_vec(optimized)} N·m ({what})")
    verdict, reading = _readings(out)
    return ("; ".join(parts) + " — the tracking model is ×0.5 and the optimisation's ×2 of the exact masses",
            verdict, reading + " (much smaller = at most about half, ratio ≤ 0.55)")


def _lugre_precise(r):
    a, n = _rms(r["lugre"], "adaptive"), _rms(r["lugre"], "non_adaptive")
    return (f"RMS(q^O − q) adaptive {_vec(a)} vs non-adaptive {_vec(n)} rad", _verdict(bool(np.all(a * 10 <= n))),
            "LuGre on both joints (Table 3.3); precise = 10× below the non-adaptive CTC")


def _lugre_z(r):
    z = np.asarray(r["lugre"].logs["adaptive"]["friction_z"], float)
    lo, hi = float(np.min(z)), float(np.max(z))
    return (f"z ranges {lo:.3g} … {hi:.3g} (sign changes with the sliding direction: hysteresis)",
            _verdict(lo < 0 < hi), "'visible' = z changes sign; the friction figure shows the loop")


def _scara_sets(r):
    a, b = _rms(r["scara-1"], "adaptive"), _rms(r["scara-2"], "adaptive")
    rel = np.abs(a - b) / np.maximum(a, 1e-300)
    return (f"RMS(q^O − q) set 1 {_vec(a)} vs set 2 {_vec(b)}", _verdict(bool(np.all(rel <= 0.2))),
            "≈ = within 20 % per joint; set 2 runs the same simulated time")


def _scara_alpha(r):
    t1 = r["scara-1"].summary["solve_time_median_s"]
    t2 = r["scara-alpha-0.1"].summary["solve_time_median_s"]
    ratio = t1 / t2 if t2 else float("nan")
    qo = [np.asarray(r[k].logs["adaptive"].signals["q_optimized"], float) for k in ("scara-1", "scara-alpha-0.1")]
    dq = float(np.max(np.abs(qo[0] - qo[1]))) if qo[0].shape == qo[1].shape else float("nan")
    return (f"median solve α_min 1e-2: {t1 * 1e3:.3g} ms, α_min 1e-1: {t2 * 1e3:.3g} ms (ratio {ratio:.2f}); "
            f"max |Δq^O| between the two runs {dq:.2g} rad",
            _verdict(ratio >= 2.0), "α_min read as gradient-newton's step_stop; 'much cheaper' = 2× or more")


def _scara_du(r):
    d495 = np.asarray(_metrics(r["scara-du-495"])["adaptive"]["error_nominal_vs_optimized"]["rms"], float)
    d500 = np.asarray(_metrics(r["scara-du-500"])["adaptive"]["error_nominal_vs_optimized"]["rms"], float)
    ok = float(np.sum(d495)) > 2 * float(np.sum(d500))
    return (f"RMS(q^N − q^O) Δ_u 495 {_vec(d495)} vs 500 {_vec(d500)}", _verdict(ok),
            "α_min 0.1 (§3.3.2 II/III), (3.33) as printed; 'far less' = half or less, summed over joints")


def _ik_rhc_rates(r):
    s = r["ik-rhc"].summary
    lo, hi = s["position_error_range_m"]
    return (f"max joint rate {_g(s['max_joint_rate'])} rad/s, position error {lo * 1e3:.3g} … {hi * 1e3:.3g} mm",
            _verdict(5.0 <= s["max_joint_rate"] <= 20.0), "'≈ ±10' = between 5 and 20")


def _ik_rhc_relaxed(r):
    b, x = r["ik-rhc"].summary, r["ik-rhc-relaxed"].summary
    eb = max(abs(v) for v in b["position_error_range_m"])
    ex = max(abs(v) for v in x["position_error_range_m"])
    ok = x["max_joint_rate"] < b["max_joint_rate"] and ex > eb
    return (f"basic: rate {_g(b['max_joint_rate'])}, error {eb * 1e3:.3g} mm; relaxed: rate "
            f"{_g(x['max_joint_rate'])}, error {ex * 1e3:.3g} mm", _verdict(ok), "fast motion, Table 3.6")


def _windup(r):
    on, off = _metrics(r["vdp-big"])["adaptive"], _metrics(r["vdp-big-off"])["adaptive"]
    e_on, e_off = on["max_abs_error_integral"][0], off["max_abs_error_integral"][0]
    d_on, d_off = on["max_abs_qdd_deformed"][0], off["max_abs_qdd_deformed"][0]
    return (f"big amplitude: max|e_Int| {_g(e_off)} without the scheme vs {_g(e_on)} with; max|q̈^Def| "
            f"{_g(d_off)} vs {_g(d_on)}", _verdict(e_off > 5 * 0.05 and d_off > 10 * d_on),
            "ω = 5 rad/s (a reading); windup = e_Int 5× its clamp and q̈^Def 10× the scheme's")


def _no_windup(r):
    on = _rms(r["vdp-big"], "adaptive", "rms_error_nominal")[0]
    off = _rms(r["vdp-big-off"], "adaptive", "rms_error_nominal")[0]
    return (f"big amplitude: RMS(q^N − q) {on:.3g} m with the scheme vs {off:.3g} m without", _verdict(on < off),
            "ω = 5 rad/s (a reading)")


def _small(r):
    on = _rms(r["vdp-small"], "adaptive", "rms_error_nominal")[0]
    off = _rms(r["vdp-small-off"], "adaptive", "rms_error_nominal")[0]
    return (f"small amplitude: RMS(q^N − q) {on:.3g} m with the scheme vs {off:.3g} m without",
            _verdict(abs(on - off) <= 0.2 * off), "unaffected = within 20 %; σ(x) = x/(1+|x|) in the limits")


def _affine_verdicts(r, motions: Sequence[str]) -> dict[str, bool | None]:
    out = {}
    for v in r["noise-affine"].summary.get("verdicts", []):
        motion = v["claim"].split(":")[0]
        if v["error_on"] == "true" and motion in motions:
            out[v["claim"].split(" better")[0].split(": ", 1)[1] + f" ({motion})"] = v["holds"]
    return out


def _affine_helps(r):
    out = _affine_verdicts(r, ("fast", "slow"))
    ok = {k: bool(v) for k, v in out.items()}
    verdict = "holds" if ok and all(ok.values()) else "fails"
    return ("; ".join(f"{k}: {'adaptive better' if v else 'not better'}" for k, v in ok.items()), verdict,
            "MAE and MSE of the true position error, 5 % margin; motions fast/slow = ω 2 / 0.5 rad/s (readings)")


def _affine_very_slow(r):
    out = {k: bool(v) for k, v in _affine_verdicts(r, ("very-slow",)).items()}
    verdict, reading = _readings(out)
    return ("; ".join(f"{k}: {'PID better' if v else 'PID not better'}" for k, v in out.items()), verdict,
            reading + "; very slow = ω 0.05 rad/s (a reading)")


def _filters_claim(r, number: int):
    rows = [v for v in r["filters"].summary.get("verdicts", []) if v["error_on"] == "true"
            and v["claim"].startswith(("UKF best", "FPI-2 best", "the UKF's")[number - 1])]
    out = {v["ukf"]: bool(v["holds"]) for v in rows if v["holds"] is not None}
    if not out:
        return "missing runs", "fails", "n/a"
    verdict, reading = _readings(out)
    return "; ".join(f"{v['ukf']}: {v['reason']}" for v in rows)[:400], verdict, "UKF configuration — " + reading


def _pso_tracking(r):
    rng = r["pso-online"].summary["tracking_error_range"]["identification"]
    settle = r["pso-online"].options.settle
    ours = "stopped" if rng is None else f"q^N − q in {rng[0]:.3g} … {rng[1]:.3g} m after {settle:g} s"
    return ours, _verdict(rng is not None and max(abs(rng[0]), abs(rng[1])) <= 0.05), "sinusoid, shift 0 (readings)"


def _pso_combinations(r):
    res = r["pso-online"]
    combos = res.artifacts["details.json"]["combinations"]
    params = res.summary["relative_errors"]
    worst_c = max(abs(v["relative_error"]) for v in combos.values())
    worst_p = max(abs(v) for v in params.values())
    ok = worst_c <= 0.1 and worst_p > 0.1
    return (f"worst relative error: combinations {worst_c:.2g}, individual parameters {worst_p:.2g}",
            _verdict(ok), "identified = within 10 %; combinations k/m, b/m, a²b/m, 1/m of (5.1a)")


def _r3_parameters(r):
    errs = r["pso-offline"].summary["relative_errors"]
    worst = max(abs(v) for v in errs.values())
    return (", ".join(f"{k} {v:+.2%}" for k, v in errs.items()), _verdict(worst <= 0.01),
            "'almost exactly' = every parameter within 1 %")


def _r3_ranges(r):
    rng = r["pso-offline"].summary["tracking_error_range"]

    def peak(key):
        return None if rng[key] is None else max(max(abs(a), abs(b)) for a, b in rng[key])
    p = {k: peak(k) for k in ("identification", "ctc_identified", "adaptive_ctc_identified")}
    ok = None not in p.values() and p["adaptive_ctc_identified"] < p["ctc_identified"]
    return (f"max |q^N − q|: identification {_g(p['identification'])}, non-adaptive CTC {_g(p['ctc_identified'])}, "
            f"adaptive CTC {_g(p['adaptive_ctc_identified'])} rad", _verdict(ok),
            "judged on the ordering (adaptive CTC below non-adaptive); magnitudes depend on the teaching "
            "trajectory, which the thesis gives only in figures")


CLAIMS: tuple[Claim, ...] = (
    Claim("toy-gram-schmidt", "the Newton–Raphson projection raises f to ≈ 140", "f ≈ 140 after the projection",
          ("toy",), _toy_projection),
    Claim("toy-gram-schmidt", "all three reductions reach the same local optimum", "f ≈ 50 at the end",
          ("toy", "toy-kkt"), _toy_final),
    Claim("toy-gram-schmidt", "the single reduction is cheaper per iteration than the two-constraint one",
          "18–32 µs vs 75–100 µs per iteration", ("toy",), _toy_cheaper),
    Claim("toy-gram-schmidt", "G_β (β = 1.1) is costlier", "considerably costlier", ("toy",), _toy_beta),
    Claim("arm-ik-reduced-gradient", "small Cartesian error on the simple trajectory", "−0.45 … +0.01 mm",
          ("ik-simple",), _ik_simple),
    Claim("arm-ik-reduced-gradient", "jumps near singularities on the complex trajectory",
          "jumps at steps 173 (joint 2) and 665 (joint 6)", ("ik-complex",), _ik_complex),
    Claim("furuta-adaptive-rhc", "adaptive tracking of the optimised trajectory is precise",
          "precise tracking (Figs. 3.5–3.8)", ("furuta", "furuta-penalty"), _furuta_precise),
    Claim("furuta-adaptive-rhc", "tracking forces much smaller than the optimisation's", "Fig. 3.8",
          ("furuta", "furuta-penalty"), _furuta_forces),
    Claim("furuta-lugre", "precise adaptive tracking despite unmodelled friction", "Figs. 3.9–3.12", ("lugre",),
          _lugre_precise),
    Claim("furuta-lugre", "stick-slip visible in z", "Fig. 3.13", ("lugre",), _lugre_z),
    Claim("scara-heavy-rhc", "set 1 ≈ set 2 in precision", "comparable precision", ("scara-1", "scara-2"),
          _scara_sets),
    Claim("scara-heavy-rhc", "α_min = 0.1 is much cheaper than 0.01", "much faster computation",
          ("scara-1", "scara-alpha-0.1"), _scara_alpha),
    Claim("scara-heavy-rhc", "Δ_u = 495 distorts the optimised trajectory, 500 far less", "Figs. 3.24–3.27",
          ("scara-du-495", "scara-du-500"), _scara_du),
    Claim("arm-ik-rhc", "the fast motion is tracked with joint rates ≈ ±10", "joint rates ≈ ±10 rad/s",
          ("ik-rhc",), _ik_rhc_rates),
    Claim("arm-ik-rhc", "the relaxed setting trades precision for smaller joint rates", "Figs. 3.32–3.35",
          ("ik-rhc", "ik-rhc-relaxed"), _ik_rhc_relaxed),
    Claim("vdp-saturation", "windup without the scheme at big amplitude", "Figs. 3.44–3.47",
          ("vdp-big", "vdp-big-off"), _windup),
    Claim("vdp-saturation", "no windup with the scheme", "Figs. 3.48–3.51", ("vdp-big", "vdp-big-off"), _no_windup),
    Claim("vdp-saturation", "small amplitude unaffected by the scheme", "Figs. 3.52–3.55",
          ("vdp-small", "vdp-small-off"), _small),
    Claim("vdp-noise-affine", "adaptivity helps for fast and slow motion", "§4.4", ("noise-affine",), _affine_helps),
    Claim("vdp-noise-affine", "for very slow motion plain PID is better", "§4.4", ("noise-affine",),
          _affine_very_slow),
    Claim("vdp-filters-vs-ukf", "UKF best without noise", "Table 4.4", ("filters",),
          lambda r: _filters_claim(r, 1)),
    Claim("vdp-filters-vs-ukf", "FPI-2 best at Gaussian 1e-4 and logistic 1e-4", "Tables 4.4, 4.5", ("filters",),
          lambda r: _filters_claim(r, 2)),
    Claim("vdp-pso-online", "precise tracking with online identification", "error ≈ within ±0.05 m after the "
          "transient", ("pso-online",), _pso_tracking),
    Claim("vdp-pso-online", "only the parameter combinations that matter are identified", "§5.1.2",
          ("pso-online",), _pso_combinations),
    Claim("robot3-pso-offline", "the parameters are almost exactly identified", "Fig. 5.29", ("pso-offline",),
          _r3_parameters),
    Claim("robot3-pso-offline", "adaptive CTC with the identified model tracks best",
          "identification −0.01…0.0075 m, non-adaptive CTC ±0.02 m, adaptive CTC −0.008…0.004 m", ("pso-offline",),
          _r3_ranges),
)
