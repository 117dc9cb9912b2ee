"""The thesis' claims, one :class:`Claim` each: what the thesis reports about an experiment, the
runs that measure it (:data:`~workbench.experiments.thesis.runs.RUNS`), a ``measure`` that reads
the numbers from those runs' results — their summaries and the metrics they saved, computed by
the metric homes (:mod:`workbench.metrics`); the audit computes none of its own — and a
``judge`` (:mod:`.judges`), a pure function of those numbers returning a
:class:`~workbench.experiments.verdicts.Verdict`. :mod:`workbench.experiments.thesis.reproduce`
runs them (``workbench reproduce``).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping

from workbench.experiments.thesis import judges as J
from workbench.experiments.thesis.runs import RUNS, SIZES, Run
from workbench.experiments.verdicts import Verdict
from workbench.metrics.closed_loop import max_abs_difference

__all__ = ["Claim", "CLAIMS", "Run", "RUNS", "SIZES"]


@dataclass(frozen=True)
class Claim:
    """experiment: its name; claim: the outcome in words; thesis: what the thesis reports; runs:
    keys of :data:`RUNS`; measure(results) -> the judge's keyword arguments (results: run key →
    its Result); judge(**numbers) -> Verdict."""

    experiment: str
    claim: str
    thesis: str
    runs: tuple[str, ...]
    measure: Callable[[Mapping[str, Any]], dict[str, Any]]
    judge: Callable[..., Verdict]

    def verdict(self, results: Mapping[str, Any]) -> Verdict:
        """The judge's verdict on the numbers measured in ``results``, with those numbers."""
        numbers = self.measure(results)
        verdict = self.judge(**numbers)
        return verdict if verdict.numbers else Verdict(verdict.outcome, verdict.reason, verdict.reading, numbers,
                                                      verdict.readings)


# ---------------------------------------------------------------------------------------------- reading results
def _metrics(result, variant: str = "adaptive") -> dict:
    """metrics.json of a closed-loop result, one variant (:func:`workbench.metrics.closed_loop.extra_metrics`)."""
    return result.artifacts.get("metrics.json", {})[variant]


def _variant(result, variant: str) -> dict:
    """The summary of one variant of a closed-loop result (:func:`workbench.metrics.closed_loop.summarize`)."""
    return result.summary[variant] if variant in result.summary else result.summary


def _rms(result, variant: str, key: str = "rms_error_optimized") -> list:
    return _variant(result, variant)[key]


def _toy(r) -> dict:
    return r["toy"].summary["variants"]


def _study_verdicts(r, key: str) -> list[dict]:
    """The verdicts the study (or study experiment) ``key`` judged on the true state."""
    return [v for v in r[key].summary.get("verdicts", []) if v["error_on"] == "true"]


def _affine(r, motions: tuple[str, ...]) -> dict[str, bool | None]:
    """The noise-affine study's verdicts on the true state for ``motions``: "rival (motion)" → holds."""
    out = {}
    for v in _study_verdicts(r, "noise-affine"):
        motion = v["claim"].split(":")[0]
        if motion in motions:
            out[v["claim"].split(" better")[0].split(": ", 1)[1] + f" ({motion})"] = v["holds"]
    return out


_FILTERS = ("UKF best", "FPI-2 best", "the UKF's")


def _filters(r, number: int) -> dict:
    return {"verdicts": [v for v in _study_verdicts(r, "filters") if v["claim"].startswith(_FILTERS[number - 1])]}


def _penalties(r, read: Callable[[Any], tuple]) -> dict:
    return {label: read(r[key]) for key, label in (("furuta", "C_F = 0"), ("furuta-penalty", "C_F = 1000"))}


def _ik(r, key: str) -> dict:
    s = r[key].summary
    return {"max_joint_rate": s["max_joint_rate"], "range": s["position_error_range_m"]}


