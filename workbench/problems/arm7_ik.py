"""Redundant 7-DOF arm (Fig. 2.10): inverse kinematics by the single-constraint reduced gradient
(§2.2, Table 2.2), by receding horizon (§3.4, Table 3.6) and by the Moore–Penrose pseudoinverse.

Kinematics (Tables 2.2 / 3.6): joint types r,r,r,s,r,r,r; axes E (2.15); shifts R (2.16) with
h = 1 m, S = 2 m, l = 1 m, L = 0.5 m; TCP r̃ = [1, 0, 0, 1].

Readings where the thesis gives no value (all selectable on the command line):

* start pose: the home position ξ = 0 (Figs. 2.9/2.10 define the chain there; (2.15)/(2.16)
  are home-position data; σ_min(J) = 0.69 there, not singular).
* §2.2 simple trajectory ξ^N = Ampl·t with Ampl = 0.02 rad/s (m/s for joint 4) on every joint,
  Δt = 1e-3 s (the only Δt the thesis gives for this arm, §3.4.1), 1000 steps.
* §2.2 complex trajectory ξ^N = 10·Ampl·sin(Ω t) with Ampl = 0.1 (10·Ampl = 1 > safe range 0.8,
  so the limits are approached), Ω = (0.020, 0.025, 0.030, 0.035, 0.030, 0.025, 0.020) rad/s,
  Δt = 0.05 s, 1000 steps. Why so slow: the fixed α2 = 1e-4 of Table 2.2 on the |ξ̇/0.05|^4 term
  is stable only for |ξ̇| ≲ 0.036 rad/s on the C = 8 joints (see ``ReducedGradientIK``; at
  ≈ 0.1–1 rad/s we measured divergence); reaching the safe-range bound 0.8 rad from home at
  that speed needs ≈ 30 s, hence Δt = 0.05 s for 1000 steps.
* §3.4 motions (Δt = 1e-3 s, 2000 steps): fast ξ^N = 0.5·sin(Ω t), Ω = (4, 5, …, 10) rad/s;
  slow the same with Ω = (1, 1.25, …, 2.5) rad/s; stopping ξ^N = 0.5·s·(1 − e^(−t/0.3 s)) with
  signs s = (1, −1, 1, 1, −1, 1, −1).
* the §2.2 per-step target ẋ: "next-pose" feedback (see :mod:`workbench.loop.ik`).

Measured behaviour worth knowing (details in the run folders' diagnostics.json):

* G = Σg² ≤ μ = 5e-4 lets the realised twist miss the commanded one by up to √μ ≈ 0.022 (rad/s,
  m/s) — as large as a slow motion's whole twist. With ``--target feedforward`` this error
  integrates (tens of mm over 1 s on the simple trajectory); the next-pose feedback keeps it
  below 0.1 mm.
* The (3.37) orientation measure O^A = (O − Oᵀ)/2 goes blind near a 90° tool rotation; on the
  slow motion the RHC then loses the orientation (error ≈ 1 rad). ``--orientation relative``
  (2.14) tracks the same motion to ≈ 1 mm / 2e-3.
"""
from __future__ import annotations

import io
import json
import time
from dataclasses import dataclass

import numpy as np

from workbench.experiments.base import Experiment, RunContext, register_experiment
from workbench.experiments.catalog import ProblemDefinition, Scenario
from workbench.experiments.options import Options, option
from workbench.experiments.result import ExperimentResult
from workbench.loop.ik import (JointLimitCost, NominalTrajectory, PseudoinverseIK, RecedingHorizonIK,
                          ReducedGradientIK, ReducedGradientSettings, RHCSettings, TABLE_2_2, TABLE_3_6_RHC,
                          detect_jumps, diagnostics, reduced_gradient_step_problem,
                          rhc_horizon_problem, run_ik, summarize)
from workbench.blocks.kinematics import SerialChain, twist_to_goal

# Tables 2.2 / 3.6: kinematic robot parameters [m].
KINEMATICS = {"h": 1.0, "S": 2.0, "l": 1.0, "L": 0.5}
JOINT_TYPES = "rrrsrrr"
TCP = (1.0, 0.0, 0.0, 1.0)
# (2.15): unit vectors of the axes in the home position, one column per joint.
AXES = np.array([[0, 0, 0, 1, 1, 0, 0],
                 [0, 1, 1, 0, 0, 1, 0],
                 [1, 0, 0, 0, 0, 0, 1]], dtype=float)


