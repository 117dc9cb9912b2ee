"""The offline-PSO identification experiment of thesis §5.2, for any system a problem supplies.

1. *Teaching*: an FPI controller (e.g. the abstract rotation, Algorithm 1) with the original
   approximate model tracks a teaching trajectory on the exact plant;
2. *identification*: the thesis' PSO (5.2) fits θ to ``samples`` evenly spaced visited points
   of that log (the improved model is not used by the teaching controller);
3. *verification*: the non-adaptive and the adaptive CTC with the identified model, and the
   non-adaptive CTC with the original model, track the same trajectory (§5.2.3 II).

Reported: identified vs exact parameters, the tracking-error ranges, the PSO's costs, the
identifiability at the identified point and (``baselines``) pyswarms / differential
evolution / least squares on the same cost with the same iteration budget. A problem file
declares an :class:`OfflinePSOExperiment`: its options (fields listed in :class:`OfflinePSOSettings`) and
``system(options) -> OfflineSystem``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Protocol

import numpy as np
import pandas as pd

from workbench.blocks.control.fpi import Deformation
from workbench.blocks.identification import IdentificationCost, identifiability
from workbench.blocks.identification.baselines import run_baselines
from workbench.blocks.identification.offline import data_from_log, identify
from workbench.core.model import Model
from workbench.experiments.experiment import Experiment, RunContext
from workbench.experiments.identification.runs import error_ranges_or_none, track
from workbench.metrics.identification import relative_errors, rms_tracking_error
from workbench.experiments.result import ExperimentResult

__all__ = ["OfflineSystem", "OfflinePSOSettings", "OfflinePSOExperiment", "run_offline_pso"]


@dataclass(frozen=True)
class OfflineSystem:
    """What a problem supplies to the offline experiment (its data and readings).

    name: the experiment's name; model: with variants ``exact`` (plant) and ``approximate``
    (the original model); reference(t) -> (q^N, q̇^N, q̈^N): the teaching trajectory; x0:
    initial state; deformation(): a fresh FPI deformation per adaptive run; identified:
    parameter names θ; scenario: the summary's scenario line; title: the text summary's first
    line (the PSO's cost and iterations are appended); teaching_label: the teaching run's label.
    """

    name: str
    model: Model
    reference: Callable[[float], tuple]
    x0: np.ndarray
    deformation: Callable[[], Deformation]
    identified: tuple[str, ...]
    scenario: str
    title: str
    teaching_label: str = "teaching: abstract rotation, approximate model"
    adaptive_label: str = "adaptive CTC (Alg. 1), identified model"


class OfflinePSOSettings(Protocol):
    """The option fields :func:`run_offline_pso` reads (a problem's ``Options`` class has them)."""

    duration: float
    dt: float
    Lambda: float
    particles: int
    iterations: int
    samples: int
    c1: float
    c2: float
    c3: float
    c4: float
    init: str
    spread: float
    rand: str
    boundary: str
    bounds: tuple[float, float]
    seed: int
    baselines: bool

    def to_dict(self) -> dict: ...


@dataclass(frozen=True, kw_only=True)
class OfflinePSOExperiment(Experiment):
    """The §5.2 experiment on the system a problem supplies: ``system(options) -> OfflineSystem``
    (its model, trajectory, deformation and labels for these options), run by :func:`run_offline_pso`."""

    system: Callable[[Any], OfflineSystem]
    run: Callable[[Any, RunContext], Any] = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "run", self._run)

    def _run(self, options: Any, context: RunContext) -> ExperimentResult:
        return run_offline_pso(self.system(options), options, context)


def run_offline_pso(system: OfflineSystem, opts: OfflinePSOSettings, context: RunContext) -> ExperimentResult:
    """§5.2: teaching run (FPI, approximate model) → PSO (5.2) on its log → CTC runs."""
    names, model, reference = tuple(system.identified), system.model, system.reference
    steps = int(round(opts.duration / opts.dt))
    progress = context.progress
    common = dict(steps=steps, dt=opts.dt, x0=system.x0, Lambda=opts.Lambda)
    teaching = track(model, reference, "approximate", system.deformation(), progress=progress and "teaching",
                     label=system.teaching_label, **common)
    if not teaching.finite:
        raise ValueError(f"teaching run stopped: {teaching.summary()}")
    cost = IdentificationCost(model, names, base="approximate")
    theta_hat, truth = cost.theta_of("approximate"), cost.theta_of("exact")
    lower, upper = theta_hat * opts.bounds[0], theta_hat * opts.bounds[1]
    data = data_from_log(teaching).subsample(opts.samples)
    result = identify(cost, data, lower=lower, upper=upper, estimate=theta_hat, n_particles=opts.particles,
                      iterations=opts.iterations, c1=opts.c1, c2=opts.c2, c3=opts.c3, c4=opts.c4, seed=opts.seed,
                      init=opts.init, spread=opts.spread, rand=opts.rand, boundary=opts.boundary, progress=progress)
    p_identified = cost.full_parameters(result.x)
    ctc = track(model, reference, p_identified, None, progress=progress and "CTC (identified)",
                label="non-adaptive CTC, identified model", **common)
    adaptive = track(model, reference, p_identified, system.deformation(),
                     progress=progress and "adaptive CTC (identified)", label=system.adaptive_label, **common)
    ctc_original = track(model, reference, "approximate", None, progress=progress and "CTC (original)",
                         label="non-adaptive CTC, original approximate model", **common)
    logs = {"teaching (adaptive, original model)": teaching, "non-adaptive CTC, identified": ctc,
            "adaptive CTC, identified": adaptive, "non-adaptive CTC, original model": ctc_original}
    stopped: dict[str, str] = {}
    summary = {
        "scenario": system.scenario,
        "true_parameters": dict(zip(names, truth.tolist())),
        "identified": dict(zip(names, result.x.tolist())),
        "relative_errors": relative_errors(names, result.x, truth),
        "tracking_error_range": {key: error_ranges_or_none(lg, 0.0, stopped, key) for key, lg in
                                 (("identification", teaching), ("ctc_identified", ctc),
                                  ("adaptive_ctc_identified", adaptive))},
    }
    details = {
        "summary": summary, "config": opts.to_dict(),
        "pso": {"cost": result.cost, "cost_at_truth": cost(truth, data), "cost_at_initial_model": cost(theta_hat, data),
                "iterations": result.iterations, "evaluations": result.n_evaluations,
                "non_finite": result.non_finite, "wall_time": result.wall_time, "samples": data.n_samples},
        "tracking_error_range_ctc_original_model": error_ranges_or_none(ctc_original, 0.0, stopped, "ctc_original"),
        "tracking_error_rms": {k: rms_tracking_error(v) for k, v in logs.items()},
        "identifiability": identifiability(cost, result.x, data).as_dict(), "stopped_runs": stopped,
        "note": "tracking_error_range: per joint [min, max] of q^N − q over the whole run [rad]",
    }
    if opts.baselines:
        details["baselines"] = run_baselines(cost, data, lower, upper, theta_hat, seed=opts.seed,
                                             n_particles=opts.particles, iterations=opts.iterations,
                                             truth=truth)  # the same iteration budget as (5.2)
    history = pd.DataFrame({"iteration": np.arange(len(result.history_cost)), "cost": result.history_cost,
                            **{n: np.asarray(result.history_x)[:, i] for i, n in enumerate(names)}})
    lines = [f"{system.title}: PSO (5.2) cost {result.cost:.4g} after {result.iterations} iterations",
             "  identified: " + ", ".join(f"{n} {summary['identified'][n]:.4g} ({summary['relative_errors'][n]:+.1%})"
                                          for n in names)]
    for key, rng in summary["tracking_error_range"].items():
        lines.append(f"  {key}: " + ("stopped" if rng is None else
                                     "max |q^N − q| " + " ".join(f"{max(abs(a), abs(b)):.3g}" for a, b in rng) + " rad"))
    for k, v in details.get("baselines", {}).items():
        lines.append(f"  baseline {k}: cost {v['cost']:.3g}, max |rel. error| "
                     f"{max(abs(x) for x in v['relative_errors'].values()):.2e}, {v['wall_time']:.1f} s")
    saved = {"log_teaching": teaching, "log_ctc": ctc, "log_adaptive_ctc": adaptive, "log_ctc_original": ctc_original}
    titles = dict(zip((k.removeprefix("log_") for k in saved), logs))  # the figure's titles of the logs
    return ExperimentResult("simulation", summary, {"experiment": system.name, "options": opts.to_dict(),
                                                    "log_titles": titles}, ("pso-offline",),
                            {"details.json": details, "pso_history.csv": history}, experiment=system.name,
                            options=opts, logs=saved, lines=lines)