# ---------------------------------------------------------------------------------------------- the claims
CLAIMS: tuple[Claim, ...] = (
    Claim("toy-gram-schmidt", "the Newton–Raphson projection raises f to ≈ 140", "f ≈ 140 after the projection",
          ("toy",), lambda r: {"costs": [_toy(r)[k]["cost_after_projection"]
                                         for k in ("sequential", "single", "single-beta-1.1")]}, J.toy_projection),
    Claim("toy-gram-schmidt", "all three reductions reach the same local optimum", "f ≈ 50 at the end",
          ("toy", "toy-kkt"), lambda r: {
              "final": [v["cost_final"] for v in _toy(r).values()],
              "max_violation": max(v["max_violation"] for v in _toy(r).values()),
              "f_star": r["toy"].summary["reference_ipopt"]["cost"],
              "kkt": [(v["cost_final"], v["max_violation"]) for v in r["toy-kkt"].summary["variants"].values()]},
          J.toy_final),
    Claim("toy-gram-schmidt", "the single reduction is cheaper per iteration than the two-constraint one",
          "18–32 µs vs 75–100 µs per iteration", ("toy",),
          lambda r: {"ratio": _toy(r)["single"]["time_per_iteration_ratio_to_sequential"]}, J.toy_cheaper),
    Claim("toy-gram-schmidt", "G_β (β = 1.1) is costlier", "considerably costlier", ("toy",),
          lambda r: {"ratio": _toy(r)["single-beta-1.1"]["time_per_iteration_ratio_to_sequential"]
                     / _toy(r)["single"]["time_per_iteration_ratio_to_sequential"]}, J.toy_beta),
    Claim("arm-ik-reduced-gradient", "small Cartesian error on the simple trajectory", "−0.45 … +0.01 mm",
          ("ik-simple",), lambda r: dict(zip(("low", "high"), r["ik-simple"].summary["position_error_range_m"]),
                                         steps=r["ik-simple"].summary["steps"]), J.ik_simple),
    Claim("arm-ik-reduced-gradient", "jumps near singularities on the complex trajectory",
          "jumps at steps 173 (joint 2) and 665 (joint 6)", ("ik-complex",),
          lambda r: {"jumps": r["ik-complex"].summary["jumps"], "steps": r["ik-complex"].summary["steps"]},
          J.ik_complex),
    Claim("furuta-adaptive-rhc", "adaptive tracking of the optimised trajectory is precise",
          "precise tracking (Figs. 3.5–3.8)", ("furuta", "furuta-penalty"),
          lambda r: {"rms": _penalties(r, lambda res: (_rms(res, "adaptive"), _rms(res, "non_adaptive")))},
          J.furuta_precise),
    Claim("furuta-adaptive-rhc", "tracking forces much smaller than the optimisation's", "Fig. 3.8",
          ("furuta", "furuta-penalty"),
          lambda r: {"forces": _penalties(r, lambda res: (_variant(res, "adaptive")["max_abs_force"],
                                                          _metrics(res)["max_abs_force_optimized"]))},
          J.furuta_forces),
    Claim("furuta-lugre", "precise adaptive tracking despite unmodelled friction", "Figs. 3.9–3.12", ("lugre",),
          lambda r: {"adaptive": _rms(r["lugre"], "adaptive"), "non_adaptive": _rms(r["lugre"], "non_adaptive")},
          J.lugre_precise),
    Claim("furuta-lugre", "stick-slip visible in z", "Fig. 3.13", ("lugre",),
          lambda r: dict(zip(("low", "high"), _metrics(r["lugre"])["friction_z_range"])), J.lugre_z),
    Claim("scara-heavy-rhc", "set 1 ≈ set 2 in precision", "comparable precision", ("scara-1", "scara-2"),
          lambda r: {"set_1": _rms(r["scara-1"], "adaptive"), "set_2": _rms(r["scara-2"], "adaptive")}, J.scara_sets),
    Claim("scara-heavy-rhc", "α_min = 0.1 is much cheaper than 0.01", "much faster computation",
          ("scara-1", "scara-alpha-0.1"), lambda r: {
              "median_1e_2": r["scara-1"].summary["solve_time_median_s"],
              "median_1e_1": r["scara-alpha-0.1"].summary["solve_time_median_s"],
              "max_dq": max_abs_difference(*(r[k].logs["adaptive"]["q_optimized"] for k in ("scara-1", "scara-alpha-0.1")))},
          J.scara_alpha),
    Claim("scara-heavy-rhc", "Δ_u = 495 distorts the optimised trajectory, 500 far less", "Figs. 3.24–3.27",
          ("scara-du-495", "scara-du-500"),
          lambda r: {f"rms_{du}": _metrics(r[f"scara-du-{du}"])["error_nominal_vs_optimized"]["rms"] for du in (495, 500)},
          J.scara_du),
    Claim("arm-ik-rhc", "the fast motion is tracked with joint rates ≈ ±10", "joint rates ≈ ±10 rad/s",
          ("ik-rhc",), lambda r: {"max_joint_rate": _ik(r, "ik-rhc")["max_joint_rate"],
                                  **dict(zip(("low", "high"), _ik(r, "ik-rhc")["range"]))}, J.ik_rhc_rates),
    Claim("arm-ik-rhc", "the relaxed setting trades precision for smaller joint rates", "Figs. 3.32–3.35",
          ("ik-rhc", "ik-rhc-relaxed"), lambda r: {
              "basic_rate": _ik(r, "ik-rhc")["max_joint_rate"], "basic_range": _ik(r, "ik-rhc")["range"],
              "relaxed_rate": _ik(r, "ik-rhc-relaxed")["max_joint_rate"],
              "relaxed_range": _ik(r, "ik-rhc-relaxed")["range"]}, J.ik_rhc_relaxed),
    Claim("vdp-saturation", "windup without the scheme at big amplitude", "Figs. 3.44–3.47",
          ("vdp-big", "vdp-big-off"), lambda r: {
              "integral_on": _metrics(r["vdp-big"])["max_abs_error_integral"][0],
              "integral_off": _metrics(r["vdp-big-off"])["max_abs_error_integral"][0],
              "deformed_on": _metrics(r["vdp-big"])["max_abs_qdd_deformed"][0],
              "deformed_off": _metrics(r["vdp-big-off"])["max_abs_qdd_deformed"][0]}, J.windup),
    Claim("vdp-saturation", "no windup with the scheme", "Figs. 3.48–3.51", ("vdp-big", "vdp-big-off"),
          lambda r: {"with_scheme": _rms(r["vdp-big"], "adaptive", "rms_error_nominal")[0],
                     "without": _rms(r["vdp-big-off"], "adaptive", "rms_error_nominal")[0]}, J.no_windup),
    Claim("vdp-saturation", "small amplitude unaffected by the scheme", "Figs. 3.52–3.55",
          ("vdp-small", "vdp-small-off"),
          lambda r: {"with_scheme": _rms(r["vdp-small"], "adaptive", "rms_error_nominal")[0],
                     "without": _rms(r["vdp-small-off"], "adaptive", "rms_error_nominal")[0]}, J.small_unaffected),
    Claim("vdp-noise-affine", "adaptivity helps for fast and slow motion", "§4.4", ("noise-affine",),
          lambda r: {"adaptive_better": _affine(r, ("fast", "slow"))}, J.affine_helps),
    Claim("vdp-noise-affine", "for very slow motion plain PID is better", "§4.4", ("noise-affine",),
          lambda r: {"pid_better": _affine(r, ("very-slow",))}, J.affine_very_slow),
    Claim("vdp-filters-vs-ukf", "UKF best without noise", "Table 4.4", ("filters",), lambda r: _filters(r, 1),
          J.filters_claim),
    Claim("vdp-filters-vs-ukf", "FPI-2 best at Gaussian 1e-4 and logistic 1e-4", "Tables 4.4, 4.5", ("filters",),
          lambda r: _filters(r, 2), J.filters_claim),
    Claim("vdp-pso-online", "precise tracking with online identification", "error ≈ within ±0.05 m after the "
          "transient", ("pso-online",),
          lambda r: {"error_range": r["pso-online"].summary["tracking_error_range"]["identification"],
                     "settle": r["pso-online"].options.settle}, J.pso_tracking),
    Claim("vdp-pso-online", "only the parameter combinations that matter are identified", "§5.1.2",
          ("pso-online",), lambda r: {
              "combinations": {n: v["relative_error"]
                               for n, v in r["pso-online"].artifacts["details.json"]["combinations"].items()},
              "parameters": r["pso-online"].summary["relative_errors"]}, J.pso_combinations),
    Claim("robot3-pso-offline", "the parameters are almost exactly identified", "Fig. 5.29", ("pso-offline",),
          lambda r: {"relative_errors": r["pso-offline"].summary["relative_errors"]}, J.r3_parameters),
    Claim("robot3-pso-offline", "adaptive CTC with the identified model tracks best",
          "identification −0.01…0.0075 m, non-adaptive CTC ±0.02 m, adaptive CTC −0.008…0.004 m", ("pso-offline",),
          lambda r: {"ranges": r["pso-offline"].summary["tracking_error_range"]}, J.r3_ranges),
)
