"""Closed-loop real-time factor of the RHC experiments, and where each control cycle's time goes.

Not a test. Run:  python benchmarks/closed_loop.py [--solver newton-compiled] [--json PATH]

Each case runs a named experiment (``workbench simulate NAME``) exactly as the CLI does — same
parser, same defaults, no figures, no saved logs — with the RHC solver chosen here:

* ``furuta-adaptive-rhc`` (4000 steps, dt = 1e-3): C_F = 0 and C_F = 1000;
* ``scara-heavy-rhc`` set 1 (4000 steps, dt = 1e-4): without and with the force limitation
  (Δ_u = 500), once ``problems/scara.py`` provides the experiment.

Real-time factor = simulated time (steps·dt) / wall time of the closed loop
(:attr:`RunLog.wall_time`: the loop only; building the NLP and compiling happen before it and
are reported apart as ``build_time_s``). The first cycle (cold start) is reported apart from
the median cycle.

A second, instrumented run of each case times the parts of every cycle — RHC solve
(``rhc._solve``), the rest of the RHC step (packing p, reference window, warm-start shift,
decode, q̈^O), smoothing, the adaptive tracker (FPI + CTC), the plant step, and the loop itself
(sensor, finiteness checks, logging) — by wrapping those methods with perf_counter timers in
this process only (≈0.3 µs per wrapper; the uninstrumented run is the one that gives the
real-time factor). The shares answer the issue's question whether the per-cycle work outside
the solver dominates.

A third run (``loop`` = "lean") drives the *same* plant, smoother and tracker objects built by
the experiment through :func:`lean_simulate`, a hot-path version of ``simulate`` +
``RHCTracking`` + ``RecedingHorizon.step``: the RHC cycle (solve, x(2), q̈^O, u(1)) is one
buffered compiled call, the reference window slides, the log is preallocated. It shows what the
cycle costs when nothing but the control law runs in Python, and is checked against the
``workbench.simulate`` run (max |Δq|, |ΔQ|; in a loop that amplifies rounding — e.g. the
C_F = 1000 Furuta run, whose own result changes with the compiler flags — the step where the
two part is reported).

JSON (``--json``): {"runs": [{"scenario", "loop", "steps", "wall_time_s", "simulated_time_s",
"real_time_factor", "cycle_median_s", "cycle_p95_s", "first_cycle_s", "solve_median_s",
"build_time_s", ...breakdown...}], "machine": {...}}
"""
from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import workbench.closed_loop as _closed_loop  # noqa: E402
from workbench.catalog import all_experiments, find_experiment  # noqa: E402
from workbench.compare import machine_info  # noqa: E402
from workbench.io import atomic_write_json  # noqa: E402

#: (label, experiment, extra CLI arguments). SCARA cases run only where the experiment exists.
CASES = [
    ("furuta-adaptive-rhc C_F=0", "furuta-adaptive-rhc", []),
    ("furuta-adaptive-rhc C_F=1000", "furuta-adaptive-rhc", ["--penalty", "1000"]),
    ("scara-heavy-rhc set 1", "scara-heavy-rhc", ["--set", "1"]),
    ("scara-heavy-rhc set 1, Δu=500", "scara-heavy-rhc", ["--set", "1", "--delta-u", "500"]),
]

PARTS = ("solve", "rhc_other", "smoother", "tracker", "controller_other", "plant", "loop")


class _Clock:
    """Per-step accumulators for the instrumented run."""

    def __init__(self) -> None:
        self.t = {k: [] for k in ("solve", "rhc", "smoother", "tracker", "controller", "plant")}

    def wrap(self, obj, attr: str, key: str) -> None:
        if obj is None or not hasattr(obj, attr):
            return
        inner = getattr(obj, attr)
        bucket = self.t[key]
        perf = time.perf_counter

        def timed(*a, **k):
            t0 = perf()
            try:
                return inner(*a, **k)
            finally:
                bucket.append(perf() - t0)
        setattr(obj, attr, timed)


