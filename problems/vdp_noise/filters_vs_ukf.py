"""§4.5 wiring: the study ``vdp-filters-vs-ukf`` (FPI-1, FPI-2 and the UKFs over the noise
conditions and seeds, Tables 4.4/4.5) and the experiment of the same name (one controller, one
noise condition, one seed)."""
from __future__ import annotations

from dataclasses import dataclass

from workbench import StudyOptions, TrackingCaseExperiment, TrackingStudy, option
from workbench.blocks import NOISE_KINDS
from workbench_problems.vdp_noise.controllers import CONTROLLERS, NoiseCase, build_loop
from workbench_problems.vdp_noise.options import LoopOptions
from workbench_problems.vdp_noise.tables import CLAIMS, CONDITIONS, THESIS_TABLES, thesis_family

# default grid (≈ 4 min on 2 cores); the other equal-gain variants via --methods
MAIN_CONTROLLERS = ("fpi-1", "fpi-1-warmup", "fpi-2", "ukf-thesis", "ukf-thesis-2z", "ukf-standard", "ukf-thesis-2z-L12")


@dataclass(frozen=True, kw_only=True)
class FiltersStudyOptions(StudyOptions, LoopOptions):
    """§4.5 grid: FPI-1, FPI-2 and the UKFs over the noise conditions and seeds."""

    omega: float = option(2.0, "ω of q^N = 0.5 sin(ωt) + 0.08", unit="rad/s", low=0.0)


def _study_options(opts: FiltersStudyOptions) -> dict:
    return {**opts.loop_options(), "omega": opts.omega}


FILTERS_VS_UKF = TrackingStudy(
    name="vdp-filters-vs-ukf",
    description=("Thesis §4.5, Tables 4.4/4.5: FPI-1 (affine window + continuous FPI), FPI-2 (low pass + RFPT) "
                 "and FilterPy's UKF feeding a computed-torque PID, on the van der Pol oscillator (4.21), "
                 "Table 4.3; q^N = 0.5 sin(2t) + 0.08, 10 s from rest, first 2 s omitted; MAE/MSE of the "
                 "position and velocity tracking errors on the true plant state and on each method's estimate."),
    methods=MAIN_CONTROLLERS,
    known_methods=tuple(CONTROLLERS),
    conditions=CONDITIONS,
    case_type=NoiseCase,
    build_loop=build_loop,
    seeds=5,
    deterministic_conditions=("no noise",),
    base_case={"system": "vdp", "trace_every": 10},
    thesis=THESIS_TABLES,
    thesis_key=thesis_family,
    claims=CLAIMS,
    options=FiltersStudyOptions,
    case_options=_study_options,
)


@dataclass(frozen=True, kw_only=True)
class FiltersVsUKFOptions(LoopOptions):
    """§4.5: one chapter-4 controller under one noise condition and seed."""

    method: str = option("fpi-2", "controller + filter (a named controller)", choices=tuple(sorted(CONTROLLERS)))
    noise: str = option("gaussian", "measurement noise shape", choices=NOISE_KINDS)
    amplitude: float = option(1e-4, "noise amplitude (see scale_reading)", unit="m", low=0.0)
    seed: int = option(0, "noise seed (the same seed gives every method the same noise)", low=0)
    omega: float = option(2.0, "ω of q^N = 0.5 sin(ωt) + 0.08", unit="rad/s", low=0.0)


def one_case(opts: FiltersVsUKFOptions) -> dict:
    """The case of these options, as the study would store it."""
    return {"system": "vdp", "method": opts.method, "noise": opts.noise, "amplitude": opts.amplitude,
            "seed": opts.seed, "omega": opts.omega, **opts.loop_options()}


STUDIES = [FILTERS_VS_UKF]
EXPERIMENTS = [TrackingCaseExperiment(
    "vdp-filters-vs-ukf", "§4.5: one chapter-4 controller under one noise condition and seed (the study "
    "`workbench study vdp-filters-vs-ukf` runs the whole grid)", options=FiltersVsUKFOptions, section="§4.5",
    study=FILTERS_VS_UKF, case=one_case)]
