"""Inverse-kinematics experiments on any serial chain: the per-step IK methods of
:mod:`workbench.loop.ik` run on a kinematic plant, summarised (:mod:`workbench.metrics.ik`) and
logged; their figure (the set ``ik``) is drawn from the saved logs.

An :class:`IKProblem` is the data of one chain — how to build it, its named nominal trajectories
(each with its Δt and step count), the factory of its IK methods and the kinematic parameters
recorded in the configuration. Three runs use it:

* :func:`compare` — several IK methods head to head on one trajectory (same chain, same start,
  same per-step update ξ(k+1) = ξ(k) + Δt ξ̇(k)), per-step solve times side by side, a Markdown
  table (``compare.md``) with the time ratio to the Moore–Penrose pseudoinverse (2.5);
* :func:`run_reduced_gradient` — §2.2: the single-constraint reduced gradient (Table 2.2),
  optionally beside the pseudoinverse baseline;
* :func:`run_rhc` — §3.4: the receding-horizon IK (Table 3.6 settings, basic or relaxed).

A problem file declares its chain as an :class:`IKProblem` (``problems/arm7_ik.py``: the 7-DOF
arm of Fig. 2.10) and its experiments as :class:`ReducedGradientIKExperiment` /
:class:`RecedingHorizonIKExperiment`; ``IKProblem.compare`` is its head-to-head. The IK methods
are looked up by name in :data:`~workbench.loop.ik.methods.IK_METHODS`.
"""
from __future__ import annotations

import io
import json
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from workbench.blocks.kinematics import SerialChain, twist_to_goal
from workbench.core.problem import HorizonProblem, StaticProblem
from workbench.experiments.experiment import Experiment, RunContext
from workbench.experiments.result import ExperimentResult
from workbench.metrics.ik import diagnostics, limit_events, summarize
from workbench.loop.ik import (IK_METHODS, TABLE_2_2, IKMethod, JointLimitCost, NominalTrajectory, RHCSettings,
                               make_ik_method, reduced_gradient_step_problem, rhc_horizon_problem, run_ik)

__all__ = ["IKProblem", "ReducedGradientIKExperiment", "RecedingHorizonIKExperiment", "compare", "log_bytes",
           "run_reduced_gradient", "run_rhc", "summary_lines"]

#: the IK method the solve-time ratios of :func:`compare` refer to (where it runs)
BASELINE = "pseudoinverse"
_COUNT = ("zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten")