@contextlib.contextmanager
def capture_simulations(instrument: bool = False, lean: bool = False, slide: bool = True):
    """Patch :func:`workbench.closed_loop.simulate` (this process only) to keep each RunLog;
    with ``instrument`` time the parts of every cycle; with ``lean`` run :func:`lean_simulate`
    instead where it applies."""
    real = _closed_loop.simulate
    captured: list[tuple] = []

    def wrapper(plant, controller, steps, x0=None, **kw):
        if lean:
            ok, why = lean_applicable(controller, kw.get("sensor"), kw.get("filter"))
            if not ok:
                raise RuntimeError(f"lean loop not applicable: {why}")
            clock = _Clock() if instrument else None
            if clock is not None:
                clock.wrap(getattr(controller, "smoother", None), "step", "smoother")
                clock.wrap(getattr(controller, "tracker", None), "step", "tracker")
                clock.wrap(plant, "step", "plant")
            log = lean_simulate(plant, controller, steps, x0, t0=kw.get("t0", 0.0), config=kw.get("config"),
                                slide=slide)
            captured.append((log, clock, controller))
            return log
        clock = _Clock() if instrument else None
        if clock is not None:
            rhc = getattr(controller, "rhc", None)
            clock.wrap(rhc, "_solve", "solve")
            clock.wrap(rhc, "step", "rhc")
            clock.wrap(getattr(controller, "smoother", None), "step", "smoother")
            clock.wrap(getattr(controller, "tracker", None), "step", "tracker")
            clock.wrap(controller, "step", "controller")
            clock.wrap(plant, "step", "plant")
        log = real(plant, controller, steps, x0, **kw)
        captured.append((log, clock, controller))
        return log

    _closed_loop.simulate = wrapper
    try:
        yield captured
    finally:
        _closed_loop.simulate = real


# ---------------------------------------------------------------------- the lean hot path
def fused_rhc_function(rhc, solver_options: dict) -> "ca.Function":
    """One Function for a whole RHC cycle of the embedded formulation: the compiled Newton solve
    and what :meth:`RecedingHorizon.step` derives from it — x(2) (the next hypothetical
    state), q̈^O = f(x(1), u(1)) on the optimization model, u(1) — so the cycle is one C call.
    (w0, p) -> (w*, J*, converged, steps, x_next, qdd_opt, u1)."""
    import casadi as ca
    from workbench.solvers import SOLVERS
    from workbench.solvers.newton_compiled import whole_solve_function

    o = {**SOLVERS.get("newton-compiled").options, **solver_options}
    nlp, prob = rhc.nlp, rhc.problem
    m = prob.model
    solve = whole_solve_function(nlp, int(o["max_iter"]), o["gtol"], o["xtol"], o["armijo"], int(o["backtracks"]),
                                 o["pd_tol"], o["cauchy_radius"], o["ftol"])
    w0, p = ca.MX.sym("w0", nlp.n_w), ca.MX.sym("p", int(nlp.p.numel()))
    w, info, Q, QD, U = solve(w0, p)
    J, conv, steps = info[0], info[1], info[2]
    nx, nq = m.nx, m.nq
    x1, pm = p[:nx], p[nx + nq * prob.horizon:]
    x_next = ca.vertcat(Q[:, 1], QD[:, 1])
    qdd = m.forward_dynamics(x1[:nq], x1[nq:], U[:, 0], pm)
    return ca.Function("rhc_cycle", [w0, p], [w, J, conv, steps, x_next, qdd, U[:, 0]])


def lean_applicable(controller, sensor, filter) -> tuple[bool, str]:
    rhc = getattr(controller, "rhc", None)
    if rhc is None or not hasattr(controller, "tracker"):
        return False, "controller is not an RHCTracking"
    if rhc.formulation != "embedded" or rhc.solver != "newton-compiled":
        return False, "the lean cycle needs embedded/newton-compiled"
    if sensor is not None or filter is not None:
        return False, "sensor/filter stages are not in the lean cycle"
    return True, ""


