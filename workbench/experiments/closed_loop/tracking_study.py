"""Studies of noisy tracking runs, declared by a problem: a typed case, the wiring of its loop,
and the runs the framework makes of them.

* :class:`TrackingCase` — the keys every case has (the grid's study, method (the controller),
  condition, seed;
  how the run is judged: transient, divergence_error, trace_every, trace_seed); a problem's case
  class adds its own typed fields. A case is stored as a plain dict (``OUT/runs/*.json``) and
  made typed by :meth:`TrackingCase.create`, which checks every value and refuses an unknown
  key with a ValueError naming it and the known ones — a typo never silently takes a default.
* :class:`TrackingStudy` — a :class:`~workbench.experiments.grid.study.StudyDefinition` whose
  ``run_case`` is :func:`run_tracking_case` on the problem's ``build_loop(case) -> TrackingLoop``
  and whose figures are the per-condition error panels (the figure set ``condition-errors``).
* :class:`TrackingCaseExperiment` — one case of such a study as an experiment, with its log, the
  four panels of the run (the set ``tracking-run``) and the thesis' values of the controller's
  family under its condition.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import partial
from typing import Any, Callable, ClassVar, Mapping, Sequence

from workbench.experiments.closed_loop.tracking import TrackingLoop, run_tracking
from workbench.experiments.experiment import Experiment, RunContext
from workbench.experiments.grid.study import StudyDefinition
from workbench.experiments.options import Options, option
from workbench.experiments.result import ExperimentResult

__all__ = ["TrackingCase", "TrackingStudy", "TrackingCaseExperiment", "run_tracking_case"]


@dataclass(frozen=True, kw_only=True)
class TrackingCase(Options):
    """The keys of every tracking case (subclass it for a problem's own keys)."""

    noun: ClassVar[str] = "a case key"

    method: str = option(doc="the controller's name (a study's method)")
    seed: int = option(doc="noise seed", low=0)
    study: str | None = option(None, "the study the case belongs to (set by the grid)")
    condition: str | None = option(None, "the condition's label (set by the grid)")
    transient: float = option(0.0, "initial part omitted from the metrics", unit="s", low=0.0)
    divergence_error: float = option(1.0, "a run whose |q^N − q| exceeds it after the transient diverged", unit="m",
                                     low=0.0, low_open=True)
    trace_every: int = option(0, "keep every n-th sample of the trace for the figures (0: none)", low=0)
    trace_seed: int = option(0, "the seed whose runs keep a trace", low=0)


def run_tracking_case(case_type: type[TrackingCase], build_loop: Callable[[Any], TrackingLoop], case: Mapping,
                      keep_log: bool = False) -> dict:
    """One case (a dict, as the grid stores it) made typed, wired by ``build_loop`` and judged by
    :func:`~workbench.experiments.closed_loop.tracking.run_tracking`; a trace only for
    ``seed == trace_seed``."""
    typed = case_type.create(case)
    traced = typed.seed == typed.trace_seed
    return run_tracking(build_loop(typed), typed.transient, typed.divergence_error,
                        typed.trace_every if traced else 0, keep_log=keep_log)


@dataclass(kw_only=True)
class TrackingStudy(StudyDefinition):
    """A grid study of tracking runs: ``case_type`` (a :class:`TrackingCase`), ``build_loop(case)
    -> TrackingLoop`` (the problem's wiring); ``run_case`` follows, and ``figures`` defaults to
    the per-condition error panels (the figure set ``condition-errors``; (): no figures)."""

    case_type: type[TrackingCase]
    build_loop: Callable[[Any], TrackingLoop]
    run_case: Callable[[dict], dict] = field(default=None, init=False)
    figures: Sequence[str] = ("condition-errors",)

    def __post_init__(self) -> None:
        if not (isinstance(self.case_type, type) and issubclass(self.case_type, TrackingCase)):
            raise TypeError(f"study {self.name!r}: case_type must be a TrackingCase dataclass")
        if not callable(self.build_loop):
            raise TypeError(f"study {self.name!r}: build_loop must be callable (case) -> TrackingLoop")
        self.run_case = partial(run_tracking_case, self.case_type, self.build_loop)

    def condition_of(self, case: Mapping) -> str:
        """The label of the condition whose values ``case`` has ("" if none)."""
        return next((c for c, v in self.conditions.items() if all(case.get(k) == x for k, x in v.items())), "")


@dataclass(frozen=True, kw_only=True)
class TrackingCaseExperiment(Experiment):
    """One case of ``study`` as an experiment: ``case(options) -> dict`` (the case as the grid
    would store it). Summary: the case, status, divergence, filter failures and report, the
    metrics on both error measures and the thesis' values of the controller's family under the
    case's condition (None where the thesis has none); its figure: the set ``tracking-run``."""

    study: TrackingStudy
    case: Callable[[Any], dict]
    run: Callable[[Any, RunContext], Any] = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "run", self._run)

    def _run(self, opts: Any, context: RunContext) -> ExperimentResult:
        study, name = self.study, self.name
        case = self.case(opts)
        result = run_tracking_case(study.case_type, study.build_loop, case, keep_log=True)
        typed = study.case_type.create(case)
        log = result.pop("log")
        condition = study.condition_of(case)
        family = study.thesis_key(typed.method)
        thesis = study.thesis.get(condition, {}).get(family or "", None)
        title = f"{typed.method}, {condition or 'own condition'}, seed {typed.seed}"
        summary = {"experiment": name, "case": case, "status": result["status"],
                   "diverged": result["diverged"], "divergence": result.get("divergence"),
                   "filter_failures": result["filter_failures"], "filter_resets": result["filter_resets"],
                   "metrics": result["metrics"], "thesis": thesis,
                   "filter_report": result["filter_report"], "files": ["log.nc", "run.png"]}
        m = result["metrics"].get("true", {})
        state = f"DIVERGED ({result.get('divergence')})" if result["diverged"] else "completed"
        lines = [f"{name} {typed.method}, {condition or 'own condition'}, seed {typed.seed}: {state}"]
        if m:
            lines.append(f"  true state: MAE q {m['mae_q']:.3g} m, MSE q {m['mse_q']:.3g} m², MAE q̇ {m['mae_qd']:.3g} m/s")
        if thesis:
            lines.append(f"  thesis ({family}): MAE q {thesis['mae_q']:.3g}, MSE q {thesis['mse_q']:.3g}, "
                         f"MAE q̇ {thesis['mae_qd']:.3g}")
        if result["filter_failures"]:
            lines.append(f"  filter failures: {result['filter_failures']} (resets {result['filter_resets']})")
        config = {"experiment": name, "case": case, "title": title, "transient": typed.transient}
        return ExperimentResult("experiment", summary, config, ("tracking-run",), experiment=name, options=opts,
                                logs={"log": log}, lines=lines)
