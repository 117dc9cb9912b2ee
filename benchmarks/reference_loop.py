"""A reference closed loop for the real-time comparison of ``benchmarks/closed_loop.py``.

Not a test, and not the project's loop: written apart from :mod:`workbench.loop` as the simple
design the project's loops are measured against — one compiled Function per control cycle that
does ONE warm-started Newton step on the embedded problem (the shifted previous controls as the
start, as acados' real-time iteration), a full step without line search, the dense Hessian
∇²J(U) of the roll-out solved by CasADi's sparse LDLᵀ, the forward dynamics by the model's block
elimination of H (:func:`workbench.core.linalg.structured_solve`), then x(2), the smoother and
the tracker of the same controller (their ``symbolic_step`` forms: the same control law, so
the tracking errors compare); the plant — the exact model, explicit Euler — and the loop in
plain NumPy: per cycle one buffered call, one plant step, one row of the log. It compiles with
CasADi's code generator and the C compiler itself (and binds the call with ``Function.buffer``),
so of the workbench it uses only the experiment's run objects.

:func:`run_reference` takes the experiment's own ``ClosedLoopRun`` (plant, controller, x0,
steps: ``make_run`` of the problem module) and returns the wall time, the real-time factor (and
the one of the median cycle) and the logged q, q^N.
"""
from __future__ import annotations

import os
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np

import workbench as wb

__all__ = ["reference_cycle", "run_reference", "reference_row", "summarise", "errors"]

#: the command the project's compiled solvers are built with (its FAST_FLAGS and CODE_FLAGS): the
#: comparison is of the two designs, not of compiler options
FLAGS = ("-O3", "-march=native", "-fPIC", "-fno-semantic-interposition", "-fno-math-errno")


def _dense(fn: ca.Function) -> ca.Function:
    """``fn`` with dense outputs (a buffer binds nonzeros: densified once, symbolically)."""
    if all(fn.sparsity_out(i).is_dense() for i in range(fn.n_out())):
        return fn
    sym = ca.SX if fn.is_a("SXFunction") else ca.MX
    ins = [sym.sym(f"a{i}", fn.sparsity_in(i)) for i in range(fn.n_in())]
    return ca.Function(f"{fn.name()}_dense", ins, [ca.densify(o) for o in fn.call(ins)])


def _compiled(fn: ca.Function) -> ca.Function:
    """``fn`` as C (CasADi's code generator, the C compiler $CC / gcc / cc / clang with
    :data:`FLAGS`), loaded back; ``fn`` itself where there is no compiler."""
    cc = os.environ.get("CC") or next((c for c in ("gcc", "cc", "clang") if shutil.which(c)), None)
    if cc is None:
        return fn
    folder = Path(tempfile.mkdtemp(prefix="reference_loop_"))
    cg = ca.CodeGenerator(f"{fn.name()}_gen.c", {"with_header": False})
    cg.add(fn)
    cg.generate(str(folder) + os.sep)
    lib = folder / f"{fn.name()}.so"
    subprocess.run([*shlex.split(cc), *FLAGS, "-shared", str(folder / f"{fn.name()}_gen.c"), "-o", str(lib),
                    "-lm"], check=True, capture_output=True)
    return ca.external(fn.name(), str(lib))


class _Call:
    """A Function whose arguments and results are bound once to NumPy arrays (CasADi's
    ``Function.buffer``): ``args`` filled in place, ``_eval()``, ``outputs`` read (overwritten by
    the next call). Outputs must be dense (:func:`_dense`)."""

    def __init__(self, fn: ca.Function) -> None:
        self.fn = fn
        self._buf, self._eval = fn.buffer()
        self.args = [np.zeros(fn.nnz_in(i)) for i in range(fn.n_in())]
        self.outputs = [np.zeros(fn.numel_out(i)) for i in range(fn.n_out())]
        for i, a in enumerate(self.args):
            self._buf.set_arg(i, memoryview(a))
        for i, o in enumerate(self.outputs):
            self._buf.set_res(i, memoryview(o))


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
                       [ca.vertcat(w[nu:], w[-nu:]),  # the next warm start: shifted, the last control repeated
                        x_next, ca.vertcat(y_next, sig["error_integral"], sig["qdd_deformed"]), sig["force"]])


