"""Chapter 3's claims: the adaptive RHC of §3.3 (Furuta, LuGre, SCARA), the RHC inverse kinematics
of §3.4 and the anti-windup scheme of §3.5."""
from __future__ import annotations

import numpy as np

from workbench.experiments.thesis import judges as J
from workbench.experiments.thesis.readings import Claim, Reading, log_signal, metrics, npz_array, run_log, vector
from workbench.metrics.closed_loop import max_abs_difference, max_abs_signal, rms, signal_mean, signal_range
from workbench.metrics.ik import max_joint_rates, peak_position_error

__all__ = ["CLAIMS"]


def _list(xs) -> str:
    return "[" + ", ".join(J.g(float(x)) for x in np.ravel(xs)) + "]"


# ---------------------------------------------------------------------------------------- §3.3.1
def _precise(key, label):
    def evaluate(r):
        a, n = vector(r[key], "rms_error_optimized", "adaptive"), vector(r[key], "rms_error_optimized", "non_adaptive")
        return J.each_at_most_fraction(a, n, 0.1, f"{label}: RMS(q^O − q) adaptive vs non-adaptive [rad]")
    return evaluate


def _forces(key, label):
    def evaluate(r):
        exerted = vector(r[key], "max_abs_force", "adaptive")
        optimized = np.asarray(metrics(r[key])["max_abs_force_optimized"], float)
        return J.each_at_most_fraction(exerted, optimized, 0.55, f"{label}: max|F_a| exerted vs max|F_o| optimised "
                                                                 f"[N·m]")
    return evaluate


def _lugre_z(r):
    lo, hi = signal_range(run_log(r["lugre"], "adaptive"), "friction_z")
    return J.Verdict.check(lo < 0 < hi, f"z ranges {J.g(lo)} … {J.g(hi)} ({'changes' if lo < 0 < hi else 'keeps'} sign)",
                           low=lo, high=hi)


_P_PRECISE = "“It can be seen that the adaptive solution precisely can track the optimized trajectory” (§3.3.1, Figs. 3.5–3.7)"
_P_FORCES = ("“it is expected that the cautiously optimized trajectory can be precisely tracked by the actual system "
             "without suffering from heavy force burdens” (§3.3.1); Fig. 3.8: F_o “the force need of the optimized "
             "system with overestimated parameters”, F_a “of tracking the optimized trajectory by the actual system”")
_PRECISE_RULE = "precise = RMS(q^O − q) of every joint ≤ 0.1 × the non-adaptive CTC's"
_FURUTA = (("furuta", "C_F = 0 (no force penalty)"), ("furuta-penalty", "C_F = 1000 (force penalty)"))

FURUTA = (
    Claim("furuta-adaptive-rhc", "adaptive tracking of the optimised trajectory is precise",
          "precise tracking (Figs. 3.5–3.8)",
          tuple(Reading(label, _P_PRECISE, _PRECISE_RULE, (key,), _precise(key, label)) for key, label in _FURUTA)),
    Claim("furuta-adaptive-rhc", "tracking forces much smaller than the optimisation's", "Fig. 3.8",
          tuple(Reading(label, _P_FORCES, "much smaller = every joint's max|F_a| ≤ 0.55 × max|F_o| (the tracking model "
                        "is ×0.5 and the optimisation's ×2 of the exact masses)", (key,), _forces(key, label))
                for key, label in _FURUTA)),
    Claim("furuta-lugre", "precise adaptive tracking despite unmodelled friction", "Figs. 3.10–3.12",
          (Reading("LuGre friction on both joints (Table 3.3)",
                   "“in spite of the drastic not modeled friction forces given in Fig. 3.13, the adaptive tracking was "
                   "quite precise” (§3.3.1.1, Figs. 3.10, 3.12)", _PRECISE_RULE, ("lugre",),
                   _precise("lugre", "LuGre")),)),
    Claim("furuta-lugre", "stick-slip visible in z", "Fig. 3.13",
          (Reading("LuGre friction on both joints (Table 3.3)",
                   "“The phase trajectories of the hidden internal variables of the friction model in Fig. 3.13 well "
                   "represent the stick-slip phenomenon” (§3.3.1.1)", "visible = z changes sign (the loop of Fig. 3.13)",
                   ("lugre",), _lugre_z),)),
)


