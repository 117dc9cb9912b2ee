"""§4.2–4.4 wiring: the study and experiment ``vdp-noise-affine`` — continuous FPI (4.4) with the
affine moving-window cascade against the non-adaptive PID on the modified van der Pol (3.38),
Table 4.1, over fast / slow / very slow motion without and with uniform noise.

Where the thesis is silent (named defaults): the motions fast 0.5 sin(2t), slow 0.5 sin(0.5t),
very slow 0.5 sin(0.05t); the affine window L = 30 also in §4.4.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from workbench.experiments.experiment import Experiment, RunContext, register_experiment
from workbench.experiments.verdicts import outperforms
from workbench.experiments.options import option
from workbench.experiments.result import ExperimentResult
from workbench.experiments.grid.study import StudyDefinition, StudyOptions, register_study
from workbench_problems.vdp_noise.filters_vs_ukf import study_figures
from workbench_problems.vdp_noise.methods import METHODS, run_case
from workbench_problems.vdp_noise.options import AffineLoopOptions

MOTIONS = {"fast": 2.0, "slow": 0.5, "very-slow": 0.05}  # ω [rad/s] of q^N = 0.5 sin(ωt)
NA_4_4 = 6e-3  # N_A [m] of the uniform noise N_A·(0.5 − U[0,1]), §4.4
#: §4.4's outcome: adaptivity helps for fast and slow motion (also with noise); for very slow motion the plain PID is better
EXPECTED_WINNER = {"fast": "affine-adaptive", "slow": "affine-adaptive", "very-slow": "affine-pid"}


def affine_conditions(amplitude: float = NA_4_4) -> dict:
    out = {}
    for motion, omega in MOTIONS.items():
        out[f"{motion}: no noise"] = {"noise": "none", "amplitude": 0.0, "omega": omega, "motion": motion}
        out[f"{motion}: uniform"] = {"noise": "uniform", "amplitude": amplitude, "omega": omega, "motion": motion}
    return out


def affine_verdicts(summary: dict) -> list[dict]:
    """§4.4's outcome per condition and error measure (:data:`EXPECTED_WINNER`), judged on MAE and
    MSE of the position error."""
    out = []
    for err in ("true", "estimate"):
        for cond in summary["conditions"]:
            winner = EXPECTED_WINNER.get(cond.split(":")[0])
            other = "affine-pid" if winner == "affine-adaptive" else "affine-adaptive"
            holds, reason = outperforms(summary, err, cond, winner, [other])
            out.append({"claim": f"{cond}: {winner} better", "error_on": err, "holds": holds, "reason": reason})
    return out


@dataclass(frozen=True, kw_only=True)
class AffineStudyOptions(StudyOptions, AffineLoopOptions):
    """§4.4 grid: continuous FPI + affine window against the non-adaptive PID over the motions."""


NOISE_AFFINE = register_study(StudyDefinition(
    name="vdp-noise-affine",
    description=("Thesis §4.2–4.4: continuous FPI (4.4) (A = −1, w = 6, τ = 1e-3, Λ = 6) with the affine "
                 "moving-window cascade (L = 30) against the non-adaptive PID (Λ = 6), modified van der Pol "
                 "(3.38) with Table 4.1, uniform noise N_A·(0.5 − U[0,1]), N_A = 6e-3 m (scale reading "
                 "'parameter' by default: N_A is the width, as §4.4 writes it); q^N = 0.5 sin(ωt), ω = 2 / 0.5 "
                 "/ 0.05 rad/s for fast / slow / very slow motion."),
    methods=("affine-adaptive", "affine-pid"),
    known_methods=tuple(METHODS),
    conditions=affine_conditions(),
    run_case=run_case,
    seeds=3,
    deterministic_conditions=tuple(c for c in affine_conditions() if c.endswith("no noise")),
    base_case={"system": "drag", "shift": 0.0, "trace_every": 10, "scale_reading": "parameter"},
    figures=study_figures,
    verdicts=affine_verdicts,
    options=AffineStudyOptions,
    case_options=lambda opts: opts.loop_options(),
))


@dataclass(frozen=True, kw_only=True)
class NoiseAffineOptions(AffineLoopOptions):
    """§4.4: the 2 methods × 3 motions × {no noise, uniform 6e-3} grid, through the study runner."""

    seeds: int = option(1, "noise seeds per noisy condition (0, 1, …)", low=1)
    workers: int | None = option(None, "parallel worker processes (None: all cores)", low=1)


def _run_noise_affine(opts: NoiseAffineOptions, context: RunContext) -> ExperimentResult:
    """The §4.4 grid (2 methods × 3 motions × {no noise, uniform 6e-3}) through the study runner."""
    import tempfile

    from workbench.experiments.grid.runner import GridInterrupted
    from workbench.experiments.grid.study import run_study
    with tempfile.TemporaryDirectory() as tmp:
        work = context.workdir or Path(tmp)
        try:
            summary = run_study(NOISE_AFFINE, work, seeds=opts.seeds, workers=opts.workers,
                                options=opts.loop_options(), progress=context.progress)
        except GridInterrupted as exc:  # say where the runs are, or that none were kept
            if context.workdir is None:
                raise KeyboardInterrupt("interrupted: nothing kept (no output folder: give one to make the run "
                                        "resumable)") from None
            raise GridInterrupted(exc.outcome, f"run it again with the same output folder ({work})") from None
        artifacts = {name: (work / name).read_text() for name in ("study.json", "study.md")}
        figures = {Path(f).stem: Path(f).read_bytes() for f in summary["figures"]}
    out = {k: summary[k] for k in ("study", "aggregate", "verdicts", "figures", "wall_time_s", "out")}
    lines = [f"vdp-noise-affine (§4.4): {summary['computed']} runs computed, {summary['reused']} reused, "
             f"{summary['wall_time_s']:.1f} s"]
    for v in summary.get("verdicts", []):
        state = "holds" if v["holds"] else ("n/a" if v["holds"] is None else "FAILS")
        lines.append(f"  [{state}] {v['claim']} (error on {v['error_on']})")
    return ExperimentResult("experiment", out, {"experiment": "vdp-noise-affine", "options": opts.to_dict()},
                            figures, artifacts, experiment="vdp-noise-affine", options=opts, lines=lines)


register_experiment(Experiment(
    "vdp-noise-affine", "§4.4: continuous FPI + affine window vs non-adaptive PID, fast / slow / very slow motion, "
    "without and with uniform noise N_A = 6e-3 (one seed; the study runs more)", NoiseAffineOptions,
    _run_noise_affine, section="§4.4"))