@dataclass(frozen=True)
class IKProblem:
    """The data an IK experiment needs about one serial chain.

    name: the problem's name (in summaries, titles and figure names, e.g. "arm7-ik");
    make_chain: ``make_chain() -> SerialChain``;
    trajectories: name → (NominalTrajectory ξ^N, Δt [s], default number of steps);
    methods: the IK methods the chain offers (:data:`~workbench.loop.ik.methods.IK_METHODS`
    names; ``--methods`` of its head-to-head), in the order :func:`compare` runs them by default;
    kinematics: the chain's kinematic parameters, recorded in the configuration;
    default_trajectory: the trajectory :func:`compare` uses when none is named;
    settings: per IK method, keyword settings of its factory that are the chain's own (e.g.
    ``{"reduced-gradient": {"cost": JointLimitCost(weights=...)}}``); a run's options win.
    """

    name: str
    make_chain: Callable[[], SerialChain]
    trajectories: Mapping[str, tuple[NominalTrajectory, float, int]]
    methods: tuple[str, ...]
    kinematics: Mapping[str, float]
    default_trajectory: str = "simple"
    settings: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not self.methods:
            raise ValueError("methods: an IK problem needs at least one IK method name")
        unknown = [m for m in (*self.methods, *self.settings) if m not in IK_METHODS]
        if unknown:
            raise ValueError(f"methods: unknown IK method(s) {unknown}; known: {', '.join(IK_METHODS.names())}")
        if self.default_trajectory not in self.trajectories:
            raise ValueError(f"default_trajectory: {self.default_trajectory!r} is not one of "
                             f"{sorted(self.trajectories)}")

    def make_ik_method(self, name: str, chain: SerialChain, trajectory: NominalTrajectory, dt: float,
                       **settings: Any) -> IKMethod:
        """The IK method ``name`` (one of :attr:`methods`) with its thesis settings; ``settings``:
        target, limit_width, cost, rhc, rg, jit (see :mod:`workbench.loop.ik.methods`), over the
        chain's own :attr:`settings`."""
        if name not in self.methods:
            raise ValueError(f"methods: unknown IK method {name!r}; known: {', '.join(self.methods)}")
        return make_ik_method(name, chain, trajectory, dt, **{**self.settings.get(name, {}), **settings})

    def compare(self, scenario: str | None = None, methods: Sequence[str] | None = None, steps: int | None = None,
                jit: bool | None = None, progress: bool = True) -> ExperimentResult:
        """The IK methods head to head on one trajectory (:func:`compare`), the signature of
        :attr:`ProblemDefinition.compare <workbench.experiments.problems.ProblemDefinition.compare>`."""
        return compare(self, scenario=scenario, methods=methods, steps=steps, jit=jit, progress=progress)

    def trajectory(self, name: str) -> tuple[NominalTrajectory, float, int]:
        """(ξ^N, Δt, steps) of the trajectory ``name``, or a ValueError listing the known ones."""
        if name not in self.trajectories:
            raise ValueError(f"trajectory: expected one of {sorted(self.trajectories)}, got {name!r}")
        return self.trajectories[name]

    # the one-step / one-horizon problems ``workbench compare`` can solve as scenarios
    def step_problem(self, trajectory: str, cost: JointLimitCost | None = None) -> StaticProblem:
        """One §2.2 reduced-gradient step at the start of ``trajectory`` (θ = [ξ; ẋ], ẋ to the
        nominal pose one Δt later); cost: the §2.2.2 cost (None: Table 2.2's)."""
        chain = self.make_chain()
        traj, dt, _ = self.trajectory(trajectory)
        r, O = chain.pose(traj(0.0))
        r1, O1 = chain.pose(traj(dt))
        return reduced_gradient_step_problem(chain, cost or JointLimitCost(), traj(0.0),
                                             twist_to_goal(r, O, r1, O1, dt))

    def horizon_problem(self, trajectory: str, relaxed: bool = False) -> HorizonProblem:
        """One §3.4 RHC horizon at the Δt of ``trajectory``, tracking it (basic or relaxed setting)."""
        chain = self.make_chain()
        traj, dt, _ = self.trajectory(trajectory)
        problem = rhc_horizon_problem(chain, RHCSettings.relaxed() if relaxed else RHCSettings(), dt)
        problem.reference = traj
        return problem


# ---------------------------------------------------------------------- logs and lines
def log_bytes(log: dict) -> bytes:
    """An IK log as a compressed NumPy archive (``log-IKMETHOD.npz``; what the figure set ``ik`` draws)."""
    buf = io.BytesIO()
    arrays = {k: np.asarray(v) for k, v in log.items() if isinstance(v, np.ndarray)}
    arrays["status"] = np.asarray(log["status"], dtype=str)
    np.savez_compressed(buf, **arrays)
    return buf.getvalue()


def _run(ik_method: IKMethod, chain: SerialChain, traj: NominalTrajectory, steps: int, dt: float, label: str,
         scenario: str, progress: bool, notes: list[str]) -> tuple[dict, dict, dict]:
    """One IK run: (log, summary, diagnostics); a stopped run adds its reason to ``notes``."""
    log = run_ik(ik_method, chain, traj, steps, dt, progress=progress, label=label)
    if log["stopped"]:
        notes.append(f"{label}: stopped: {log['stopped']}")
    return log, summarize(log, scenario, ik_method.name), diagnostics(log)


def _figure(name: str, title: str, ik_methods: Sequence[str]) -> dict:
    """The config entry of the figure set ``ik``: the figure's name, title and the IK methods drawn."""
    return {"name": name, "title": title, "ik_methods": list(ik_methods)}