def shifts(h: float = KINEMATICS["h"], S: float = KINEMATICS["S"], l: float = KINEMATICS["l"],
           L: float = KINEMATICS["L"]) -> np.ndarray:
    """(2.16): R = [[0, 0, S, l, L, 0, 0], [0]*7, [h, 0, 0, l, 0, 0, 0]]."""
    return np.array([[0, 0, S, l, L, 0, 0],
                     [0, 0, 0, 0, 0, 0, 0],
                     [h, 0, 0, l, 0, 0, 0]], dtype=float)


def make_chain(**kinematics: float) -> SerialChain:
    """The 7-DOF arm of Fig. 2.10 (defaults: Tables 2.2 / 3.6)."""
    unknown = set(kinematics) - set(KINEMATICS)
    if unknown:
        raise ValueError(f"kinematics: unknown parameter(s) {sorted(unknown)}; known: {sorted(KINEMATICS)}")
    return SerialChain(AXES, shifts(**{**KINEMATICS, **kinematics}), JOINT_TYPES, TCP, name="arm7")


HOME = (0.0,) * 7
# name -> (trajectory, dt, steps); see the module docstring for the readings.
TRAJECTORIES = {
    "simple": (NominalTrajectory("simple", (0.02,) * 7, q_start=HOME), 1e-3, 1000),
    "complex": (NominalTrajectory("complex", (0.1,) * 7, (0.020, 0.025, 0.030, 0.035, 0.030, 0.025, 0.020),
                                  q_start=HOME), 5e-2, 1000),
    "fast": (NominalTrajectory("sine", (0.5,) * 7, tuple(float(w) for w in range(4, 11)), q_start=HOME),
             TABLE_3_6_RHC["dt"], 2000),
    "slow": (NominalTrajectory("sine", (0.5,) * 7, tuple(1.0 + 0.25 * j for j in range(7)), q_start=HOME),
             TABLE_3_6_RHC["dt"], 2000),
    "stopping": (NominalTrajectory("stopping", tuple(0.5 * s for s in (1, -1, 1, 1, -1, 1, -1)), q_start=HOME,
                                   tau=0.3), TABLE_3_6_RHC["dt"], 2000),
}
METHODS = ("pseudoinverse", "reduced-gradient", "receding-horizon")


def trajectory(name: str) -> tuple[NominalTrajectory, float, int]:
    if name not in TRAJECTORIES:
        raise ValueError(f"trajectory: expected one of {sorted(TRAJECTORIES)}, got {name!r}")
    return TRAJECTORIES[name]


def make_method(name: str, chain: SerialChain, traj: NominalTrajectory, dt: float, *, target: str = "next-pose",
                limit_width: float | None = None, rhc: RHCSettings | None = None,
                rg: ReducedGradientSettings | None = None, jit: bool | None = None):
    """One of METHODS with its thesis settings; ``jit`` (None: where a compiler exists) only
    changes the speed of the CasADi functions, never the numbers."""
    if name == "pseudoinverse":
        return PseudoinverseIK(chain, traj, dt, target=target)
    if name == "reduced-gradient":
        return ReducedGradientIK(chain, traj, dt, JointLimitCost(limit_width=limit_width),
                                 rg or ReducedGradientSettings(jit=jit), target=target)
    if name == "receding-horizon":
        return RecedingHorizonIK(chain, traj, dt, rhc or RHCSettings(jit=jit))
    raise ValueError(f"methods: unknown IK method {name!r}; known: {', '.join(METHODS)}")


# ---------------------------------------------------------------------- logs
def _log_bytes(log: dict) -> bytes:
    """An IK log as a compressed NumPy archive (``log-METHOD.npz``)."""
    buf = io.BytesIO()
    arrays = {k: np.asarray(v) for k, v in log.items() if isinstance(v, np.ndarray)}
    arrays["status"] = np.asarray(log["status"], dtype=str)
    np.savez_compressed(buf, **arrays)
    return buf.getvalue()


def _run(method, chain, traj, steps, dt, label: str, scenario: str, progress: bool,
         notes: list[str]) -> tuple[dict, dict, dict]:
    log = run_ik(method, chain, traj, steps, dt, progress=progress, label=label)
    if log["stopped"]:
        notes.append(f"{label}: stopped: {log['stopped']}")
    return log, summarize(log, scenario, method.name), diagnostics(log)


