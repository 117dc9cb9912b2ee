"""A reference closed loop for the real-time comparison of ``benchmarks/closed_loop.py``.

Not a test, and not the project's loop: written apart from :mod:`workbench.loop` as the simple
design the project's loops are measured against — one compiled Function per control cycle that
does ONE warm-started Newton step on the embedded problem (the shifted previous controls as the
start, as acados' real-time iteration), a full step without line search, the dense Hessian
∇²J(U) of the roll-out solved by CasADi's sparse LDLᵀ, the forward dynamics by the model's block
elimination of H (:func:`workbench.core.linalg.structured_solve`), then x(2), the smoother and
the tracker of the same controller (their ``symbolic_step`` forms: the same control law, so
the tracking errors compare); the plant — the exact model, explicit Euler — and the loop in
plain NumPy: per cycle one buffered call, one plant step, one row of the log.

:func:`run_reference` takes the experiment's own ``ClosedLoopRun`` (plant, controller, x0,
steps: ``make_run`` of the problem module) and returns the wall time, the real-time factor (and
the one of the median cycle) and the logged q, q^N.
"""
from __future__ import annotations

import time

import casadi as ca
import numpy as np

from workbench.core.compile import FAST_FLAGS, compile_function
from workbench.core.fastcall import BufferedFunction
from workbench.loop.warmstart import shift

__all__ = ["reference_cycle", "run_reference"]


def reference_cycle(controller) -> ca.Function:
    """(w0, p, state, meas, p_ctc) -> (w_next, x_next, state_next, force): one Newton step
    w = w0 − ∇²J(w0)⁻¹∇J(w0) on the controller's embedded NLP, x(2) from the roll-out, the
    smoother on q^O = x(1), the tracker on the smoothed target (no line search, no test)."""
    rhc, tracker, smoother = controller.rhc, controller.tracker, controller.smoother
    nlp, prob = rhc.nlp, rhc.problem
    m = prob.model
    nq, nx, nu = m.nq, m.nx, m.nu
    g = ca.gradient(nlp.f, nlp.w)
    H = ca.hessian(nlp.f, nlp.w)[0]
    f_gH = ca.Function("newton_data", [nlp.w, nlp.p], [g, H])
    sym = ca.MX.sym
    w0, p = sym("w0", nlp.n_w), sym("p", int(nlp.p.numel()))
    state, meas, p_ctc = sym("state", 5 * nq), sym("meas", 3 * nq + 1), sym("p_ctc", m.n_parameters)
    gk, Hk = f_gH(w0, p)
    w = w0 - ca.solve(Hk, gk, "ldl")
    Q_traj, QD_traj, U = nlp.decode(w, p)
    x1 = p[:nx]
    x_next = ca.vertcat(Q_traj[:, 1], QD_traj[:, 1])
    y, ei, qdef = state[:3 * nq], state[3 * nq:4 * nq], state[4 * nq:]
    q, qd, qdd_resp, started = meas[:nq], meas[nq:2 * nq], meas[2 * nq:3 * nq], meas[3 * nq]
    Y = ca.reshape(y, 3, nq)
    y_next = ca.vec(smoother.symbolic_step(Y, x1[:nq]))
    sig = tracker.symbolic_step(Y[0, :].T, Y[1, :].T, Y[2, :].T, q, qd, qdd_resp, ei, qdef, started, p_ctc)
    return ca.Function("reference_cycle", [w0, p, state, meas, p_ctc],
                       [shift(w, nu), x_next, ca.vertcat(y_next, sig["error_integral"], sig["qdd_deformed"]),
                        sig["force"]])


def run_reference(run, jit: bool = True, steps: int | None = None, cycle: BufferedFunction | None = None) -> dict:
    """The closed loop of ``run`` (a ClosedLoopRun of an RHCTracking controller in hypothetical
    mode with a smoother and a tracker) with the reference cycle; {"wall_time_s",
    "real_time_factor", "steps", "q", "q_nominal", "build_time_s", "cycle"}."""
    controller, plant = run.controller, run.plant
    rhc, tracker, smoother = controller.rhc, controller.tracker, controller.smoother
    if rhc.mode != "hypothetical" or smoother is None or tracker is None:
        raise ValueError("run: the reference loop covers the hypothetical-mode RHC with smoother and tracker")
    t0 = time.perf_counter()
    if cycle is None:
        fn = reference_cycle(controller)
        if jit:
            fn, _ = compile_function(fn, FAST_FLAGS)
        cycle = BufferedFunction(fn)
    build = time.perf_counter() - t0
    prob, model = rhc.problem, rhc.problem.model
    nq, nx, nu, HL, dt = model.nq, model.nx, model.nu, prob.horizon, float(plant.dt)
    n = int(steps or run.steps)
    controller.reset()
    a_w, a_p, a_state, a_meas, a_pctc = cycle.args
    o_w, o_x, o_state, o_force = cycle.outputs
    a_p[nx + nq * HL:] = rhc.parameters
    a_w[:] = np.zeros(nu * prob.n_controls)
    a_state[:] = 0.0
    a_state[:3 * nq] = smoother.state.ravel(order="F")
    a_pctc[:] = tracker.ctc.parameters
    a_meas[:] = 0.0
    a_p[:nx] = rhc.x
    window = a_p[nx:nx + nq * HL].reshape(HL, nq)
    ref, last = rhc.reference, (HL - 1) * dt
    window[:] = prob.reference_window(ref, 0.0).T
    fd = BufferedFunction(model.forward_dynamics)  # the plant: exact model, explicit Euler
    f_q, f_qd, f_u, f_p = fd.args
    f_p[:] = plant.parameters
    x = np.asarray(run.x0, float).copy()
    qdd = np.zeros(nq)
    q_log, qn_log = np.empty((n, nq)), np.empty((n, nq))
    nominal = controller.nominal
    cycle_time = np.empty(n)
    perf = time.perf_counter
    tic = perf()
    for k in range(n):
        t0 = perf()
        t = k * dt
        if k > 0:
            a_w[:] = o_w
            a_state[:] = o_state
            a_p[:nx] = o_x
            window[:-1] = window[1:]
            window[-1] = ref(t + last)
            a_meas[2 * nq:3 * nq] = qdd
            a_meas[3 * nq] = 1.0
        a_meas[:nx] = x
        cycle._eval()
        f_q[:], f_qd[:], f_u[:] = x[:nq], x[nq:], o_force
        fd._eval()
        qdd = fd.outputs[0].copy()
        q_log[k] = x[:nq]
        x = np.concatenate([x[:nq] + dt * x[nq:], x[nq:] + dt * qdd])
        cycle_time[k] = perf() - t0
    wall = perf() - tic
    for k in range(n):  # the nominal trajectory for the error, outside the clock
        qn_log[k] = nominal(k * dt)
    return {"wall_time_s": wall, "real_time_factor": n * dt / wall, "steps": n, "dt": dt, "q": q_log,
            "q_nominal": qn_log,
            "build_time_s": build, "cycle": cycle, "finite": bool(np.isfinite(q_log).all()),
            "cycle_median_s": float(np.median(cycle_time[1:])) if n > 1 else float("nan")}