def lean_simulate(plant, controller, steps: int, x0=None, *, t0: float = 0.0, config: dict | None = None,
                  slide: bool = True, **_):
    """The closed loop of :func:`workbench.simulation.simulate` with an :class:`RHCTracking`
    controller, written as a hot path: the same plant, smoother and tracker objects, but the RHC
    cycle is one buffered compiled call (:func:`fused_rhc_function`), the reference window
    slides (one q^N evaluation per cycle instead of HL), and the log is preallocated.
    Same equations, same order of operations; failures are logged and replaced by the shifted
    previous controls, a non-finite force or state stops the run with the reason kept."""
    from workbench.compile import FAST_FLAGS, compile_function
    from workbench.fastcall import BufferedFunction
    from workbench.simulation import RunLog

    rhc, tracker, smoother = controller.rhc, controller.tracker, controller.smoother
    prob, model = rhc.problem, rhc.problem.model
    nq, nx, nu, HL, M = model.nq, model.nx, model.nu, prob.horizon, prob.n_controls
    opts = dict(rhc.solver_options)
    flags = tuple(opts.pop("flags", FAST_FLAGS))
    opts.pop("jit", None)
    fn, _info = compile_function(fused_rhc_function(rhc, opts), flags)
    cyc = BufferedFunction(fn)
    w_buf, p_buf = cyc.args
    w_out, J_out, conv_out, steps_out, xnext_out, qdd_out, u1_out = cyc.outputs
    dt = float(plant.dt)
    plant.reset(x0 if x0 is not None else plant.x)
    controller.reset()
    ref = rhc.reference
    same_nominal = controller.nominal is ref
    times = t0 + dt * np.arange(steps)
    window = prob.reference_window(ref, times[0])  # nq × HL, slides by one column per cycle
    p_buf[nx + nq * HL:] = rhc.parameters
    w_buf[:] = np.asarray(rhc.nlp.default_guess(p_buf), float).reshape(-1)
    w_prev = None
    names = ["q", "qd", "q_nominal", "q_optimized", "qd_optimized", "qdd_optimized", "force_optimized",
             "force_command", "force_applied", "qdd_real"]
    log = {n: np.full((steps, nq), np.nan) for n in names}
    if smoother is not None:
        for n in ("q_smoothed", "qd_smoothed", "qdd_smoothed"):
            log[n] = np.full((steps, nq), np.nan)
    for n in ("solve_time", "solve_failed", "solve_converged", "solve_iterations", "solve_cost"):
        log[n] = np.full(steps, np.nan)
    step_time = np.full(steps, np.nan)
    hypothetical = rhc.mode == "hypothetical"
    x_hyp = np.asarray(rhc.x, float).copy()
    apply_force = controller.apply == "optimized-force"
    status, stop, done = "completed", None, 0
    perf = time.perf_counter
    start = perf()
    for k in range(steps):
        tic = perf()
        t = times[k]
        q, qd = plant.q.copy(), plant.qd.copy()
        qdd_prev = plant.qdd_real.copy() if k > 0 else None
        if k > 0 and slide:  # slide the reference window: one new point at the end
            window[:, :-1] = window[:, 1:]
            window[:, -1] = ref(t + (HL - 1) * dt)
        elif k > 0:  # every point at the same float times as RecedingHorizon.step
            window = prob.reference_window(ref, t)
        x1 = x_hyp if hypothetical else np.concatenate([q, qd])
        p_buf[:nx] = x1
        p_buf[nx:nx + nq * HL] = window.ravel(order="F")
        if w_prev is not None:  # warm start: shift the previous controls, repeat the last
            w_buf[:-nu] = w_prev[nu:]
            w_buf[-nu:] = w_prev[-nu:]
        t_solve = perf()
        cyc._eval()
        J = float(J_out[0])
        if math.isfinite(J) and np.isfinite(w_out).all():
            w_prev = w_out.copy()
            x_next, qdd_opt, u1 = xnext_out.copy(), qdd_out.copy(), u1_out.copy()
            converged, failed = bool(conv_out[0]), False
        else:  # failed: the shifted previous solution, through the slow path (rare)
            failed, converged, J = True, False, float("nan")
            w_prev = w_buf.copy()
            U = w_prev.reshape(nu, M, order="F")
            qs, qds, _ = rhc.nlp.decode(w_prev, p_buf)
            x_next = np.concatenate([np.asarray(qs)[:, 1], np.asarray(qds)[:, 1]])
            qdd_opt = np.asarray(model.forward_dynamics(x1[:nq], x1[nq:], U[:, 0], rhc.parameters)).reshape(-1)
            u1 = U[:, 0].copy()
        solve_time = perf() - t_solve
        q_opt, qd_opt = x1[:nq].copy(), x1[nq:].copy()
        if hypothetical:
            x_hyp = x_next
        if smoother is not None:
            qs, qds, qdds = smoother.output
            smoother.step(q_opt)
            target = (qs, qds, qdds)
            log["q_smoothed"][k], log["qd_smoothed"][k], log["qdd_smoothed"][k] = qs, qds, qdds
        else:
            target = (q_opt, qd_opt, qdd_opt)
        Q = u1 if apply_force else tracker.step(*target, q, qd, qdd_prev).force
        if not np.isfinite(Q).all():
            status, stop = "stopped", {"step": k, "time": float(t), "signal": "force_command", "reason": "non-finite value"}
            break
        plant.step(Q)
        if not np.isfinite(plant.x).all():
            status, stop = "stopped", {"step": k, "time": float(t), "signal": "x_next", "reason": "non-finite value"}
            break
        L = log
        L["q"][k], L["qd"][k], L["q_optimized"][k], L["qd_optimized"][k] = q, qd, q_opt, qd_opt
        L["qdd_optimized"][k], L["force_optimized"][k], L["force_command"][k] = qdd_opt, u1, Q
        L["force_applied"][k], L["qdd_real"][k] = plant.applied_force, plant.qdd_real
        L["q_nominal"][k] = window[:, 0] if same_nominal else controller.nominal(t)
        L["solve_time"][k], L["solve_failed"][k], L["solve_converged"][k] = solve_time, failed, converged
        L["solve_iterations"][k], L["solve_cost"][k] = steps_out[0], J if not failed else -1.0
        step_time[k] = perf() - tic
        done = k + 1
    wall = perf() - start
    signals = {n: a[:done] for n, a in log.items()}
    return RunLog(times[:done], signals, tuple(model.coordinates), dt, status, stop, dict(config or {}), wall,
                  step_time[:done])