# ---------------------------------------------------------------------------------------- §3.3.2
def _sets(r):
    a, b = vector(r["scara-1"], "rms_error_optimized", "adaptive"), vector(r["scara-2"], "rms_error_optimized", "adaptive")
    fa, fb = vector(r["scara-1"], "max_abs_force", "adaptive"), vector(r["scara-2"], "max_abs_force", "adaptive")
    return J.all_of((J.comparable(b, a, 0.2, f"RMS(q^O − q) set 2 {_list(b)} vs set 1 {_list(a)}"),
                     J.comparable(fb, fa, 0.2, "max|F| exerted set 2 vs set 1")))


def _seek(r):
    slow, fast = r["scara-seek-0.01"], r["scara-seek-0.1"]
    t1, t2 = slow.summary["solve_time_median_s"], fast.summary["solve_time_median_s"]
    n1, n2 = (metrics(x)["solve_iterations_mean"] for x in (slow, fast))
    qo = [log_signal(x, "q_optimized", "adaptive") for x in (slow, fast)]
    dq = max_abs_difference(*qo)
    verdict = J.ratio_at_least(t1, t2, 2.0, "median solve time α_min 1e-2 / 1e-1")
    return verdict.with_reason(f"median solve {t1 * 1e3:.3g} ms vs {t2 * 1e3:.3g} ms, {verdict.reason}; steps per "
                               f"solve {n1:.3g} vs {n2:.3g}; max|Δq^O| between the two runs {J.g(dq)} rad")


def _du_sinusoid(r):
    # what the trajectory needs: the unpenalised optimisation's forces (with Δ_u = 495 they sit at the cap)
    free, res = r["scara-du-free"], r["scara-du-495"]
    peaks = max_abs_signal(run_log(free, "adaptive"), "force_optimized", skip_fraction=0.5)  # past the start from rest
    capped = max_abs_signal(run_log(res, "adaptive"), "force_optimized", skip_fraction=0.5)
    near = [j + 1 for j, p in enumerate(peaks) if 445.5 <= p <= 550.0]
    text = (f"the unpenalised optimisation's forces peak at {_list(peaks)} N (N·m) in the second half of the run "
            f"(with Δ_u = 495: {_list(capped)})")
    if near:
        return J.Verdict(J.FAILS, text + f"; joints {near} near the thresholds (use the threshold nominal)")
    return J.Verdict.not_testable(
        text + ": no joint needs a force within 10 % of 495–500, so both thresholds cut the same forces and a 5 N "
        "change of Δ_u cannot matter (the ordering measured there came from the 30-iteration budget, "
        f"{J.g(metrics(res)['solve_converged_fraction'])} of the solves with Δ_u = 495 converged)")


def _du_threshold(r):
    free, low, high = (np.asarray(metrics(r[k])["error_nominal_vs_optimized"]["rms"], float)
                       for k in ("scara-th-free", "scara-th-495", "scara-th-500"))
    scale = rms(log_signal(r["scara-th-free"], "q_nominal", "adaptive"))
    conv = [metrics(r[k])["solve_converged_fraction"] for k in ("scara-th-free", "scara-th-495", "scara-th-500")]
    peaks = [metrics(r[k])["max_abs_force_optimized"] for k in ("scara-th-495", "scara-th-500")]
    verdict = J.distortion_by_threshold(free, low, high, scale)
    return verdict.with_reason(f"{verdict.reason}; converged solves {[J.g(c) for c in conv]} (free, 495, 500); "
                               f"max|F_o| with 495 {_list(peaks[0])}, with 500 {_list(peaks[1])}")


_P_SETS = ("“halving the time-resolution δt = 10⁻⁴ [s] did not produce significantly different results” (§3.3.2 I, "
           "Figs. 3.16–3.19), judged on “the tracking precision and the control force needs” (§3.3.2.1)")
_P_SEEK = ("Table 3.5: α_min, “Stopping limit in minimum seeking”; “to decrease computational burden, the setting "
           "α_min = 10⁻¹ value was used. This corresponds to a less precise approximation of the local minimum” … "
           "“quite considerable reduction in the necessary computational time” (§3.3.2 II, Figs. 3.21, 3.24b); α is "
           "“decreased … until either the minimal value … or the maximum step number 1000” (§3.3.1)")
_P_DU = ("“The value of the parameter Δ_u = 495.0 considerably corrupted the optimized trajectory by not allowing it "
         "to exert the necessary control forces” … “If the limits of the penalty-free force region are increased from "
         "Δ_u = 495.0 to Δ_u = 500.0 … the optimized trajectory suffered far fewer distortions” (§3.3.2 III, "
         "Figs. 3.25–3.28), with α_min = 0.1 and set 1")

