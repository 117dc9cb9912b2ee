"""Closed-loop experiments: adaptive vs non-adaptive side by side, their summaries and metrics.

A problem file declares a :class:`ClosedLoopExperiment`: its options class (derived from
:class:`ClosedLoopOptions`, or :class:`RHCOptions` for a receding-horizon trajectory) and
``make_run(options, adaptive) -> ClosedLoopRun`` (plant, controller, initial state, steps,
configuration). The controller is a block (e.g. ``ReferenceTracking``) or, for a receding-horizon
trajectory, an :class:`~workbench.experiments.closed_loop.controller.RHCLoop` declaration that
:meth:`ClosedLoopExperiment.build_run` turns into the controller with the options' formulation,
solver and mode. :func:`run_closed_loop` runs it (adaptive, or both with ``compare_adaptive``)
and returns an ExperimentResult with every log, the summary

    {"scenario", "steps", "dt", "wall_time_s", "failed_solves", "solve_time_median_s",
     "rms_error_optimized", "rms_error_nominal", "max_abs_force", "finite"}

(or ``{"adaptive": {...}, "non_adaptive": {...}}``; :mod:`workbench.metrics.closed_loop`
computes it). Further numbers (error ranges, MAE, the optimization's forces, solve-time
percentiles, windup indicators) go to ``metrics.json``; the thesis' figures are the figure set
``closed-loop``, drawn from the logs.
Without an optimized trajectory (plain tracking of q^N, e.g. vdp-saturation) the "optimized"
error is the error against the tracked reference, i.e. equal to the nominal one, and
``failed_solves`` = 0, ``solve_time_median_s`` = 0.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Callable

import numpy as np

from workbench.experiments.closed_loop.controller import RHCLoop, build_rhc_controller
from workbench.experiments.experiment import Experiment, RunContext
from workbench.experiments.options import Options, option
from workbench.experiments.result import ExperimentResult
from workbench.metrics.closed_loop import extra_metrics, summarize
from workbench.loop.simulate import NotApplicable, RunLog, simulate
from workbench.report.document import duration

__all__ = ["ClosedLoopRun", "ClosedLoopOptions", "RHCOptions", "ClosedLoopExperiment", "run_closed_loop",
           "format_table"]


@dataclass
class ClosedLoopRun:
    """Everything one closed-loop run needs: ``controller`` is a controller block or an
    :class:`~workbench.experiments.closed_loop.controller.RHCLoop` (built by
    :meth:`ClosedLoopExperiment.build_run`); ``config`` is stored with the run."""

    scenario: str
    plant: Any
    controller: Any
    x0: np.ndarray
    steps: int
    config: dict = field(default_factory=dict)
    sensor: Any = None
    filter: Any = None


@dataclass(frozen=True, kw_only=True)
class ClosedLoopOptions(Options):
    """Options every closed-loop experiment shares."""

    steps: int | None = option(None, "number of control steps (None: the scenario's)", low=1)
    compare_adaptive: bool = option(False, "run adaptive and non-adaptive side by side (the summary holds both)")
    non_adaptive: bool = option(False, "run only the non-adaptive controller (computed torque without deformation)")
    skip: float = option(0.0, "initial transient left out of the extra metrics (not of the summary RMS)", unit="s",
                         low=0.0)

    def check(self) -> None:
        if self.compare_adaptive and self.non_adaptive:
            raise ValueError("compare_adaptive, non_adaptive: choose one (compare_adaptive runs both)")

    def variants(self) -> list[tuple[str, bool]]:
        """(label, adaptive) of the runs these options ask for."""
        if self.compare_adaptive:
            return [("adaptive", True), ("non_adaptive", False)]
        return [("non_adaptive", False)] if self.non_adaptive else [("adaptive", True)]


@dataclass(frozen=True, kw_only=True)
class RHCOptions(ClosedLoopOptions):
    """Options of the closed loops whose trajectory comes from a receding-horizon optimisation."""

    solver: str = option("gradient-newton", "RHC solver ('gradient-descent' is the thesis' §3.3.1 method)")
    formulation: str = option("embedded", "RHC formulation")
    mode: str = option("hypothetical", "hypothetical model (§3.3: the next x(1) is the optimised x(2)) or classic "
                       "(the measured state)", choices=("hypothetical", "classic"))
    apply: str = option("tracker", "drive the plant by the adaptive tracker along q^O, or exert the optimised force "
                        "u(1) directly (classic RHC; pair with mode classic)", choices=("tracker", "optimized-force"))
    loop: str = option("python", "python: the controller's blocks as Python objects; compiled: the whole control cycle "
                       "(RHC solve, smoothing, FPI tracking) as one compiled Function (needs solver newton-compiled or riccati-newton); "
                       "auto: compiled where it applies", choices=("python", "compiled", "auto"))
    max_iter: int | None = option(None, "per-cycle iteration budget of the RHC solver (None: the solver class's "
                                  "closed-loop budget, 30 for gradient-newton, else the solver's own default)", low=0)
    solver_options: dict = option({}, "further solver options (a JSON object on the command line); they win over "
                                  "the experiment's solver defaults")

    def check(self) -> None:
        super().check()
        if self.max_iter is not None and "max_iter" in self.solver_options:
            raise ValueError("max_iter, solver_options: give the per-cycle iteration budget once (max_iter or "
                             "solver_options['max_iter'])")
        from workbench.core.formulations import FORMULATIONS
        from workbench.core.solvers import SOLVERS
        if self.solver is not None and self.solver not in SOLVERS:
            raise ValueError(f"solver: unknown solver {self.solver!r}; known: {', '.join(SOLVERS.names())}")
        if self.formulation not in FORMULATIONS:
            raise ValueError(f"formulation: unknown formulation {self.formulation!r}; known: "
                             f"{', '.join(FORMULATIONS.names())}")


@dataclass(frozen=True, kw_only=True)
class ClosedLoopExperiment(Experiment):
    """A closed-loop experiment declared by a problem file: name, description, options (a
    :class:`ClosedLoopOptions` class), ``make_run(options, adaptive) -> ClosedLoopRun`` and the
    thesis section; run by :func:`run_closed_loop`."""

    make_run: Callable[[Any, bool], ClosedLoopRun]
    run: Callable[[Any, RunContext], Any] = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not callable(self.make_run):
            raise ValueError(f"experiment {self.name!r}: make_run must be callable (options, adaptive) -> ClosedLoopRun")
        object.__setattr__(self, "run", self._run)

    def _run(self, options: Any, context: RunContext):
        return run_closed_loop(self.name, options, context, self.build_run)

    def build_run(self, options: Any, adaptive: bool) -> ClosedLoopRun:
        """``make_run(options, adaptive)`` with a declared :class:`RHCLoop` built into its controller."""
        run = self.make_run(options, adaptive)
        if isinstance(run.controller, RHCLoop):
            run = replace(run, controller=build_rhc_controller(run.controller, options))
        return run


def run_closed_loop(name: str, options: ClosedLoopOptions, context: RunContext,
                    make_run: Callable[[Any, bool], ClosedLoopRun]) -> ExperimentResult:
    """Run an experiment's variants (adaptive; non-adaptive; or both, see
    :meth:`ClosedLoopOptions.variants`) through the closed-loop driver and return its result:
    the summary (:data:`SUMMARY_KEYS`, or ``{"adaptive": …, "non_adaptive": …}``), the logs,
    metrics.json and table.txt; figures: the set ``closed-loop``."""
    variants = options.variants()
    summaries: dict[str, dict] = {}
    metrics: dict[str, dict] = {}
    logs: dict[str, RunLog] = {}
    notes: list[str] = []
    scenario = ""
    for label, adaptive in variants:
        run = make_run(options, adaptive)
        if run.steps < 1:
            raise ValueError(f"steps: must be >= 1, got {run.steps}")
        scenario = run.scenario
        config = {"experiment": name, "scenario": run.scenario, "variant": label, "steps": run.steps,
                  "options": options.to_dict(), "plant": run.plant.config(), "controller": run.controller.config(),
                  "x0": np.asarray(run.x0).tolist(), **run.config}
        progress = context.label(f"{name} ({label})")
        loop = getattr(options, "loop", "python")  # the stepper of the one driver
        try:
            log = simulate(run.plant, run.controller, run.steps, run.x0, stepper=loop, sensor=run.sensor,
                           filter=run.filter, progress=progress, config=config)
        except NotApplicable as exc:
            raise ValueError(f"loop {loop}: {exc.reason}") from None
        if "loop_fallback" in log.config:
            notes.append(f"{label}: loop auto ran the Python loop ({log.config['loop_fallback']})")
        summaries[label] = summarize(log, run.scenario)
        metrics[label] = extra_metrics(log, options.skip)
        logs[label] = log
        if log.stop:
            notes.append(f"{label}: {log.summary()}")
    summary = summaries if len(variants) > 1 else next(iter(summaries.values()))
    return ExperimentResult("simulation", summary, {"experiment": name, "scenario": scenario,
                                                    "options": options.to_dict()}, ("closed-loop",),
                            {"metrics.json": metrics, "table.txt": format_table(summaries, metrics)},
                            experiment=name, options=options, logs=logs,
                            lines=compact_lines(name, summaries) + notes)


def compact_lines(name: str, summaries: dict[str, dict]) -> list[str]:
    """A few lines per variant: the numbers that answer a closed-loop experiment's question."""
    lines = []
    for label, s in summaries.items():
        state = "completed" if s["finite"] else "STOPPED (see the log)"
        lines.append(f"{name} {s['scenario']} {label.replace('_', '-')}: {s['steps']} steps of {s['dt']:g} s, "
                     f"{state}, wall {s['wall_time_s']:.2f} s")
        lines.append(f"  RMS q^O − q  {_fmt(s['rms_error_optimized'], 3)}   RMS q^N − q  {_fmt(s['rms_error_nominal'], 3)}")
        solve = (f", RHC solve median {duration(s['solve_time_median_s'])}, failed solves {s['failed_solves']}"
                 if s["solve_time_median_s"] else "")
        lines.append(f"  max |F| exerted {_fmt(s['max_abs_force'], 3)}{solve}")
    return lines



