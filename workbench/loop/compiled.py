"""The RHC closed loop with the controller's whole cycle as ONE compiled CasADi Function.

:func:`workbench.loop.simulate.simulate` runs an :class:`~workbench.loop.rhc.RHCTracking` controller as
Python objects: the RHC step, the smoother (3.32) and the adaptive tracker (kinematic block
3.3/3.4 → deformation 3.14/3.20/Alg. 1 → approximate-model CTC 5.4a) each cost a few NumPy calls
per cycle — at dt = 1e-4 s (SCARA, §3.3.2) that Python work alone exceeds the 100 µs a
real-time cycle has. Here the same equations are one Function

    (w0, p, [smoother state; e_Int; q̈^Def], [q; q̇; q̈^Real; started], p̂) ->
        (next warm start, solve info, x(2), next controller state, the cycle's signals)

built from the blocks' ``symbolic_step`` methods and the solver's whole-solve Function
(``whole_solve`` of :mod:`~workbench.core.solvers.newton_compiled` or
:mod:`~workbench.core.solvers.riccati_newton`), compiled with ``-O3 -march=native`` (cached on disk,
:mod:`workbench.core.compile`; the CasADi virtual machine where there is no compiler or with
``jit=False``). Per control step Python does one buffered call, the plant step and one row
copy into a preallocated log.

Same equations, same order as the Python path, with one difference: the reference window
slides (one new q^N point per cycle), so its point ℓ at step k is q^N at t_{k−1} + (ℓ+1)Δt,
which can differ from q^N(t_k + ℓΔt) in the last bit of the time; the Python path evaluates
those points afresh. The runs agree to rounding (tests/test_compiled_loop.py). A failed solve
(non-finite result) is replaced by the shifted previous controls inside the Function, exactly
as :meth:`RecedingHorizon.step` does, and counted; a non-finite or diverging signal stops the
run with the reason kept. What it does not cover — sensors, filters, anti-windup, continuous FPI,
solvers without a whole-solve Function (only "newton-compiled" and "riccati-newton" have one),
other formulations — :func:`why_not_compiled` names, and
:func:`simulate_compiled` raises ``ValueError`` with that reason.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from workbench.core.compile import FAST_FLAGS, CompileInfo, compile_function
from workbench.core.fastcall import BufferedFunction
from workbench.loop.simulate import RunLog

__all__ = ["why_not_compiled", "cycle_function", "CompiledCycle", "simulate_compiled"]


def why_not_compiled(controller, sensor=None, filter=None) -> str | None:
    """None where :func:`simulate_compiled` applies, otherwise the reason it does not."""
    from workbench.blocks.control.fpi import Deformation
    from workbench.blocks.filters.lowpass import ThirdOrderLowPass
    from workbench.loop.rhc import RHCTracking

    if not isinstance(controller, RHCTracking):
        return "the controller is not an RHCTracking"
    from workbench.core.solvers import SOLVERS

    rhc = controller.rhc
    if rhc.formulation != "embedded" or not hasattr(SOLVERS.get(rhc.solver), "whole_solve"):
        return (f"the compiled cycle needs the embedded formulation with a whole-solve solver "
                f"(newton-compiled, riccati-newton), not {rhc.formulation}/{rhc.solver}")
    if getattr(rhc, "nlp", None) is not None and rhc.nlp.n_h:
        return "path constraints / state bounds need the augmented-Lagrangian outer loop, which the compiled cycle lacks"
    if sensor is not None or filter is not None:
        return "sensor and filter stages are not part of the compiled cycle"
    if controller.smoother is not None and not isinstance(controller.smoother, ThirdOrderLowPass):
        return f"smoother {type(controller.smoother).__name__} has no symbolic form"
    tr = controller.tracker
    if controller.apply == "tracker":
        if tr.anti_windup is not None:
            return "the anti-windup scheme is not part of the compiled cycle"
        if type(tr.deformation)._symbolic_update is Deformation._symbolic_update:
            return f"deformation {type(tr.deformation).__name__} has no symbolic form (_symbolic_update)"
    return None


def cycle_function(controller, solver_options: dict | None = None) -> ca.Function:
    """One control cycle of ``controller`` (an RHCTracking) as a CasADi Function.

    Inputs: w0 (warm start), p (= [x(1); vec q^N window; p_model]), state (the controller's:
    smoother state y (3×nq, column-major), e_Int, stored q̈^Def), meas (= [q; q̇; q̈^Real of the
    previous cycle; started]) and p_ctc (approximate parameters). Outputs: w_next (the next
    warm start: w* — or w0 where the solve failed — shifted by one control, the last repeated),
    info (the whole solve's [J, converged, steps, code, ‖∇J‖∞, violation, finite]), x_next
    (x(2)), state (the next controller state) and row (the logged signals, :data:`ROW_SIGNALS`)."""
    from workbench.core.solvers import SOLVERS

    reason = why_not_compiled(controller)
    if reason is not None:
        raise ValueError(f"controller: {reason}")
    rhc, tracker, smoother = controller.rhc, controller.tracker, controller.smoother
    nlp, prob = rhc.nlp, rhc.problem
    m = prob.model
    nq, nx, nu = m.nq, m.nx, m.nu
    # the solver's whole solve (newton-compiled: dense Newton; riccati-newton: O(HL) Riccati steps)
    solve = SOLVERS.get(rhc.solver).whole_solve(nlp, {**rhc.solver_options, **(solver_options or {})},
                                                with_trajectories=False)
    sym = ca.MX.sym
    w0, p = sym("w0", nlp.n_w), sym("p", int(nlp.p.numel()))
    state, meas, p_ctc = sym("state", 5 * nq), sym("meas", 3 * nq + 1), sym("p_ctc", m.n_parameters)
    y, ei, qdef = state[:3 * nq], state[3 * nq:4 * nq], state[4 * nq:]
    q, qd, qdd_resp, started = meas[:nq], meas[nq:2 * nq], meas[2 * nq:3 * nq], meas[3 * nq]
    w_star, info = solve(w0, p)
    w = ca.if_else(info[6], w_star, w0)  # RecedingHorizon: a failed solve → the shifted previous controls
    Q_traj, QD_traj, U = nlp.decode(w, p)
    x1, pm = p[:nx], p[nx + nq * prob.horizon:]
    x_next = ca.vertcat(Q_traj[:, 1], QD_traj[:, 1])
    u1 = U[:, 0]
    q_opt, qd_opt = x1[:nq], x1[nq:]
    qdd_opt = m.forward_dynamics(q_opt, qd_opt, u1, pm)
    if smoother is not None:
        Y = ca.reshape(y, 3, nq)  # rows y, ẏ, ÿ: the smoother's output before this cycle's input
        target = (Y[0, :].T, Y[1, :].T, Y[2, :].T)
        y_next = ca.vec(smoother.symbolic_step(Y, q_opt))
    else:
        target, y_next = (q_opt, qd_opt, qdd_opt), y
    if controller.apply == "optimized-force":
        zero = ca.MX.zeros(nq)  # no tracker signals (dropped from the log)
        force, des, dfm, err, ei_next, qdef_next, adapt = u1, zero, zero, zero, ei, qdef, ca.MX(0)
    else:
        sig = tracker.symbolic_step(*target, q, qd, qdd_resp, ei, qdef, started, p_ctc)
        force, des, dfm, err = sig["force"], sig["qdd_desired"], sig["qdd_deformed"], sig["error"]
        ei_next, qdef_next, adapt = sig["error_integral"], sig["qdd_deformed"], sig["adaptation"]
    w_next = ca.vertcat(w[nu:], w[-nu:])
    row = ca.vertcat(q, qd, p[nx:nx + nq], q_opt, qd_opt, qdd_opt, u1, *target, force, des, dfm, err, ei, adapt)
    return ca.Function("control_cycle", [w0, p, state, meas, p_ctc],
                       [w_next, info, x_next, ca.vertcat(y_next, ei_next, qdef_next), row],
                       ["w0", "p", "state", "meas", "p_ctc"], ["w_next", "info", "x_next", "state_next", "row"])


#: The cycle's logged signals in ``row`` order, each nq wide except "adaptation" (1).
ROW_SIGNALS = ("q", "qd", "q_nominal", "q_optimized", "qd_optimized", "qdd_optimized", "force_optimized",
               "q_smoothed", "qd_smoothed", "qdd_smoothed", "force", "qdd_desired", "qdd_deformed", "error",
               "error_integral", "adaptation")


@dataclass
class CompiledCycle:
    """The compiled cycle of one controller: the buffered Function and how it was made."""

    function: BufferedFunction
    info: CompileInfo | None
    build_time: float

    @classmethod
    def build(cls, controller, jit: bool = True, flags: tuple[str, ...] = FAST_FLAGS) -> "CompiledCycle":
        t0 = time.perf_counter()
        opts = dict(controller.rhc.solver_options)
        flags = tuple(opts.pop("flags", flags))
        jit = bool(opts.pop("jit", jit)) and jit
        fn = cycle_function(controller, opts)
        info = None
        if jit:
            fn, info = compile_function(fn, flags)
        return cls(BufferedFunction(fn), info, time.perf_counter() - t0)


def simulate_compiled(plant, controller, steps: int, x0=None, *, t0: float = 0.0, config: dict | None = None,
                      jit: bool = True, divergence_limit: float = 1e12, progress: bool | str = False,
                      cycle: CompiledCycle | None = None) -> RunLog:
    """The closed loop of :func:`workbench.loop.simulate.simulate` for an RHCTracking controller
    with the control cycle compiled (see the module docstring). Same signals as ``simulate``
    logs for such a controller (less the sensor/estimator copies); ``config`` gains
    ``"loop": "compiled"`` and the compile record. ``cycle``: a prebuilt :class:`CompiledCycle`."""
    reason = why_not_compiled(controller)
    if reason is not None:
        raise ValueError(f"controller: {reason}")
    if isinstance(steps, bool) or int(steps) != steps or steps < 1:
        raise ValueError(f"steps: must be a positive integer, got {steps!r}")
    if not (math.isfinite(divergence_limit) and divergence_limit > 0):
        raise ValueError(f"divergence_limit: must be a finite number > 0, got {divergence_limit}")
    steps = int(steps)
    cycle = cycle or CompiledCycle.build(controller, jit)
    fn = cycle.function
    a_w, a_p, a_state, a_meas, a_pctc = fn.args
    o_wnext, o_info, o_xnext, o_state, o_row = fn.outputs
    rhc, tracker, smoother = controller.rhc, controller.tracker, controller.smoother
    prob, model = rhc.problem, rhc.problem.model
    nq, nx, nu, HL = model.nq, model.nx, model.nu, prob.horizon
    dt = float(plant.dt)
    plant.reset(x0 if x0 is not None else plant.x)
    controller.reset()
    ref = rhc.reference
    times = t0 + dt * np.arange(steps)
    a_p[nx + nq * HL:] = rhc.parameters
    a_w[:] = np.asarray(rhc.nlp.guess_from_controls(np.zeros((nu, prob.n_controls)), a_p), float).reshape(-1)
    a_state[:] = 0.0
    if smoother is not None:
        a_state[:3 * nq] = smoother.state.ravel(order="F")
    a_meas[:] = 0.0
    a_pctc[:] = tracker.ctc.parameters if tracker is not None else 0.0
    hypothetical = rhc.mode == "hypothetical"
    a_p[:nx] = rhc.x
    window = a_p[nx:nx + nq * HL].reshape(HL, nq)  # a view: row ℓ is q^N(t + ℓΔt)
    window[:] = prob.reference_window(ref, times[0]).T
    last = (HL - 1) * dt
    # the log: one preallocated block, a row per step; names → column ranges
    layout = [*[(n, 1 if n == "adaptation" else nq) for n in ROW_SIGNALS], ("solve_time", 1), ("solve_failed", 1),
              ("solve_converged", 1), ("solve_iterations", 1), ("solve_cost_log10", 1), ("force_applied", nq),
              ("qdd_real", nq), ("disturbance_force", nq)]
    cols, off = {}, 0
    for name, width in layout:
        cols[name] = slice(off, off + width)
        off += width
    block = np.full((steps, off), np.nan)
    c_row, c_solve = slice(0, cols["adaptation"].stop), slice(cols["solve_time"].start, cols["solve_cost_log10"].stop)
    c_fa, c_qr, c_df = cols["force_applied"], cols["qdd_real"], cols["disturbance_force"]
    disturbed = bool(getattr(plant, "disturbances", ()))
    if not disturbed:
        block[:, c_df] = 0.0
    f_apply = cols["force_optimized"] if controller.apply == "optimized-force" else cols["force"]
    step_time = np.full(steps, np.nan)
    status, stop, done, failed_solves = "completed", None, 0, 0
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=steps, desc=progress if isinstance(progress, str) else "simulate (compiled)", leave=False,
                   mininterval=0.5)
    perf, log10, isfinite = time.perf_counter, math.log10, math.isfinite
    start = perf()
    for k in range(steps):
        tic = perf()
        if k > 0:
            window[:-1] = window[1:]  # slide: one new q^N point per cycle
            window[-1] = ref(times[k] + last)
            a_meas[2 * nq:3 * nq] = plant.qdd_real
            a_meas[3 * nq] = 1.0
            if not hypothetical:
                a_p[:nx] = plant.x
        a_meas[:nx] = plant.x
        t_solve = perf()
        fn._eval()
        solve_time = perf() - t_solve
        J, conv, iters, _, _, _, finite = o_info.tolist()
        failed = finite == 0.0
        failed_solves += failed
        line = block[k]
        line[c_row] = o_row
        line[c_solve] = (solve_time, float(failed), float(conv != 0.0 and not failed), iters,
                         log10(1.0 + J) if (not failed and J >= 0.0 and isfinite(J)) else 0.0)
        if not float(np.abs(line[:c_fa.start]).max()) <= divergence_limit:  # NaN too
            status, stop = "stopped", {"step": k, "time": float(times[k]),
                                       "signal": _culprit(line, cols, divergence_limit, ("force_applied", "qdd_real",
                                                                                         "disturbance_force")),
                                       "reason": "non-finite or diverged value"}
            break
        try:
            plant.step(line[f_apply].copy())
        except Exception as exc:
            status, stop = "stopped", {"step": k, "time": float(times[k]), "signal": "plant",
                                       "reason": f"{type(exc).__name__}: {exc}"}
            break
        line[c_fa], line[c_qr] = plant.applied_force, plant.qdd_real
        if disturbed:
            line[c_df] = plant.disturbance_force
        if not float(np.abs(plant.x).max()) <= divergence_limit:
            status, stop = "stopped", {"step": k, "time": float(times[k]), "signal": "x_next",
                                       "reason": "non-finite or diverged value"}
            break
        a_w[:] = o_wnext  # the next cycle: shifted controls, controller state, hypothetical x(2)
        a_state[:] = o_state
        if hypothetical:
            a_p[:nx] = o_xnext
        step_time[k] = perf() - tic
        done = k + 1
        if bar is not None and done % 1000 == 0:
            bar.update(1000)
    wall = perf() - start
    if bar is not None:
        bar.close()
    rhc.failed_solves = failed_solves
    rhc.not_converged = int(done - failed_solves - np.sum(block[:done, cols["solve_converged"]]))
    signals = {name: np.ascontiguousarray(block[:done, cols[name]]) for name, _ in layout}
    for name in ("adaptation", "solve_time", "solve_failed", "solve_converged", "solve_iterations", "solve_cost_log10"):
        signals[name] = signals[name].reshape(-1)
    signals["force_command"] = np.ascontiguousarray(block[:done, f_apply])
    if smoother is None:
        for name in ("q_smoothed", "qd_smoothed", "qdd_smoothed"):
            del signals[name]
    if controller.apply == "optimized-force":
        for name in ("force", "qdd_desired", "qdd_deformed", "error", "error_integral", "adaptation"):
            del signals[name]
    cfg = {**dict(config or {}), "loop": "compiled",
           "compile": None if cycle.info is None else {"mode": cycle.info.mode, "key": cycle.info.key,
                                                       "compile_time": cycle.info.compile_time}}
    log = RunLog(times[:done], signals, tuple(plant.model.coordinates), dt, status, stop, cfg, wall, step_time[:done])
    if stop is not None:
        import warnings
        warnings.warn(f"simulation stopped: {log.summary()}", RuntimeWarning, stacklevel=2)
    return log


def _culprit(line: np.ndarray, cols: dict, limit: float, skip: tuple = ()) -> str:
    """The first signal of a log row with a non-finite or diverged value."""
    for name, sl in cols.items():
        if name not in skip and not np.all(np.abs(line[sl]) <= limit):
            return name
    return "unknown"