SCARA = (
    Claim("scara-heavy-rhc", "set 1 ≈ set 2 in precision and force", "comparable precision",
          (Reading("set 2 = {δt/2, 2·STEPS, 2·HL}, the same simulated time", _P_SETS,
                   "≈ = within 20 % per joint, for RMS(q^O − q) and for max|F| exerted", ("scara-1", "scara-2"), _sets),)),
    Claim("scara-heavy-rhc", "α_min = 0.1 is much cheaper than 0.01", "much faster computation",
          (Reading("the thesis' minimum seeking: one step factor α kept across iterations (×1.2 after a decrease, ÷1.2 "
                   "after a rejected step), stopped when α < α_min or after 1000 steps; Newton direction where ∇²J ≻ 0, "
                   "exact derivatives", _P_SEEK, "much cheaper = median solve time with 1e-2 ≥ 2 × with 1e-1",
                   ("scara-seek-0.01", "scara-seek-0.1"), _seek, timing=True),)),
    Claim("scara-heavy-rhc", "Δ_u = 495 distorts the optimised trajectory, 500 far less", "Figs. 3.25–3.28",
          (Reading("the sinusoidal nominal (a reading of “some sinusoidal motion”), (3.33) as printed", _P_DU,
                   "testable only where the forces the trajectory needs (the unpenalised optimisation's) sit near "
                   "495–500", ("scara-du-free", "scara-du-495"),
                   _du_sinusoid),
           Reading("the threshold nominal (heavy-model forces peaking at 497.5 on every joint), solves run to "
                   "convergence (≤ 200 Newton steps a cycle; more do not help at the dead zone's kink), judged per joint", _P_DU,
                   "per joint: 495's RMS(q^N − q^O) ≥ 1 % of the joint's nominal RMS and above the unpenalised "
                   "optimisation's (considerable), 500's ≤ half of 495's (far fewer)",
                   ("scara-th-free", "scara-th-495", "scara-th-500"), _du_threshold))),
)


# ---------------------------------------------------------------------------------------- §3.4
def _ik_rates(r):
    s = r["ik-rhc"].summary
    verdict = J.within([s["max_joint_rate"]], 5.0, 20.0, "max joint rate [rad/s]")
    lo, hi = s["position_error_range_m"]
    return verdict.with_reason(f"{verdict.reason}; position error {lo * 1e3:.3g} … {hi * 1e3:.3g} mm")


def _rates_per_joint(result) -> np.ndarray:
    return max_joint_rates(npz_array(result, "log-receding-horizon.npz", "qdot"))


def _relaxed(r):
    b, x = r["ik-rhc"].summary, r["ik-rhc-relaxed"].summary
    eb, ex = (peak_position_error(s["position_error_range_m"]) for s in (b, x))
    return J.all_of((J.below(x["max_joint_rate"], b["max_joint_rate"], "max joint rate relaxed vs basic [rad/s]"),
                     J.above(ex, eb, "largest position error relaxed vs basic [m]")))


def _relaxed_per_joint(r):
    b, x = _rates_per_joint(r["ik-rhc"]), _rates_per_joint(r["ik-rhc-relaxed"])
    down = bool(np.all(x[3:] < b[3:]))
    up = bool(np.all(x[:3] > b[:3]))
    return J.Verdict.check(down and up, f"max|q̇_j| basic {_list(b)}, relaxed {_list(x)}: joints "
                                        f"4–7 {'all' if down else 'not all'} lower, joints 1–3 "
                                        f"{'all' if up else 'not all'} higher")


_P_RELAX = ("“Fig. 3.38 displays the corruption of the trajectory and orientation tracking. On the basis of Fig. 3.39 "
            "… at the cost of a considerable decrease in the |q̇4|, |q̇5|, |q̇6| and |q̇7| the |q̇1|, |q̇2| and |q̇3| "
            "components were increased” (§3.4.1)")