def _parse(experiment: str, extra: list[str], solver: str, steps: int | None, solver_options: str | None):
    exp = find_experiment(experiment)
    parser = argparse.ArgumentParser(prog=experiment)
    exp.add_arguments(parser)
    argv = list(extra) + ["--no-figures", "--no-progress"]
    known = {a.dest for a in parser._actions}
    if "solver" in known:
        argv += ["--solver", solver]
    if steps is not None:
        argv += ["--steps", str(steps)]
    if solver_options is not None and "solver_options" in known:
        argv += ["--solver-options", solver_options]
    args = parser.parse_args(argv)
    args.out, args.json = None, None
    return exp, args


def _median(values) -> float:
    return float(np.median(values)) if len(values) else float("nan")


def _run_experiment(experiment, extra, solver, steps, solver_options, **capture):
    exp, args = _parse(experiment, extra, solver, steps, solver_options)
    t0 = time.perf_counter()
    with capture_simulations(**capture) as logs, contextlib.redirect_stdout(io.StringIO()):
        exp.run(args)
    return logs[-1], time.perf_counter() - t0


def _row(label: str, experiment: str, extra: list[str], solver: str, loop: str, log, total: float) -> dict:
    n = log.steps
    cycles = np.asarray(log.step_time, float)
    solve = np.asarray(log.signals.get("solve_time", np.full(n, np.nan)), float)
    wall = float(log.wall_time)
    sim_time = n * float(log.dt)
    warm = cycles[1:] if n > 1 else cycles
    return {
        "scenario": label, "loop": loop, "experiment": experiment, "arguments": extra, "solver": solver,
        "status": log.status, "stop": log.stop,
        "steps": n, "dt": float(log.dt), "wall_time_s": wall, "simulated_time_s": sim_time,
        "real_time_factor": sim_time / wall if wall > 0 else float("nan"),
        "cycle_median_s": _median(warm),
        "cycle_p95_s": float(np.percentile(warm, 95)) if n else float("nan"),
        "cycle_max_s": float(np.max(cycles)) if n else float("nan"),
        "first_cycle_s": float(cycles[0]) if n else float("nan"),
        "real_time_factor_from_median_cycle": float(log.dt) / _median(warm) if n else float("nan"),
        "solve_median_s": _median(solve[1:]),
        "solve_p95_s": float(np.nanpercentile(solve[1:], 95)) if n > 1 else float("nan"),
        "solve_share_of_wall": float(np.nansum(solve) / wall) if wall > 0 else float("nan"),
        "failed_solves": int(np.nansum(log.signals.get("solve_failed", [0]))),
        "not_converged_solves": int(n - np.nansum(log.signals.get("solve_converged", np.ones(n)))),
        "solve_iterations_median": _median(log.signals.get("solve_iterations", [])),
        "build_time_s": total - wall,
    }