def run_reference(run, controller=None, jit: bool = True, steps: int | None = None,
                  cycle: _Call | None = None) -> dict:
    """The closed loop of ``run`` (a ClosedLoopRun: its plant, x0 and steps) with the reference
    cycle of ``controller`` (the RHCTracking controller in hypothetical mode with a smoother and a
    tracker that the experiment builds from ``run``'s declaration; default ``run.controller``);
    {"wall_time_s", "real_time_factor", "steps", "q", "q_nominal", "build_time_s", "cycle"}."""
    controller, plant = controller if controller is not None else run.controller, run.plant
    rhc, tracker, smoother = controller.rhc, controller.tracker, controller.smoother
    if rhc.mode != "hypothetical" or smoother is None or tracker is None:
        raise ValueError("run: the reference loop covers the hypothetical-mode RHC with smoother and tracker")
    t0 = time.perf_counter()
    if cycle is None:
        fn = _dense(reference_cycle(controller))
        cycle = _Call(_compiled(fn) if jit else fn)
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
    fd = _Call(_dense(model.forward_dynamics))  # the plant: exact model, explicit Euler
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


def errors(q, q_nominal) -> dict:
    """RMS and max |q^N − q| per joint over the run."""
    e = np.asarray(q_nominal, float) - np.asarray(q, float)
    return {"rms_error_nominal": np.sqrt(np.mean(e ** 2, axis=0)).tolist(),
            "max_abs_error_nominal": np.max(np.abs(e), axis=0).tolist()}


def reference_row(label: str, exp: wb.Experiment, opts, extra: dict, cache: dict, jit: bool, controller) -> dict:
    """The reference loop on the run the experiment ``exp`` declares for its typed options
    ``opts`` (the ``make_run`` of the problem module that registered it) with ``controller``
    (the one the experiment built from it), as a row of ``benchmarks/closed_loop.py``; ``cache``
    keeps the built cycle per label."""
    make_run = sys.modules[exp.options.__module__].make_run
    res = run_reference(make_run(opts, True), controller, jit=jit, cycle=cache.get(label))
    cache[label] = res["cycle"]
    n, dt = res["steps"], res["dt"]
    return {"scenario": label, "loop": "reference", "solver": "one Newton step (dense, full step)", "variant":
            "reference", "experiment": exp.name, "arguments": extra, "status": "completed" if res["finite"] else
            "non-finite", "steps": n, "dt": dt, "wall_time_s": res["wall_time_s"], "simulated_time_s": n * dt,
            "real_time_factor": res["real_time_factor"], "build_time_s": res["build_time_s"],
            "cycle_median_s": res["cycle_median_s"], "real_time_factor_from_median_cycle": dt / res["cycle_median_s"],
            **errors(res["q"], res["q_nominal"])}


def summarise(runs: list[dict], key: str = "real_time_factor") -> list[dict]:
    """Per scenario: the median ``key`` (the wall-time real-time factor, or the median cycle's,
    which a load spike moves less) of every variant × loop over the repeats, the best project
    row, the reference and their ratio, compiled over Python per variant."""
    out = []
    for scen in dict.fromkeys(r["scenario"] for r in runs):
        here = [r for r in runs if r["scenario"] == scen]
        med = {}
        for vl in dict.fromkeys((r["variant"], r["loop"]) for r in here):
            med[f"{vl[0]}/{vl[1]}"] = float(np.median([r[key] for r in here if (r["variant"], r["loop"]) == vl]))
        ref = med.pop("reference/reference", None)
        best = max(med, key=med.get) if med else None
        comp = {v: med[f"{v}/compiled"] / med[f"{v}/python"] for v in dict.fromkeys(r["variant"] for r in here)
                if f"{v}/compiled" in med and f"{v}/python" in med}
        out.append({"scenario": scen, "measure": key, "rows": med, "best": best,
                    "best_real_time_factor": best and med[best], "reference_real_time_factor": ref,
                    "best_over_reference": (med[best] / ref) if (best and ref) else None,
                    "compiled_over_python": comp})
    return out