IK_RHC = (
    Claim("arm-ik-rhc", "the fast motion is tracked with joint rates ≈ ±10", "joint rates ≈ ±10 rad/s",
          (Reading("fast motion, Table 3.6 basic setting, exact gradients",
                   "“it was possible to track a relatively fast motion (in Fig. 3.31 the joint coordinate values are in "
                   "the range of approximately ±10 [rad·s⁻¹])” (§3.4.1, Figs. 3.29–3.31)",
                   "'≈ ±10' = the largest joint rate between 5 and 20", ("ik-rhc",), _ik_rates),)),
    Claim("arm-ik-rhc", "the relaxed setting trades precision for smaller joint rates", "Figs. 3.38–3.39",
          (Reading("overall: the largest rate falls, the largest position error grows", _P_RELAX,
                   "relaxed max rate < basic's and relaxed max position error > basic's", ("ik-rhc", "ik-rhc-relaxed"),
                   _relaxed),
           Reading("per joint, as Fig. 3.39 states it", _P_RELAX,
                   "every max|q̇_j| of joints 4–7 lower and of joints 1–3 higher than in the basic setting",
                   ("ik-rhc", "ik-rhc-relaxed"), _relaxed_per_joint))),
)


# ---------------------------------------------------------------------------------------- §3.5
_E_INT_MAX, _QDD_MAX, _Q_MAX = 0.05, 1e3, 300.0  # §3.5.1


def _windup(r):
    off, ref = metrics(r["vdp-big-off"]), metrics(r["vdp-big-unlimited"])
    verdict = J.windup(off["max_abs_error_integral"][0], _E_INT_MAX, off["max_abs_qdd_deformed"][0], _QDD_MAX)
    return verdict.with_reason(
        f"{verdict.reason}; calculated force {J.g(off['max_abs_force_computed'][0])} N against Q_max {J.g(_Q_MAX)}; "
        f"the unlimited drive needs max|e_Int| {J.g(ref['max_abs_error_integral'][0])}, "
        f"max|q̈^Def| {J.g(ref['max_abs_qdd_deformed'][0])}")


def _no_windup(key, measured):
    def evaluate(r):
        on, off = metrics(r[key]), metrics(r["vdp-big-off"])
        dfm = on["max_abs_qdd_model_input" if measured == "input" else "max_abs_qdd_deformed"][0]
        verdict = J.bounded_by_limits(on["max_abs_error_integral"][0], _E_INT_MAX, dfm, _QDD_MAX,
                                      on["max_abs_force_applied"][0], _Q_MAX,
                                      "q̈̄^Def (model input)" if measured == "input" else "q̈^Def (iteration)")
        rms_on = vector(r[key], "rms_error_nominal")[0]
        rms_off = vector(r["vdp-big-off"], "rms_error_nominal")[0]
        return verdict.with_reason(
            f"{verdict.reason}; without the scheme max|e_Int| {J.g(off['max_abs_error_integral'][0])}, "
            f"max|q̈^Def| {J.g(off['max_abs_qdd_deformed'][0])}; RMS(q^N − q) {J.g(rms_on)} m with the "
            f"scheme vs {J.g(rms_off)} m without (the thesis: “the tracking error is big”)")
    return evaluate


def _weight(r):
    lam_min, lam_max = metrics(r["vdp-big"])["weight_range"]
    verdict = J.above(signal_mean(run_log(r["vdp-big"]), "weight"), 0.5, "mean λ(t)")
    return verdict.with_reason(f"{verdict.reason}; λ in [{J.g(lam_min)}, {J.g(lam_max)}] "
                               "(λ = 1 − σ(|Q_lim|/Q_max) > 1/2 whenever |Q_lim| < Q_max: by construction)")


def _small_off(r):
    off = vector(r["vdp-small-off"], "rms_error_nominal")[0]
    free = vector(r["vdp-small-unlimited"], "rms_error_nominal")[0]
    verdict = J.comparable([off], [free], 0.2, "RMS(q^N − q) with Q_max, no scheme, vs unlimited")
    force = metrics(r["vdp-small-off"])["max_abs_force_computed"][0]
    return verdict.with_reason(f"{verdict.reason} ({J.g(off)} vs {J.g(free)} m; max|Q| {J.g(force)} N)")


def _small_on(r):
    on, off = vector(r["vdp-small"], "rms_error_nominal")[0], vector(r["vdp-small-off"], "rms_error_nominal")[0]
    m = metrics(r["vdp-small"])
    verdict = J.comparable([on], [off], 0.2, "RMS(q^N − q) with the scheme vs without")
    return verdict.with_reason(
        f"{verdict.reason} ({J.g(on)} vs {J.g(off)} m); max|q̈^Def| {J.g(m['max_abs_qdd_deformed'][0])} < q̈_max "
        f"(the clip reading cannot act), max|e_Int| {J.g(m['max_abs_error_integral'][0])}, λ ≥ "
        f"{J.g(m['weight_range'][0])}; steps 4–5 shrink every force, σ(x) = x/(1 + |x|)")