def summary_lines(name: str, summaries: dict) -> list[str]:
    """One human line per IK method: steps, position error range, orientation error, jumps, solve time."""
    lines = []
    for ik_method, s in summaries.items():
        lo, hi = s["position_error_range_m"]
        rng = "n/a" if lo is None else f"{lo * 1e3:.3g} … {hi * 1e3:.3g} mm"
        lines.append(f"{name} {s['scenario']} {ik_method}: {s['steps']} steps, position error {rng}, "
                     f"max orientation error {_num(s['orientation_error_max'])}, {len(s['jumps'])} jumps, "
                     f"median solve {_num(s['solve_time_median_s'], 1e3, 'ms')}")
    return lines


def _num(v, scale: float = 1.0, unit: str = "") -> str:
    return "n/a" if v is None else f"{v * scale:.3g}{' ' + unit if unit else ''}"


def _cell(x: float | None, scale: float = 1.0, spec: str = ".3g") -> str:
    """A table cell: ``x × scale`` formatted, "—" where a run that stopped at its first step left none."""
    return "—" if x is None else format(x * scale, spec)


def _steps_dt(opts: Any, steps0: int, dt0: float) -> tuple[int, float]:
    return opts.steps or steps0, opts.dt or dt0


# ---------------------------------------------------------------------- experiment: §2.2
def run_reduced_gradient(experiment: str, problem: IKProblem, opts: Any, context: RunContext,
                         reference: dict | None = None) -> ExperimentResult:
    """§2.2: the reduced-gradient IK on ``opts.trajectory`` (+ the pseudoinverse baseline).

    experiment: the registered name (config, figure and lines); opts: an options object with
    ``trajectory, steps, dt, jit, target, limit_width, baseline`` and optionally ``lower_factor``
    (the §2.2.2 lower-limit reading) and ``stop`` ("polish" or "thesis": the step ends at
    G ≤ μ) (None steps/dt: the trajectory's); reference: values the thesis reports, stored in
    ``diagnostics.json``. The summary is the reduced-gradient run's; diagnostics.json adds, per
    method, the steps where a joint left its safe range
    (:func:`workbench.metrics.ik.limit_events`)."""
    traj, dt0, steps0 = problem.trajectory(opts.trajectory)
    steps, dt = _steps_dt(opts, steps0, dt0)
    chain = problem.make_chain()
    names = ["reduced-gradient"] + ([BASELINE] if opts.baseline else [])
    logs, summaries, diags, configs, notes = {}, {}, {}, {}, []
    extra = {"lower_factor": getattr(opts, "lower_factor", "symmetric"),
             "polish": getattr(opts, "stop", "polish") == "polish"}
    for name in names:
        m = problem.make_ik_method(name, chain, traj, dt, target=opts.target, limit_width=opts.limit_width,
                                   jit=opts.jit, **extra)
        configs[name] = m.config()
        logs[name], summaries[name], diags[name] = _run(m, chain, traj, steps, dt, name, opts.trajectory,
                                                        context.progress, notes)
        diags[name]["limit_events"] = limit_events(logs[name]["q"], logs[name]["qdot"], TABLE_2_2["safe_range"])
    config = {"experiment": experiment, "trajectory": opts.trajectory,
              "trajectory_config": traj.config(), "dt": dt, "steps": steps, "kinematics": problem.kinematics,
              "table_2_2": TABLE_2_2, "methods": configs, **extra,
              "ik_figure": _figure(f"{experiment}-{opts.trajectory}",
                                   f"§2.2 {opts.trajectory} trajectory, Δt = {dt} s, {steps} steps", names)}
    artifacts: dict[str, Any] = {f"log-{n}.npz": log_bytes(logs[n]) for n in names}
    artifacts["diagnostics.json"] = {"summaries": summaries, "diagnostics": diags,
                                     **({"thesis": reference} if reference is not None else {})}
    return ExperimentResult("experiment", summaries["reduced-gradient"], config, ("ik",), artifacts,
                            experiment=experiment, options=opts, lines=summary_lines(experiment, summaries) + notes)