def run_case(label: str, experiment: str, extra: list[str], solver: str, steps: int | None,
             solver_options: str | None, breakdown: bool, lean: bool, slide: bool = True) -> list[dict]:
    """The case through ``workbench.simulate`` (+ an instrumented run for the breakdown) and,
    where it applies, through :func:`lean_simulate`, with the largest deviation between the two."""
    (log, _, controller), total = _run_experiment(experiment, extra, solver, steps, solver_options)
    row = _row(label, experiment, extra, solver, "workbench.simulate", log, total)
    if breakdown:
        (log2, clock, _), _ = _run_experiment(experiment, extra, solver, steps, solver_options, instrument=True)
        row["breakdown_median_s"] = _breakdown(log2, clock)
    rows = [row]
    ok, why = lean_applicable(controller, None, None)
    if lean and ok:
        (lg, _, _), total = _run_experiment(experiment, extra, solver, steps, solver_options, lean=True,
                                             slide=slide)
        lrow = _row(label, experiment, extra, solver, "lean", lg, total)
        n = min(lg.steps, log.steps)
        lrow["max_abs_deviation_q_vs_simulate"] = float(np.max(np.abs(lg["q"][:n] - log["q"][:n]))) if n else None
        lrow["max_abs_deviation_force_vs_simulate"] = (
            float(np.max(np.abs(lg["force_applied"][:n] - log["force_applied"][:n]))) if n else None)
        dev = np.max(np.abs(lg["q"][:n] - log["q"][:n]), axis=1) if n else np.zeros(0)
        lrow["first_step_deviation_above_1e-9"] = int(np.argmax(dev > 1e-9)) if np.any(dev > 1e-9) else None
        if breakdown:
            (lg2, clock, _), _ = _run_experiment(experiment, extra, solver, steps, solver_options, lean=True,
                                                 slide=slide, instrument=True)
            lrow["breakdown_median_s"] = _breakdown(lg2, clock, lean=True)
        rows.append(lrow)
    elif lean:
        print(f"  ({label}: lean loop not run — {why})")
    return rows


def _breakdown(log, clock: _Clock, lean: bool = False) -> dict:
    """Median seconds per cycle of each part (warm cycles k ≥ 1) and the parts' shares of the
    summed cycle time. In the lean loop the solve is the logged compiled call, and everything
    not in solve/smoother/tracker/plant counts as "rhc_other" + "loop" together ("loop")."""
    n = log.steps
    arr = {k: np.asarray(v[:n], float) for k, v in clock.t.items()}

    def col(k):
        a = arr.get(k, np.zeros(0))
        return a if a.size == n else np.zeros(n)
    cycle = np.asarray(log.step_time, float)
    if lean:
        solve = np.asarray(log["solve_time"], float)
        parts = {"solve": solve, "rhc_other": np.zeros(n), "smoother": col("smoother"), "tracker": col("tracker"),
                 "controller_other": np.zeros(n), "plant": col("plant")}
        parts["loop"] = cycle - solve - col("smoother") - col("tracker") - col("plant")
    else:
        parts = {
            "solve": col("solve"),
            "rhc_other": col("rhc") - col("solve"),
            "smoother": col("smoother"),
            "tracker": col("tracker"),
            "controller_other": col("controller") - col("rhc") - col("smoother") - col("tracker"),
            "plant": col("plant"),
        }
        parts["loop"] = cycle - col("controller") - col("plant")
    sl = slice(1, None) if n > 1 else slice(None)
    med = {k: float(np.median(v[sl])) for k, v in parts.items()}
    total = float(np.sum(cycle[sl]))
    share = {k: float(np.sum(v[sl]) / total) if total > 0 else float("nan") for k, v in parts.items()}
    return {"median_s": med, "share": share, "cycle_median_s": float(np.median(cycle[sl])),
            "outside_solver_share": 1.0 - share["solve"]}


