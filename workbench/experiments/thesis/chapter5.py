"""Chapter 5's claims: online PSO identification on the van der Pol oscillator (§5.1) and offline
PSO with the 3-DOF arm (§5.2)."""
from __future__ import annotations

from workbench.experiments.thesis import judges as J
from workbench.experiments.thesis.readings import Claim, Reading
from workbench.metrics.identification import peak_error, worst_relative_error

__all__ = ["CLAIMS"]

_SHIFTS = ("pso-sin-shift-0.5", "pso-sin-seed0", "pso-sin-shift+0.5")


def _tracking(r):
    ranges = {k: r[k].summary["tracking_error_range"]["identification"] for k in _SHIFTS}
    if any(v is None for v in ranges.values()):
        return J.Verdict.not_testable("a run stopped")
    peaks = [peak_error([rng]) for rng in ranges.values()]
    return J.within(peaks, 0.0, 0.05, "max|q^N − q| after the transient, shifts −0.5 / 0 / +0.5 [m]")


def _combinations(keys):
    def evaluate(r):
        with_id = [r[k].artifacts["details.json"]["deformation_after_settle"]["identification"] for k in keys]
        initial = [r[k].artifacts["details.json"]["deformation_after_settle"]["initial_model"] for k in keys]
        if any(v is None for v in with_id + initial):
            return J.Verdict.not_testable("a run stopped")
        verdict = J.deformation_little(with_id, initial)
        worst = [worst_relative_error(r[k].summary["relative_errors"]) for k in keys]
        return verdict.with_reason(f"{verdict.reason}; worst individual parameter error per seed "
                                   f"{[J.g(w) for w in worst]}")
    return evaluate


def _r3_parameters(r):
    errs = r["pso-offline"].summary["relative_errors"]
    verdict = J.below(worst_relative_error(errs), 0.01, "worst relative error", strict=False)
    return verdict.with_reason(", ".join(f"{k} {v:+.2%}" for k, v in errs.items()) + " (each within 1 %: "
                               + ("yes" if verdict.outcome == J.HOLDS else "no") + ")")


def _r3_ordering(r):
    rng = r["pso-offline"].summary["tracking_error_range"]
    ident, ctc, adaptive = (peak_error(rng[k]) for k in ("identification", "ctc_identified", "adaptive_ctc_identified"))
    return J.all_of((J.ordering(adaptive, ident, "max|q^N − q| adaptive CTC (identified) vs the identification run"),
                     J.ordering(ident, ctc, "the identification run vs non-adaptive CTC (identified)")))


_P_TRACK = ("“the tracking error was stabilized approximately in the interval [−0.05, 0.05] in each case” (§5.1.2.1, "
            "Figs. 5.1, 5.5, 5.9)")
_P_SIN = ("“The precise trajectory tracking witnessed by Fig. 5.5 is accompanied by little adaptive deformations in "
          "Fig. 5.6 that indicates that the model was acceptable because its use required only small extent of "
          "adaptive deformation. However, this means that only the parameters that are important in the given session "
          "of the motion were well identified” (§5.1.2.1, shift 0)")
_P_GROW = ("“only little extent of adaptive deformation was necessary the implicated that the significant parameter "
           "combinations in the case of this trajectory were well estimated. However … the individual parameters were "
           "not appropriately estimated” (§5.1.2.2, Figs. 5.14, 5.15, shift −0.5, c4 = 2)")
_RULE_DEF = ("little = the median over seeds 0–2 of RMS(q̈^Def − q̈^Des)/RMS(q̈^Des) after 2 s with online "
             "identification ≤ 0.5 × the same controller's on the initial approximate model")

CLAIMS = (
    Claim("vdp-pso-online", "precise tracking with online identification", "error within ±0.05 m after the transient",
          (Reading("sinusoid q^N = shift + 2 sin 5t (a reading), shifts −0.5, 0, +0.5, c4 = 0, after 2 s (a reading)",
                   _P_TRACK, "precise = max|q^N − q| ≤ 0.05 m after the transient in each case", _SHIFTS, _tracking),)),
    Claim("vdp-pso-online", "only the parameter combinations that matter are identified", "§5.1.2, Figs. 5.6, 5.14",
          (Reading("sinusoid, shift 0, c4 = 0, seeds 0–2", _P_SIN, _RULE_DEF,
                   tuple(f"pso-sin-seed{k}" for k in range(3)), _combinations([f"pso-sin-seed{k}" for k in range(3)])),
           Reading("growing amplitude and frequency (a reading), shift −0.5, c4 = 2, seeds 0–2", _P_GROW, _RULE_DEF,
                   tuple(f"pso-grow-seed{k}" for k in range(3)),
                   _combinations([f"pso-grow-seed{k}" for k in range(3)])))),
    Claim("robot3-pso-offline", "the parameters are almost exactly identified", "Fig. 5.29",
          (Reading("offline PSO, 32 particles, the teaching trajectory of the workbench (a reading)",
                   "“Essentially each parameter was almost perfectly identified” (§5.2.3 I, Figs. 5.28, 5.29)",
                   "'almost perfectly' = every parameter within 1 %", ("pso-offline",), _r3_parameters),)),
    Claim("robot3-pso-offline", "adaptive CTC with the identified model tracks best, non-adaptive CTC worst",
          "identification −0.01…0.0075 m, non-adaptive CTC ±0.02 m, adaptive CTC −0.008…0.004 m",
          (Reading("the ordering as stated (magnitudes depend on the teaching trajectory, given only in figures)",
                   "“the non-adaptive controller that uses the identified parameters has the greatest error, the second "
                   "greatest error belongs to the adaptive CTC controller using the original data, and finally, the most "
                   "precise tracking was achieved by the adaptive controller using the identified model parameters” "
                   "(§5.2.3 II, Figs. 5.30–5.32)",
                   "max|q^N − q|: adaptive CTC (identified) < identification run < non-adaptive CTC (identified)",
                   ("pso-offline",), _r3_ordering),)),
)