def _figure(logs: dict, title: str, jumps: dict):
    from workbench.report.figures.ik import ik_figure
    return ik_figure(logs, title, jumps)


def _lines(name: str, summaries: dict) -> list[str]:
    lines = []
    for method, s in summaries.items():
        lo, hi = s["position_error_range_m"]
        rng = "n/a" if lo is None else f"{lo * 1e3:.3g} … {hi * 1e3:.3g} mm"
        lines.append(f"{name} {s['scenario']} {method}: {s['steps']} steps, position error {rng}, "
                     f"max orientation error {_num(s['orientation_error_max'])}, {len(s['jumps'])} jumps, "
                     f"median solve {_num(s['solve_time_median_s'], 1e3, 'ms')}")
    return lines


def _num(v, scale: float = 1.0, unit: str = "") -> str:
    return "n/a" if v is None else f"{v * scale:.3g}{' ' + unit if unit else ''}"


# ---------------------------------------------------------------------- experiment: §2.2
@dataclass(frozen=True, kw_only=True)
class IKOptions(Options):
    """Options the IK experiments share."""

    steps: int | None = option(None, "control steps (None: the trajectory's default)", low=1)
    dt: float | None = option(None, "control step (None: the trajectory's default, a reading)", unit="s", low=0.0,
                              low_open=True)
    jit: bool | None = option(None, "JIT-compile the CasADi functions (None: where a C compiler exists); changes "
                              "only the speed, never the numbers")


@dataclass(frozen=True, kw_only=True)
class ReducedGradientIKOptions(IKOptions):
    """§2.2: single-constraint reduced-gradient IK (Table 2.2) with the Moore–Penrose baseline."""

    trajectory: str = option("simple", "§2.2.3 simple (Ampl·t) or complex (10·Ampl·sin Ωt) trajectory",
                             choices=("simple", "complex"))
    target: str = option("next-pose", "per-step target ẋ: feedback to the next nominal pose, or the nominal twist",
                         choices=("next-pose", "feedforward"))
    limit_width: float | None = option(None, "δ in the joint-limit factor (1 + (|ξ|−Δ)/δ)^P (None: δ = Δ = 0.8)",
                                       low=0.0, low_open=True)
    baseline: bool = option(True, "also run the Moore–Penrose pseudoinverse baseline")


@dataclass(frozen=True, kw_only=True)
class RHCIKOptions(IKOptions):
    """§3.4: receding-horizon IK (HL = 3, adaptive GD)."""

    motion: str = option("fast", "§3.4.1 motion", choices=("fast", "slow", "stopping"))
    relaxed: bool = option(False, "the relaxed setting Δx = 1e-2, Δq̇ = 0.4")
    orientation: str = option("absolute", "Φ^X orientation part: skew part of O (3.37, thesis) or of O^N·Oᵀ (2.14)",
                              choices=("absolute", "relative"))


def run_reduced_gradient(opts: ReducedGradientIKOptions, context: RunContext) -> ExperimentResult:
    """§2.2: the reduced-gradient IK on the simple or complex trajectory (+ pseudoinverse baseline)."""
    traj, dt0, steps0 = trajectory(opts.trajectory)
    steps, dt = opts.steps or steps0, opts.dt or dt0
    chain = make_chain()
    names = ["reduced-gradient"] + (["pseudoinverse"] if opts.baseline else [])
    logs, summaries, diags, configs, notes = {}, {}, {}, {}, []
    for name in names:
        m = make_method(name, chain, traj, dt, target=opts.target, limit_width=opts.limit_width, jit=opts.jit)
        configs[name] = m.config()
        logs[name], summaries[name], diags[name] = _run(m, chain, traj, steps, dt, name, opts.trajectory,
                                                        context.progress, notes)
    jumps = {n: detect_jumps(logs[n]["qdot"]) for n in names}
    figures = {f"arm-ik-reduced-gradient-{opts.trajectory}": _figure(
        logs, f"§2.2 {opts.trajectory} trajectory, Δt = {dt} s, {steps} steps", jumps)} if context.figures else {}
    config = {"experiment": "arm-ik-reduced-gradient", "trajectory": opts.trajectory,
              "trajectory_config": traj.config(), "dt": dt, "steps": steps, "kinematics": KINEMATICS,
              "table_2_2": TABLE_2_2, "methods": configs}
    artifacts = {f"log-{n}.npz": _log_bytes(logs[n]) for n in names}
    artifacts["diagnostics.json"] = {"summaries": summaries, "diagnostics": diags,
                                     "thesis": {"simple_position_error_mm": [-0.45, 0.01],
                                                "complex_jumps": [{"step": 173, "joint": 2},
                                                                  {"step": 665, "joint": 6}]}}
    return ExperimentResult("experiment", summaries["reduced-gradient"], config, figures, artifacts,
                            experiment="arm-ik-reduced-gradient", options=opts,
                            lines=_lines("arm-ik-reduced-gradient", summaries) + notes)


