"""Chapter 2's claims: the toy problem (2.4) of §2.1.1 and the reduced-gradient IK of §2.2."""
from __future__ import annotations

from workbench.experiments.thesis import judges as J
from workbench.experiments.thesis.readings import Claim, Reading

__all__ = ["CLAIMS"]

_VARIANTS = ("sequential", "single", "single-beta-1.1")
_GRADIENTS = {"toy": "exact gradients (CasADi AD)",
              "toy-fd": "finite-difference gradients, δx = 1e-3 (Table 2.1, Appendix A's gradient(\"G\", x))"}


def _variants(r, key):
    return r[key].summary["variants"]


# ---------------------------------------------------------------------------------------- §2.1.1
def _projection(key):
    def evaluate(r):
        v = _variants(r, key)
        costs = [v[k]["cost_after_projection"] for k in _VARIANTS]
        return J.within(costs, 120.0, 160.0, "f after the projection (sequential, single, G_β)")
    return evaluate


def _final(key):
    def evaluate(r):
        v = _variants(r, key)
        final = [v[k]["cost_final"] for k in _VARIANTS]
        verdict = J.within(final, 47.5, 52.5, "final f (sequential, single, G_β)")
        viol = max(v[k]["max_violation"] for k in _VARIANTS)
        return verdict.with_reason(f"{verdict.reason}; max|g| up to {J.g(viol)} at the thesis' stop |G| ≤ ε")
    return evaluate


def _kkt(r):
    v, f_star = _variants(r, "toy-kkt"), r["toy-kkt"].summary["reference_ipopt"]["cost"]
    ok = all(abs(v[k]["cost_final"] - f_star) <= 1e-6 * max(1.0, abs(f_star)) and v[k]["max_violation"] <= 1e-6
             for k in _VARIANTS)
    return J.Verdict.check(ok, "final f " + " / ".join(f"{v[k]['cost_final']:.7g}" for k in _VARIANTS)
                           + f" against IPOPT's f* = {f_star:.7g}; max|g| "
                           + J.g(max(v[k]["max_violation"] for k in _VARIANTS)), f_star=f_star)


def _cheaper(key):
    def evaluate(r):
        ratio = _variants(r, key)["single"]["time_per_iteration_ratio_to_sequential"]
        return J.below(ratio, 1.0, "median time per reduced-gradient iteration single / sequential")
    return evaluate


def _costlier(key):
    def evaluate(r):
        v = _variants(r, key)
        g, b = v["single"], v["single-beta-1.1"]
        ratio = b["correction_time_per_iteration_s"] / g["correction_time_per_iteration_s"] \
            if g["correction_time_per_iteration_s"] > 0 else float("nan")
        verdict = J.above(ratio, 1.05, "corrections' time per iteration G_β / G")
        before = b["time_per_iteration_ratio_to_sequential"] / g["time_per_iteration_ratio_to_sequential"]
        return verdict.with_reason(f"{verdict.reason}; corrections per iteration G {J.g(g['corrections_per_iteration'])}, "
                                   f"G_β {J.g(b['corrections_per_iteration'])}; time per iteration before the "
                                   f"corrections G_β / G {J.g(before)}")
    return evaluate


_P_140 = ("“the same Newton–Raphson algorithm was used during 30 steps while the cost value f increased from its "
          "absolute minimum 0 to about the value of 140” (§2.1.1, Fig. 2.1)")
_P_50 = ("“both algorithms found the same local optimum with the same final cost function” … “reduced the cost "
         "value to about 50” (§2.1.1, Fig. 2.2)")
_P_TIME = ("“the time-need of the Reduced Gradient phase was reduced from about 75–100 [µs] to 18–32 [µs] in the "
           "case of the single step reduction” (§2.1.1, Fig. 2.3; Appendix A times gradients, Gram–Schmidt, step "
           "and norm)")
_P_BETA = ("“Fig. 2.8 testifies that considerable increase happened in the computational time” — Fig. 2.8: “the "
           "time need of the corrections needed for pulling back the actual point onto the constraint surface in "
           "the reduced gradient phase” for G_Single against G_β (§2.1.1)")