def _fmt(values, digits: int = 4) -> str:
    if values is None:
        return "-"
    return " ".join("-" if v is None else f"{v:.{digits - 1}e}" for v in values)


def format_table(summaries: dict[str, dict], metrics: dict[str, dict]) -> str:
    """A plain-text side-by-side table of RMS errors, error ranges and forces."""
    lines = []
    for label, s in summaries.items():
        m = metrics.get(label, {})
        lines.append(f"== {label}: {s['scenario']}  steps={s['steps']} dt={s['dt']:g}  wall={s['wall_time_s']:.2f}s "
                     f"finite={s['finite']} failed_solves={s['failed_solves']} "
                     f"solve_median={1e3 * s['solve_time_median_s']:.3f}ms")
        lines.append(f"   RMS q^O - q : {_fmt(s['rms_error_optimized'])}")
        lines.append(f"   RMS q^N - q : {_fmt(s['rms_error_nominal'])}")
        if "error_smoothed" in m:
            lines.append(f"   RMS q^Os - q: {_fmt(m['error_smoothed']['rms'])}  (the smoothed trajectory the tracker follows)")
        if "error_nominal_vs_optimized" in m:
            lines.append(f"   RMS q^N - q^O: {_fmt(m['error_nominal_vs_optimized']['rms'])}")
        if "error_optimized" in m:
            lines.append(f"   range q^O-q : min {_fmt(m['error_optimized']['min'])} | max {_fmt(m['error_optimized']['max'])}")
        if "error_nominal" in m:
            lines.append(f"   range q^N-q : min {_fmt(m['error_nominal']['min'])} | max {_fmt(m['error_nominal']['max'])}")
        lines.append(f"   max |F| exerted    : {_fmt(s['max_abs_force'])}")
        if "max_abs_force_optimized" in m:
            lines.append(f"   max |F| optimization: {_fmt(m['max_abs_force_optimized'])}")
        if "max_abs_qdd_deformed" in m:
            lines.append(f"   max |qdd_Def| : {_fmt(m['max_abs_qdd_deformed'])}   max |e_Int| : "
                         f"{_fmt(m.get('max_abs_error_integral'))}")
    return "\n".join(lines)