# ---------------------------------------------------------------------- experiment: §3.4
def run_rhc(opts: RHCIKOptions, context: RunContext) -> ExperimentResult:
    """§3.4: receding-horizon IK (HL = 3) on the fast / slow / stopping motion."""
    traj, dt0, steps0 = trajectory(opts.motion)
    steps, dt = opts.steps or steps0, opts.dt or dt0
    chain = make_chain()
    settings = (RHCSettings.relaxed(orientation=opts.orientation, jit=opts.jit) if opts.relaxed
                else RHCSettings(orientation=opts.orientation, jit=opts.jit))
    scenario = f"{opts.motion}{'-relaxed' if opts.relaxed else ''}"
    m = RecedingHorizonIK(chain, traj, dt, settings)
    notes: list[str] = []
    log, summary, diag = _run(m, chain, traj, steps, dt, "receding-horizon", scenario, context.progress, notes)
    figures = {f"arm-ik-rhc-{scenario}": _figure({"receding-horizon": log},
                                                 f"§3.4 {scenario} motion, Δt = {dt} s, HL = {settings.horizon}",
                                                 {"receding-horizon": detect_jumps(log["qdot"])})} if context.figures else {}
    config = {"experiment": "arm-ik-rhc", "motion": opts.motion, "relaxed": bool(opts.relaxed),
              "trajectory_config": traj.config(), "dt": dt, "steps": steps, "kinematics": KINEMATICS,
              "method": m.config()}
    diag["alpha2_range"] = [float(np.nanmin(log["a2"])), float(np.nanmax(log["a2"]))] if len(log["a2"]) else None
    artifacts = {"log-receding-horizon.npz": _log_bytes(log),
                 "diagnostics.json": {"summary": summary, "diagnostics": diag}}
    return ExperimentResult("experiment", summary, config, figures, artifacts, experiment="arm-ik-rhc", options=opts,
                            lines=_lines("arm-ik-rhc", {"receding-horizon": summary}) + notes)


# ---------------------------------------------------------------------- compare: three methods head to head
def _cell(x: float | None, scale: float = 1.0, spec: str = ".3g") -> str:
    """A table cell: ``x × scale`` formatted, "—" where a run that stopped at its first step left none."""
    return "—" if x is None else format(x * scale, spec)