_STEP3 = ("§3.5 step 3: “Introduce a maximal absolute value for the deformed value with a sigmoid function q̈̄^Def = "
          "q̈_max σ(q̈^Def/q̈_max), and use this limited q̈̄^Def value as the input of the approximate dynamic model”; "
          "“The above rules guarantee that the integrated error term cannot diverge, the adaptive deformation cannot "
          "not diverge, and the controller's drive is not overloaded” (§3.5); “the effect of windup has been evaded "
          "in spite of the saturation of the control signal” (§3.5.1, Figs. 3.50–3.52)")
_BOUND_RULE = "no windup = max|e_Int| ≤ e_int,max, the deformation ≤ q̈_max and |Q exerted| ≤ Q_max (ω = 5 rad/s, a reading)"

VDP = (
    Claim("vdp-saturation", "windup without the scheme at big amplitude", "Figs. 3.44–3.46",
          (Reading("Q_max = 300 N without the scheme, ω = 5 rad/s (a reading)",
                   "“in Fig. 3.45 the windup of the adaptive deformation and the calculated control force (that cannot "
                   "be exerted) can be observed. Also, according to Fig. 3.46, the integrated tracking error takes great "
                   "values” (§3.5.1)",
                   "windup = max|e_Int| ≥ 5 × e_int,max and max|q̈^Def| > q̈_max (the limits the scheme would impose)",
                   ("vdp-big-off", "vdp-big-unlimited"), _windup),)),
    Claim("vdp-saturation", "no windup with the scheme", "Figs. 3.50–3.52",
          (Reading("step 3 as printed (the limited value is the model's input only), judged on that input", _STEP3,
                   _BOUND_RULE, ("vdp-big", "vdp-big-off"), _no_windup("vdp-big", "input")),
           Reading("step 3 as printed, judged on the iteration's own q̈^Def (“the adaptive deformation”)", _STEP3,
                   _BOUND_RULE, ("vdp-big", "vdp-big-off"), _no_windup("vdp-big", "state")),
           Reading("step 3 with the iteration's q̈^Def clipped to ±q̈_max while above it (deformed_state clip; not in "
                   "the text)", _STEP3, _BOUND_RULE, ("vdp-big-clip", "vdp-big-off"),
                   _no_windup("vdp-big-clip", "state")))),
    Claim("vdp-saturation", "λ(t) closer to 1 than to 0 (PID dominates)", "Fig. 3.52",
          (Reading("step 5 as printed, λ = 1 − σ(|Q_lim|/Q_max)",
                   "“The interpolation factor λ(t) was closer to 1 than to 0 that means that rather the PID-type tracking "
                   "strategy dominated the kinematic design” (§3.5.1)", "closer to 1 = the mean of λ(t) > 0.5",
                   ("vdp-big",), _weight),)),
    Claim("vdp-saturation", "small amplitude: the force limit alone does no harm", "Figs. 3.47–3.49",
          (Reading("Q_max = 300 N without the scheme against no force limit",
                   "“no such problem occurs if the amplitude of the nominal motion is small: in this case the saturation "
                   "of the forces does not play important role” (§3.5.1, Figs. 3.47–3.49)",
                   "no harm = RMS(q^N − q) within 20 % of the unlimited drive's",
                   ("vdp-small-off", "vdp-small-unlimited"), _small_off),)),
    Claim("vdp-saturation", "small amplitude unaffected by the scheme", "Figs. 3.53–3.55",
          (Reading("step 3 as printed (the limited value is the model's input only), steps 1, 2, 4, 5 as printed",
                   "“The counterparts of Figs. 3.50–3.52 … are Figs. 3.53–3.55 for the nominal trajectory of small "
                   "amplitude. According to the figures it can be stated that the saturation effects did not play "
                   "significant role in this control” (§3.5.1)",
                   "unaffected = RMS(q^N − q) with the scheme within 20 % of the limited drive's without it "
                   "(Figs. 3.47–3.49), fixed before the run", ("vdp-small", "vdp-small-off"), _small_on),)),
)

CLAIMS = FURUTA + SCARA + IK_RHC + VDP