# ---------------------------------------------------------------------- experiment: §3.4
def run_rhc(experiment: str, problem: IKProblem, opts: Any, context: RunContext) -> ExperimentResult:
    """§3.4: the receding-horizon IK on ``opts.motion`` (a trajectory name).

    opts: an options object with ``motion, steps, dt, jit, relaxed, orientation`` (relaxed: the
    Δx = 1e-2, Δq̇ = 0.4 setting; orientation: the Φ^X orientation part, see RHCSettings)."""
    traj, dt0, steps0 = problem.trajectory(opts.motion)
    steps, dt = _steps_dt(opts, steps0, dt0)
    chain = problem.make_chain()
    settings = (RHCSettings.relaxed(orientation=opts.orientation, jit=opts.jit) if opts.relaxed
                else RHCSettings(orientation=opts.orientation, jit=opts.jit))
    scenario = f"{opts.motion}{'-relaxed' if opts.relaxed else ''}"
    m = problem.make_ik_method("receding-horizon", chain, traj, dt, rhc=settings)
    notes: list[str] = []
    log, summary, diag = _run(m, chain, traj, steps, dt, "receding-horizon", scenario, context.progress, notes)
    config = {"experiment": experiment, "motion": opts.motion, "relaxed": bool(opts.relaxed),
              "trajectory_config": traj.config(), "dt": dt, "steps": steps, "kinematics": problem.kinematics,
              "method": m.config(),
              "ik_figure": _figure(f"{experiment}-{scenario}",
                                   f"§3.4 {scenario} motion, Δt = {dt} s, HL = {settings.horizon}", ["receding-horizon"])}
    diag["alpha2_range"] = [float(np.nanmin(log["a2"])), float(np.nanmax(log["a2"]))] if len(log["a2"]) else None
    artifacts = {"log-receding-horizon.npz": log_bytes(log),
                 "diagnostics.json": {"summary": summary, "diagnostics": diag}}
    return ExperimentResult("experiment", summary, config, ("ik",), artifacts, experiment=experiment, options=opts,
                            lines=summary_lines(experiment, {"receding-horizon": summary}) + notes)


# ---------------------------------------------------------------------- compare: IK methods head to head
def _table(ik_methods: Sequence[str], summaries: dict, diags: dict, logs: dict, base: float | None) -> str:
    rows = [("| method | steps | position error range [mm] | max orientation error | max joint rate | jumps | "
             f"median solve time per step [ms] | × {BASELINE} | status |"),
            "|---|---|---|---|---|---|---|---|---|"]
    for mname in ik_methods:
        s, d = summaries[mname], diags[mname]
        lo, hi = s["position_error_range_m"]
        t = s["solve_time_median_s"]
        ratio = t / base if base and t is not None else None
        status = json.dumps(d["status_counts"]) + (f"; stopped: {logs[mname]['stopped']}" if logs[mname]["stopped"] else "")
        rows.append(f"| {mname} | {s['steps']} | {_cell(lo, 1e3, '.4f')} … {_cell(hi, 1e3, '.4f')} | "
                    f"{_cell(s['orientation_error_max'])} | {_cell(s['max_joint_rate'])} | {len(s['jumps'])} | "
                    f"{_cell(t, 1e3, '.3f')} | {_cell(ratio, 1, '.1f')} | {status} |")
    return "\n".join(rows)