def print_row(r: dict) -> None:
    print(f"\n{r['scenario']} — {r['loop']}  ({r['steps']} steps, dt = {r['dt']:g} s, solver {r['solver']}, "
          f"{r['status']})")
    print(f"  wall {r['wall_time_s']:.3f} s for {r['simulated_time_s']:.3f} s simulated → real-time factor "
          f"{r['real_time_factor']:.2f} (from the median cycle: {r['real_time_factor_from_median_cycle']:.2f})")
    print(f"  cycle median {r['cycle_median_s'] * 1e6:.1f} µs, p95 {r['cycle_p95_s'] * 1e6:.1f} µs, max "
          f"{r['cycle_max_s'] * 1e6:.1f} µs, first (cold) {r['first_cycle_s'] * 1e6:.1f} µs; build/compile "
          f"{r['build_time_s']:.2f} s (not in the loop)")
    print(f"  RHC solve median {r['solve_median_s'] * 1e6:.1f} µs (p95 {r['solve_p95_s'] * 1e6:.1f}), "
          f"{r['solve_share_of_wall']:.0%} of the wall time; failed {r['failed_solves']}, "
          f"not converged {r['not_converged_solves']}, iterations median {r['solve_iterations_median']:.0f}")
    b = r.get("breakdown_median_s")
    if b:
        print("  per-cycle breakdown (instrumented run; median µs / share of cycle time):")
        for k in PARTS:
            print(f"    {k:17s} {b['median_s'][k] * 1e6:8.1f} µs  {b['share'][k]:6.1%}")
        print(f"    outside the solver: {b['outside_solver_share']:.0%} of the cycle time")
    if "max_abs_deviation_q_vs_simulate" in r:
        first = r["first_step_deviation_above_1e-9"]
        print(f"  same run as workbench.simulate: max |Δq| = {r['max_abs_deviation_q_vs_simulate']:.2e}, "
              f"max |ΔQ| = {r['max_abs_deviation_force_vs_simulate']:.2e}"
              + (f" (|Δq| > 1e-9 from step {first} on: rounding differences grow where the loop is sensitive)"
                 if first is not None else ""))


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--solver", default="newton-compiled", help="RHC solver of every case (default newton-compiled)")
    ap.add_argument("--solver-options", default=None, help="JSON dict passed to the experiments' --solver-options")
    ap.add_argument("--steps", type=int, default=None, help="override the experiments' step counts (default: theirs)")
    ap.add_argument("--cases", default=None, help="comma-separated experiment names to run (default: all present)")
    ap.add_argument("--only", default=None, help="run only the cases whose label contains this text")
    ap.add_argument("--no-breakdown", action="store_true", help="skip the instrumented second run")
    ap.add_argument("--no-lean", action="store_true", help="skip the lean hot-path run")
    ap.add_argument("--full-window", action="store_true",
                    help="lean loop: evaluate all HL reference points per cycle (as RecedingHorizon does) "
                         "instead of sliding the window")
    ap.add_argument("--json", default=None, help="write the runs as JSON here")
    args = ap.parse_args(argv)
    if args.solver_options is not None:
        json.loads(args.solver_options)  # fail early on bad JSON
    present = set(all_experiments())
    wanted = set(c.strip() for c in args.cases.split(",")) if args.cases else None
    load0 = os.getloadavg()
    print(f"load average at start {load0} on {os.cpu_count()} cores")
    runs = []
    for label, experiment, extra in CASES:
        if (wanted is not None and experiment not in wanted) or (args.only and args.only not in label):
            continue
        if experiment not in present:
            print(f"\n{label}: experiment {experiment!r} not present — skipped")
            continue
        try:
            rows = run_case(label, experiment, extra, args.solver, args.steps, args.solver_options,
                            not args.no_breakdown, not args.no_lean, not args.full_window)
        except SystemExit as exc:  # argparse rejected the case's arguments: say so, go on
            print(f"\n{label}: arguments {extra} rejected by {experiment} ({exc}) — skipped")
            continue
        for row in rows:
            print_row(row)
        runs.extend(rows)
    out = {"runs": runs, "machine": {**machine_info(), "load_average_start": list(load0),
                                     "load_average_end": list(os.getloadavg())}}
    if args.json:
        atomic_write_json(args.json, out)
        print(f"\nwrote {args.json}")
    return out


if __name__ == "__main__":
    main()
