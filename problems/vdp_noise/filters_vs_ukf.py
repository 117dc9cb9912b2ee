"""§4.5 wiring: the study ``vdp-filters-vs-ukf`` (FPI-1, FPI-2 and the UKFs over the noise
conditions and seeds, Tables 4.4/4.5) and the experiment of the same name (one method, one
noise condition, one seed)."""
from __future__ import annotations

from dataclasses import dataclass

from workbench.blocks.sensors import NOISE_KINDS
from workbench.experiments.experiment import Experiment, RunContext, register_experiment
from workbench.experiments.options import option
from workbench.experiments.result import ExperimentResult
from workbench.experiments.grid.study import StudyDefinition, StudyOptions, register_study
from workbench_problems.vdp_noise.methods import METHODS, TRANSIENT, run_case
from workbench_problems.vdp_noise.options import LoopOptions
from workbench_problems.vdp_noise.tables import CONDITIONS, THESIS_TABLES, thesis_family, verdicts

# default grid (≈ 4 min on 2 cores); the other equal-gain variants via --methods
MAIN_METHODS = ("fpi-1", "fpi-1-warmup", "fpi-2", "ukf-thesis", "ukf-thesis-2z", "ukf-standard", "ukf-thesis-2z-L12")


def study_figures(results: list[dict]) -> dict:
    """Per condition (first seed) the panels of Figs. 4.10–4.21."""
    from workbench.report.figures.noise import condition_error_figures

    transient = float(results[0]["case"].get("transient", TRANSIENT)) if results else TRANSIENT
    return condition_error_figures(results, transient)


@dataclass(frozen=True, kw_only=True)
class FiltersStudyOptions(StudyOptions, LoopOptions):
    """§4.5 grid: FPI-1, FPI-2 and the UKFs over the noise conditions and seeds."""

    omega: float = option(2.0, "ω of q^N = 0.5 sin(ωt) + 0.08", unit="rad/s", low=0.0)


def _study_options(opts: FiltersStudyOptions) -> dict:
    return {**opts.loop_options(), "omega": opts.omega}


FILTERS_VS_UKF = register_study(StudyDefinition(
    name="vdp-filters-vs-ukf",
    description=("Thesis §4.5, Tables 4.4/4.5: FPI-1 (affine window + continuous FPI), FPI-2 (low pass + RFPT) "
                 "and FilterPy's UKF feeding a computed-torque PID, on the van der Pol oscillator (4.21), "
                 "Table 4.3; q^N = 0.5 sin(2t) + 0.08, 10 s from rest, first 2 s omitted; MAE/MSE of the "
                 "position and velocity tracking errors on the true plant state and on each method's estimate."),
    methods=MAIN_METHODS,
    known_methods=tuple(METHODS),
    conditions=CONDITIONS,
    run_case=run_case,
    seeds=5,
    deterministic_conditions=("no noise",),
    base_case={"system": "vdp", "trace_every": 10},
    thesis=THESIS_TABLES,
    thesis_key=thesis_family,
    figures=study_figures,
    verdicts=verdicts,
    options=FiltersStudyOptions,
    case_options=_study_options,
))


@dataclass(frozen=True, kw_only=True)
class FiltersVsUKFOptions(LoopOptions):
    """§4.5: one chapter-4 method under one noise condition and seed."""

    method: str = option("fpi-2", "controller + filter (a named method)", choices=tuple(sorted(METHODS)))
    noise: str = option("gaussian", "measurement noise shape", choices=NOISE_KINDS)
    amplitude: float = option(1e-4, "noise amplitude (see scale_reading)", unit="m", low=0.0)
    seed: int = option(0, "noise seed (the same seed gives every method the same noise)", low=0)
    omega: float = option(2.0, "ω of q^N = 0.5 sin(ωt) + 0.08", unit="rad/s", low=0.0)


def _thesis_values(opts: FiltersVsUKFOptions) -> dict | None:
    """The thesis' Table 4.4/4.5 values of the method's family under the same condition, if any."""
    cond = next((c for c, v in CONDITIONS.items() if v["noise"] == opts.noise and v["amplitude"] == opts.amplitude), "")
    return THESIS_TABLES.get(cond, {}).get(thesis_family(opts.method) or "", None)


def _run_filters_vs_ukf(opts: FiltersVsUKFOptions, context: RunContext) -> ExperimentResult:
    case = {"system": "vdp", "method": opts.method, "noise": opts.noise, "amplitude": opts.amplitude,
            "seed": opts.seed, "omega": opts.omega, **opts.loop_options()}
    result = run_case(case, keep_log=True)
    log = result.pop("log")
    figures = {}
    if context.figures:
        from workbench.report.figures.noise import tracking_run_figure
        title = f"{case['method']}, {case['noise']} {case['amplitude']:g}, seed {case['seed']}"
        figures["run"] = tracking_run_figure(log, title, float(case.get("transient", TRANSIENT)))
    summary = {"experiment": "vdp-filters-vs-ukf", "case": case, "status": result["status"],
               "diverged": result["diverged"], "divergence": result.get("divergence"),
               "filter_failures": result["filter_failures"], "filter_resets": result["filter_resets"],
               "metrics": result["metrics"], "thesis": _thesis_values(opts),
               "filter_report": result["filter_report"], "files": ["log.nc"] + (["run.png"] if figures else [])}
    m = result["metrics"].get("true", {})
    lines = [f"vdp-filters-vs-ukf {opts.method}, {opts.noise} noise {opts.amplitude:g} m, seed {opts.seed}: "
             f"{'DIVERGED (' + str(result.get('divergence')) + ')' if result['diverged'] else 'completed'}"]
    if m:
        lines.append(f"  true state: MAE q {m['mae_q']:.3g} m, MSE q {m['mse_q']:.3g} m², MAE q̇ {m['mae_qd']:.3g} m/s")
    if summary["thesis"]:
        t = summary["thesis"]
        lines.append(f"  thesis ({thesis_family(opts.method)}): MAE q {t['mae_q']:.3g}, MSE q {t['mse_q']:.3g}, "
                     f"MAE q̇ {t['mae_qd']:.3g}")
    if result["filter_failures"]:
        lines.append(f"  filter failures: {result['filter_failures']} (resets {result['filter_resets']})")
    return ExperimentResult("experiment", summary, {"experiment": "vdp-filters-vs-ukf", "case": case}, figures,
                            experiment="vdp-filters-vs-ukf", options=opts, logs={"log": log}, lines=lines)


register_experiment(Experiment(
    "vdp-filters-vs-ukf", "§4.5: one chapter-4 method under one noise condition and seed (the study "
    "`workbench study vdp-filters-vs-ukf` runs the whole grid)", FiltersVsUKFOptions, _run_filters_vs_ukf,
    section="§4.5"))