def compare(problem: IKProblem, scenario: str | None = None, methods: Sequence[str] | None = None,
            steps: int | None = None, jit: bool | None = None, progress: bool = True) -> ExperimentResult:
    """The IK methods of ``problem`` on one trajectory, in one process, one after the other with
    the same chain, the same start and the same per-step update; per-step solve times side by side.

    scenario: a trajectory name (None: the problem's default); methods: a subset of its IK
    methods ``problem.methods`` (None: all); steps: None → the trajectory's default; jit: passed
    to ``make_ik_method`` (None: where a compiler exists). The signature (after ``problem``) is that of
    :attr:`ProblemDefinition.compare <workbench.experiments.problems.ProblemDefinition.compare>`."""
    name = scenario or problem.default_trajectory
    if name not in problem.trajectories:  # a comparison's scenarios are the problem's trajectories
        raise ValueError(f"scenario: unknown scenario {name!r} of problem {problem.name!r}; known: "
                         f"{', '.join(sorted(problem.trajectories))}")
    traj, dt, steps0 = problem.trajectory(name)
    steps = steps or steps0
    ik_methods = list(methods) if methods else list(problem.methods)
    for mname in ik_methods:
        if mname not in problem.methods:
            raise ValueError(f"methods: unknown IK method {mname!r}; known: {', '.join(problem.methods)}")
    chain = problem.make_chain()
    logs, summaries, diags, configs, notes = {}, {}, {}, {}, []
    for mname in ik_methods:
        m = problem.make_ik_method(mname, chain, traj, dt, jit=jit)
        configs[mname] = m.config()
        t0 = time.perf_counter()
        logs[mname], summaries[mname], diags[mname] = _run(m, chain, traj, steps, dt, mname, name, progress, notes)
        diags[mname]["run_wall_time_s"] = time.perf_counter() - t0
    base = summaries.get(BASELINE, {}).get("solve_time_median_s")
    table = _table(ik_methods, summaries, diags, logs, base)
    times = {m: summaries[m]["solve_time_median_s"] for m in ik_methods}
    summary = {"problem": problem.name, "scenario": name, "steps": steps, "dt": dt, "methods": summaries,
               "solve_time_median_s": times,
               f"solve_time_ratio_to_{BASELINE}": {m: (times[m] / base if base and times[m] is not None else None)
                                                   for m in ik_methods}}
    count = _COUNT[len(problem.methods)] if len(problem.methods) < len(_COUNT) else str(len(problem.methods))
    artifacts: dict[str, Any] = {f"log-{n}.npz": log_bytes(logs[n]) for n in ik_methods}
    artifacts["diagnostics.json"] = diags
    artifacts["compare.md"] = (f"# {problem.name}: {count} IK methods, {name} trajectory, Δt = {dt} s\n\n"
                               f"Times measured side by side in one process on this machine.\n\n{table}\n")
    config = {"problem": problem.name, "trajectory": name, "trajectory_config": traj.config(), "dt": dt,
              "steps": steps, "methods": configs,
              "ik_figure": _figure(f"compare-{problem.name}-{name}", f"{problem.name}, {name} trajectory, Δt = {dt} s",
                                   ik_methods)}
    return ExperimentResult("experiment", summary, config, ("ik",), artifacts,
                            experiment=f"compare {problem.name}", lines=[table] + notes)


# ---------------------------------------------------------------------- the experiment kinds
@dataclass(frozen=True, kw_only=True)
class ReducedGradientIKExperiment(Experiment):
    """§2.2 on ``ik``'s chain (:func:`run_reduced_gradient`): the options class has ``trajectory,
    steps, dt, jit, target, limit_width, baseline``; reference: the thesis' values, stored
    beside the run in diagnostics.json."""

    ik: IKProblem
    reference: Mapping[str, Any] | None = None
    run: Callable[[Any, RunContext], Any] = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "run", self._run)

    def _run(self, options: Any, context: RunContext) -> ExperimentResult:
        return run_reduced_gradient(self.name, self.ik, options, context, reference=self.reference)


@dataclass(frozen=True, kw_only=True)
class RecedingHorizonIKExperiment(Experiment):
    """§3.4 on ``ik``'s chain (:func:`run_rhc`): the options class has ``motion, steps, dt, jit,
    relaxed, orientation``."""

    ik: IKProblem
    run: Callable[[Any, RunContext], Any] = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "run", self._run)

    def _run(self, options: Any, context: RunContext) -> ExperimentResult:
        return run_rhc(self.name, self.ik, options, context)
