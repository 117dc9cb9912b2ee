"""The online-PSO identification experiment of thesis §5.1.2, for any system a problem supplies.

RFPT-type FPI control (3.14) tracks the nominal trajectory while the thesis' PSO (5.2) fits
the last ``window`` visited points and replaces the controller's approximate model every
``period`` steps (:class:`~workbench.blocks.identification.online.OnlineIdentification`);
afterwards the non-adaptive CTC and the adaptive CTC track the same trajectory with the final
model. Reported: identified vs exact parameters and the combinations the dynamics depend on,
the tracking-error ranges after ``settle``, the identifiability of the last window and of the
whole log, and (``baselines``) offline fits of the whole log by the thesis' PSO and the library
baselines. A problem file declares an :class:`OnlinePSOExperiment`: its options (fields listed in
:class:`OnlinePSOSettings`) and ``system(options) -> OnlineSystem``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Protocol

import numpy as np
import pandas as pd

from workbench.blocks.control.fpi import Deformation
from workbench.blocks.identification import identifiability
from workbench.blocks.identification.baselines import run_baselines
from workbench.blocks.identification.offline import data_from_log, identify
from workbench.core.model import Model
from workbench.experiments.experiment import Experiment, RunContext
from workbench.experiments.identification.runs import error_ranges_or_none, run_online, track
from workbench.metrics.identification import error_ranges, relative_deformation, relative_errors
from workbench.experiments.result import ExperimentResult

__all__ = ["OnlineSystem", "OnlinePSOSettings", "OnlinePSOExperiment", "run_online_pso"]


@dataclass(frozen=True)
class OnlineSystem:
    """What a problem supplies to the online experiment (its data and readings).

    name: the experiment's name; model: with variants ``exact`` (plant) and ``approximate``
    (the controller's initial model); reference(t) -> (q^N, q̇^N, q̈^N); x0: initial state;
    deformation(): a fresh FPI deformation per run (e.g. RFPT (3.14)); identified: parameter
    names θ; c4: the random term of (5.2); combinations(θ) -> {name: value}: the parameter
    combinations the dynamics depend on, with their exponents of θ (for the identifiability
    report); scenario: the summary's scenario line; title: the first line of the text summary;
    controller: the deformation's name in the runs' labels.
    """

    name: str
    model: Model
    reference: Callable[[float], tuple]
    x0: np.ndarray
    deformation: Callable[[], Deformation]
    identified: tuple[str, ...]
    c4: float
    combinations: Callable[[Any], Mapping[str, float]]
    combination_exponents: Mapping[str, tuple] | None
    scenario: str
    title: str
    controller: str = "RFPT"


class OnlinePSOSettings(Protocol):
    """The option fields :func:`run_online_pso` reads (a problem's ``Options`` class has them)."""

    duration: float
    dt: float
    settle: float
    Lambda: float
    c1: float
    c2: float
    c3: float
    window: int
    period: int
    iterations_per_step: int
    particles: int
    init: str
    spread: float
    rand: str
    boundary: str
    bounds: tuple[float, float]
    rescore: bool
    replace: str
    seed: int
    baselines: bool

    def to_dict(self) -> dict: ...


@dataclass(frozen=True, kw_only=True)
class OnlinePSOExperiment(Experiment):
    """The §5.1.2 experiment on the system a problem supplies: ``system(options) -> OnlineSystem``
    (its model, trajectory, deformation and labels for these options), run by :func:`run_online_pso`."""

    system: Callable[[Any], OnlineSystem]
    run: Callable[[Any, RunContext], Any] = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "run", self._run)

    def _run(self, options: Any, context: RunContext) -> ExperimentResult:
        return run_online_pso(self.system(options), options, context)


def run_online_pso(system: OnlineSystem, opts: OnlinePSOSettings, context: RunContext) -> ExperimentResult:
    """§5.1.2: FPI control with online PSO; then CTC / adaptive CTC with the final model."""
    names, model, reference, x0 = tuple(system.identified), system.model, system.reference, system.x0
    steps = int(round(opts.duration / opts.dt))
    progress = context.progress
    log, controller = run_online(
        model, reference, system.deformation(), steps=steps, dt=opts.dt, x0=x0, Lambda=opts.Lambda,
        identified=names, bounds_factors=tuple(opts.bounds),
        progress=progress and f"{system.controller} + online PSO",
        window=opts.window, period=opts.period, iterations_per_step=opts.iterations_per_step,
        n_particles=opts.particles, c1=opts.c1, c2=opts.c2, c3=opts.c3, c4=system.c4, seed=opts.seed,
        init=opts.init, spread=opts.spread, rand=opts.rand, boundary=opts.boundary, rescore=opts.rescore,
        replace=opts.replace)
    if not log.finite:
        raise ValueError(f"online run stopped: {log.summary()}")
    cost = controller.cost
    truth = cost.theta_of("exact")
    identified = log["theta_model"][-1]
    p_identified = cost.full_parameters(identified)
    common = dict(steps=steps, dt=opts.dt, x0=x0, Lambda=opts.Lambda)
    ctc = track(model, reference, p_identified, None, progress=progress and "CTC (identified)",
                label="non-adaptive CTC, identified model", **common)
    adaptive = track(model, reference, p_identified, system.deformation(),
                     progress=progress and f"{system.controller} CTC (identified)",
                     label=f"adaptive ({system.controller}) CTC, identified model", **common)
    # the same adaptive controller with the initial approximate model and no identification: the
    # deformation it needs is what identification should have made small (§5.1.2: "only little
    # extent of adaptive deformation was necessary")
    initial = track(model, reference, cost.full_parameters(cost.theta_of("approximate")), system.deformation(),
                    progress=progress and f"{system.controller} CTC (initial model)",
                    label=f"adaptive ({system.controller}) CTC, initial approximate model", **common)
    settle = float(opts.settle)
    summary = {
        "scenario": system.scenario,
        "true_parameters": dict(zip(names, truth.tolist())),
        "identified": dict(zip(names, identified.tolist())),
        "relative_errors": relative_errors(names, identified, truth),
        "tracking_error_range": {},
    }
    stopped: dict[str, str] = {}
    for key, lg in (("identification", log), ("ctc_identified", ctc), ("adaptive_ctc_identified", adaptive)):
        rng = error_ranges_or_none(lg, settle, stopped, key)
        summary["tracking_error_range"][key] = None if rng is None else rng[0]
    # Identifiability: the last window the swarm saw vs the whole log, both at the truth.
    data_all = data_from_log(log)
    last_window = data_all.window(length=opts.window)
    whole = data_all.subsample(500)
    combs = system.combination_exponents
    ident_window = identifiability(cost, truth, last_window, combinations=combs)
    ident_whole = identifiability(cost, truth, whole, combinations=combs)
    comb_true, comb_id = system.combinations(truth), system.combinations(identified)
    details = {
        "summary": summary, "config": opts.to_dict(),
        "stopped_runs": stopped, "c4": system.c4, "replacements": len(controller.replacements),
        "combinations": {n: {"exact": comb_true[n], "identified": comb_id[n],
                             "relative_error": comb_id[n] / comb_true[n] - 1} for n in comb_true},
        "cost_of_identified_on_last_window": cost(identified, last_window),
        "cost_of_identified_on_whole_log": cost(identified, whole),
        "tracking_error_range_whole_run": {"identification": error_ranges(log)[0]},
        "deformation_after_settle": {key: relative_deformation(lg, settle) for key, lg in
                                     (("identification", log), ("initial_model", initial),
                                      ("identified_model", adaptive))},
        "identifiability_last_window": ident_window.as_dict(),
        "identifiability_whole_log": ident_whole.as_dict(),
    }
    if opts.baselines:
        details["offline_whole_log"] = _offline_fits(cost, whole, opts, truth)
    over_time = [system.combinations(row) for row in log["theta_model"]]  # what the figure draws
    combinations = pd.DataFrame({"time": log.time, **{n: [c[n] for c in over_time] for n in comb_true}})
    lines = [system.title,
             "  " + ", ".join(f"{n} {summary['identified'][n]:.4g} ({summary['relative_errors'][n]:+.1%})"
                              for n in names),
             "  combinations: " + ", ".join(f"{n} {v['relative_error']:+.1%}"
                                            for n, v in details["combinations"].items())]
    for key, rng in summary["tracking_error_range"].items():
        lines.append(f"  tracking error after {settle:g} s, {key}: "
                     + ("stopped" if rng is None else f"{rng[0]:.3g} … {rng[1]:.3g} m"))
    dfm = details["deformation_after_settle"]
    lines.append("  adaptive deformation after settle, RMS(q̈^Def − q̈^Des)/RMS(q̈^Des): "
                 + ", ".join(f"{k.replace('_', ' ')} {_fmt(v)}" for k, v in dfm.items()))
    lines += [f"  last window of {opts.window} points: " + ident_window.text().splitlines()[0],
              "  whole log (500 samples): " + ident_whole.text().splitlines()[0]]
    return ExperimentResult("simulation", summary, {"experiment": system.name, "options": opts.to_dict()},
                            ("pso-online",), {"details.json": details, "combinations.csv": combinations},
                            experiment=system.name, options=opts,
                            logs={"log": log, "log_ctc": ctc, "log_adaptive_ctc": adaptive,
                                  "log_adaptive_initial": initial}, lines=lines)


def _fmt(v: float | None) -> str:
    return "stopped" if v is None else f"{v:.3g}"


def _offline_fits(cost, whole, opts: OnlinePSOSettings, truth: np.ndarray) -> dict:
    """The whole log fitted offline: the thesis' PSO (c4 = 2, 1000 iterations) and the baselines."""
    theta_hat = cost.theta_of("approximate")
    lower, upper = theta_hat * opts.bounds[0], theta_hat * opts.bounds[1]
    offline = identify(cost, whole, lower=lower, upper=upper, estimate=theta_hat, n_particles=opts.particles,
                       iterations=1000, c4=2.0, seed=opts.seed, init=opts.init, spread=opts.spread)
    return {"thesis_pso_c4=2": {"identified": dict(zip(cost.names, offline.x.tolist())), "cost": offline.cost,
                                "relative_errors": relative_errors(cost.names, offline.x, truth),
                                "wall_time": offline.wall_time},
            **run_baselines(cost, whole, lower, upper, theta_hat, seed=opts.seed, n_particles=opts.particles,
                            iterations=1000, truth=truth)}