def compare(scenario: str | None = None, methods=None, steps: int | None = None, jit: bool | None = None,
            progress: bool = True) -> ExperimentResult:
    """The three IK methods on one trajectory, in one process, one after the other with the same
    chain, the same start and the same per-step update; per-step solve times side by side.

    scenario: a trajectory name (default "simple"); methods: a subset of METHODS (None: all);
    steps: None → the trajectory's default."""
    name = scenario or "simple"
    traj, dt, steps0 = trajectory(name)
    steps = steps or steps0
    methods = list(methods) if methods else list(METHODS)
    for mname in methods:
        if mname not in METHODS:
            raise ValueError(f"methods: unknown IK method {mname!r}; known: {', '.join(METHODS)}")
    chain = make_chain()
    logs, summaries, diags, configs, notes = {}, {}, {}, {}, []
    for mname in methods:
        m = make_method(mname, chain, traj, dt, jit=jit)
        configs[mname] = m.config()
        t0 = time.perf_counter()
        logs[mname], summaries[mname], diags[mname] = _run(m, chain, traj, steps, dt, mname, name, progress, notes)
        diags[mname]["run_wall_time_s"] = time.perf_counter() - t0
    jumps = {n: detect_jumps(logs[n]["qdot"]) for n in methods}
    figure = _figure(logs, f"arm7-ik, {name} trajectory, Δt = {dt} s", jumps)
    base = summaries.get("pseudoinverse", {}).get("solve_time_median_s")
    rows = ["| method | steps | position error range [mm] | max orientation error | max joint rate | jumps | "
            "median solve time per step [ms] | × pseudoinverse | status |",
            "|---|---|---|---|---|---|---|---|---|"]
    for mname in methods:
        s, d = summaries[mname], diags[mname]
        lo, hi = s["position_error_range_m"]
        t = s["solve_time_median_s"]
        ratio = t / base if base and t is not None else None
        status = json.dumps(d["status_counts"]) + (f"; stopped: {logs[mname]['stopped']}" if logs[mname]["stopped"] else "")
        rows.append(f"| {mname} | {s['steps']} | {_cell(lo, 1e3, '.4f')} … {_cell(hi, 1e3, '.4f')} | "
                    f"{_cell(s['orientation_error_max'])} | {_cell(s['max_joint_rate'])} | {len(s['jumps'])} | "
                    f"{_cell(t, 1e3, '.3f')} | {_cell(ratio, 1, '.1f')} | {status} |")
    table = "\n".join(rows)
    summary = {"problem": "arm7-ik", "scenario": name, "steps": steps, "dt": dt, "methods": summaries,
               "solve_time_median_s": {m: summaries[m]["solve_time_median_s"] for m in methods},
               "solve_time_ratio_to_pseudoinverse": {m: (summaries[m]["solve_time_median_s"] / base
                                                         if base and summaries[m]["solve_time_median_s"] is not None
                                                         else None)
                                                     for m in methods}}
    artifacts = {f"log-{n}.npz": _log_bytes(logs[n]) for n in methods}
    artifacts["diagnostics.json"] = diags
    artifacts["compare.md"] = (f"# arm7-ik: three IK methods, {name} trajectory, Δt = {dt} s\n\n"
                               f"Times measured side by side in one process on this machine.\n\n{table}\n")
    config = {"problem": "arm7-ik", "trajectory": name, "trajectory_config": traj.config(), "dt": dt, "steps": steps,
              "methods": configs}
    return ExperimentResult("experiment", summary, config, {f"compare-arm7-ik-{name}": figure}, artifacts,
                            experiment="compare arm7-ik", lines=[table] + notes)


# ---------------------------------------------------------------------- scenarios (one step / one horizon)
def _step_problem():
    """One §2.2 reduced-gradient step at home on the simple trajectory (θ = [ξ; ẋ])."""
    chain = make_chain()
    traj, dt, _ = TRAJECTORIES["simple"]
    r, O = chain.pose(traj(0.0))
    r1, O1 = chain.pose(traj(dt))
    return reduced_gradient_step_problem(chain, JointLimitCost(), traj(0.0), twist_to_goal(r, O, r1, O1, dt))


def _horizon_problem(relaxed: bool = False):
    chain = make_chain()
    traj, dt, _ = TRAJECTORIES["fast"]
    problem = rhc_horizon_problem(chain, RHCSettings.relaxed() if relaxed else RHCSettings(), dt)
    problem.reference = traj
    return problem


PROBLEM = ProblemDefinition(
    name="arm7-ik",
    description="Redundant 7-DOF arm (r,r,r,s,r,r,r): IK by single-constraint reduced gradient (§2.2), "
                "receding horizon (§3.4) and the Moore–Penrose pseudoinverse",
    scenarios={
        "ik-step": Scenario("ik-step", "one §2.2 step: min C(ξ, ξ̇) (§2.2.2) s.t. J(ξ)ξ̇ = ẋ, at home, simple trajectory",
                            _step_problem),
        "rhc-horizon": Scenario("rhc-horizon", "one §3.4 horizon (HL = 3, Δt = 1e-3) on the fast motion, basic setting",
                                _horizon_problem),
        "rhc-horizon-relaxed": Scenario("rhc-horizon-relaxed", "as rhc-horizon with Δx = 1e-2, Δq̇ = 0.4",
                                        lambda: _horizon_problem(True)),
    },
    default_scenario="ik-step",
    compare=compare,
)

register_experiment(Experiment(
    "arm-ik-reduced-gradient", "§2.2: single-constraint reduced-gradient IK (Table 2.2), simple/complex trajectory, "
    "with the Moore–Penrose baseline", ReducedGradientIKOptions, run_reduced_gradient, section="§2.2"))
register_experiment(Experiment(
    "arm-ik-rhc", "§3.4: receding-horizon IK (HL = 3, Δt = 1e-3, adaptive GD), fast/slow/stopping motion, optionally "
    "relaxed", RHCIKOptions, run_rhc, section="§3.4"))