TOY = (
    Claim("toy-gram-schmidt", "the Newton–Raphson projection raises f to ≈ 140", "f ≈ 140 after the projection",
          tuple(Reading(f"Table 2.1, {_GRADIENTS[k]}", _P_140, "'about 140' = every reduction within [120, 160]",
                        (k,), _projection(k)) for k in ("toy", "toy-fd"))),
    Claim("toy-gram-schmidt", "all three reductions reach the same local optimum", "f ≈ 50 at the end",
          tuple(Reading(f"the thesis' stop |G| ≤ ε (Table 2.1), {_GRADIENTS[k]}", _P_50,
                        "'about 50' = every final f within 5 % of 50", (k,), _final(k)) for k in ("toy", "toy-fd"))
          + (Reading("the solver's KKT termination (true reduced gradient and violation ≤ 1e-6)", _P_50,
                     "the same optimum = each final f equal to IPOPT's f* to 1e-6, violation ≤ 1e-6", ("toy-kkt",),
                     _kkt),)),
    Claim("toy-gram-schmidt", "the single reduction is cheaper per iteration than the two-constraint one",
          "18–32 µs vs 75–100 µs per iteration",
          tuple(Reading(_GRADIENTS[k][0].upper() + _GRADIENTS[k][1:], _P_TIME,
                        "cheaper = median time per iteration ratio < 1 (medians over rounds, one process)", (k,),
                        _cheaper(k), timing=True) for k in ("toy", "toy-fd"))),
    Claim("toy-gram-schmidt", "G_β (β = 1.1) is costlier", "considerably costlier (Fig. 2.8: the corrections)",
          tuple(Reading(_GRADIENTS[k][0].upper() + _GRADIENTS[k][1:], _P_BETA,
                        "costlier = the corrections' time per reduced-gradient iteration > 1.05 × G's (one process); "
                        "corrections per iteration reported", (k,), _costlier(k), timing=True)
                for k in ("toy", "toy-fd"))),
)


# ---------------------------------------------------------------------------------------- §2.2
def _ik_simple(r):
    s = r["ik-simple"].summary
    lo, hi = s["position_error_range_m"]
    verdict = J.within([lo, hi], -0.5e-3, 0.5e-3, "position error range [m]")
    return verdict.with_reason(f"position error {lo * 1e3:.3g} … {hi * 1e3:.3g} mm over {s['steps']} steps "
                               f"({verdict.reason})")


def _ik_jumps(key):
    def evaluate(r):
        res = r[key]
        diag = res.artifacts["diagnostics.json"]["diagnostics"]["reduced-gradient"]
        events, jumps = diag["limit_events"], res.summary["jumps"]
        verdict = J.jump_at_lower_limit(events, jumps, window=3)
        upper = [e for e in events if e["limit"] == "upper" and e["joint"] == 2]
        near = [j for e in upper for j in jumps if 0 <= j["step"] - e["step"] <= 3]
        note = "" if not upper else (f"; joint 2's upper limit at step {upper[0]['step']}: "
                                     f"{'a' if near else 'no'} jump within 3 steps (thesis: none at ≈ 690)")
        return verdict.with_reason(f"{verdict.reason}{note}; {len(jumps)} jumps in all over {res.summary['steps']} "
                                   f"steps, limit events {[(e['step'], e['joint'], e['limit']) for e in events]}")
    return evaluate


_P_SIMPLE = ("“the trajectory tracking worked nicely with very small error in the range of −0.45 [mm] in negative "
             "direction and +0.01 [mm] in positive one” (§2.2.3, Fig. 2.11); the step “was stopped when … G ≤ μ = "
             "5 × 10⁻⁴” (§2.2.2)")
_P_JUMPS = ("“big jump … can happen when the realized trajectory for any joint hits the lower permitted limits and "
            "where the velocity is in the appropriate (positive or negative) direction. For example, the first jump "
            "happened with the joint 2 at step 173 … when the joint 6 reached the step 665” (§2.2.3, Figs. 2.17, 2.18)")
_JUMP_RULE = ("trajectory complex-limits (joint 2 at its lower limit near step 173, joint 6 near 665, from the "
              "thesis' events), step stopped at G ≤ μ; holds if a rate jump (a change > 10× the joint's median "
              "change and > 10 % of its largest rate) follows a realized lower-limit crossing within 3 steps")

IK = (
    Claim("arm-ik-reduced-gradient", "small Cartesian error on the simple trajectory", "−0.45 … +0.01 mm",
          (Reading("the IK step stopped at G ≤ μ (§2.2.2), next-pose target (a reading)", _P_SIMPLE,
                   "small = every position error component within ±0.5 mm", ("ik-simple",), _ik_simple),)),
    Claim("arm-ik-reduced-gradient", "jumps in the joint rates where a joint hits its lower limit",
          "jumps at steps 173 (joint 2) and 665 (joint 6); none at joint 2's upper limit (≈ 690)",
          (Reading("the §2.2.2 lower-limit factor as the mirror image of the upper one (continuous)", _P_JUMPS,
                   _JUMP_RULE, ("ik-limits",), _ik_jumps("ik-limits")),
           Reading("the §2.2.2 lower-limit factor as printed, (1 + (−ξ + Δξ)/Δ)^P (a jump to 3^P at the lower bound)",
                   _P_JUMPS, _JUMP_RULE, ("ik-limits-printed",), _ik_jumps("ik-limits-printed")))),
)

CLAIMS = TOY + IK
