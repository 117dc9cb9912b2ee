"""§4.2–4.4 wiring: the study and experiment ``vdp-noise-affine`` — continuous FPI (4.4) with the
affine moving-window cascade against the non-adaptive PID on the modified van der Pol (3.38),
Table 4.1, over fast / slow / very slow motion without and with uniform noise.

Where the thesis is silent (named defaults): the motions fast 0.5 sin(2t), slow 0.5 sin(0.5t),
very slow 0.5 sin(0.05t); the affine window L = 30 also in §4.4.
"""
from __future__ import annotations

from dataclasses import dataclass

from workbench import Outperforms, StudyExperiment, StudyOptions, TrackingStudy, option
from workbench_problems.vdp_noise.controllers import CONTROLLERS, NoiseCase, build_loop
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


def expected_outcome(condition: str) -> Outperforms:
    """§4.4's claim for one condition: its motion's expected winner (:data:`EXPECTED_WINNER`) below
    the other controller on MAE and MSE of the position error."""
    winner = EXPECTED_WINNER[condition.split(":")[0]]
    other = "affine-pid" if winner == "affine-adaptive" else "affine-adaptive"
    return Outperforms(f"{condition}: {winner} better", winner=winner, rivals=(other,), conditions=(condition,))


AFFINE_CLAIMS = tuple(expected_outcome(c) for c in affine_conditions())


@dataclass(frozen=True, kw_only=True)
class AffineStudyOptions(StudyOptions, AffineLoopOptions):
    """§4.4 grid: continuous FPI + affine window against the non-adaptive PID over the motions."""


NOISE_AFFINE = TrackingStudy(
    name="vdp-noise-affine",
    description=("Thesis §4.2–4.4: continuous FPI (4.4) (A = −1, w = 6, τ = 1e-3, Λ = 6) with the affine "
                 "moving-window cascade (L = 30) against the non-adaptive PID (Λ = 6), modified van der Pol "
                 "(3.38) with Table 4.1, uniform noise N_A·(0.5 − U[0,1]), N_A = 6e-3 m (scale reading "
                 "'parameter' by default: N_A is the width, as §4.4 writes it); q^N = 0.5 sin(ωt), ω = 2 / 0.5 "
                 "/ 0.05 rad/s for fast / slow / very slow motion."),
    methods=("affine-adaptive", "affine-pid"),
    known_methods=tuple(CONTROLLERS),
    conditions=affine_conditions(),
    case_type=NoiseCase,
    build_loop=build_loop,
    seeds=3,
    deterministic_conditions=tuple(c for c in affine_conditions() if c.endswith("no noise")),
    base_case={"system": "drag", "shift": 0.0, "trace_every": 10, "scale_reading": "parameter"},
    claims=AFFINE_CLAIMS,
    options=AffineStudyOptions,
    case_options=lambda opts: opts.loop_options(),
)


@dataclass(frozen=True, kw_only=True)
class NoiseAffineOptions(AffineLoopOptions):
    """§4.4: the 2 controllers × 3 motions × {no noise, uniform 6e-3} grid, through the study runner."""

    seeds: int = option(1, "noise seeds per noisy condition (0, 1, …)", low=1)
    workers: int | None = option(None, "parallel worker processes (None: all cores)", low=1)


STUDIES = [NOISE_AFFINE]
EXPERIMENTS = [StudyExperiment(
    "vdp-noise-affine", "§4.4: continuous FPI + affine window vs non-adaptive PID, fast / slow / very slow motion, "
    "without and with uniform noise N_A = 6e-3 (one seed; the study runs more)", options=NoiseAffineOptions,
    section="§4.4", study=NOISE_AFFINE)]
