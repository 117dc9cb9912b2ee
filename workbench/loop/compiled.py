"""The RHC + tracking control cycle as ONE CasADi Function (run by the "compiled" stepper).

:func:`workbench.loop.simulate.simulate` with the Python stepper runs an
:class:`~workbench.loop.rhc.RHCTracking` controller as Python objects: the RHC step, the smoother
(3.32) and the adaptive tracker (kinematic block 3.3/3.4 → deformation 3.14/3.20/Alg. 1 →
approximate-model CTC 5.4a) each cost a few NumPy calls per cycle — at dt = 1e-4 s (SCARA,
§3.3.2) that Python work alone exceeds the 100 µs a real-time cycle has. Here the same
equations are one Function

    (w0, p, [smoother state; e_Int; q̈^Def], [q; q̇; q̈^Real; started], p̂) ->
        (next warm start, solve info, x(2), next controller state, the cycle's signals, Σ signals²)

built by :func:`cycle_function` from the solver's whole-solve Function (``whole_solve`` of
:mod:`~workbench.core.solvers.newton_compiled` or :mod:`~workbench.core.solvers.riccati_newton`)
and the blocks' ``symbolic_step`` methods, with the warm-start shift and the failed-solve
fallback of :mod:`workbench.loop.warmstart` (the same rules the Python blocks apply), and
compiled by :class:`CompiledCycle` with ``-O3 -march=native`` (cached on disk,
:mod:`workbench.core.compile`; the CasADi virtual machine where there is no compiler or with
``jit=False``). :class:`workbench.loop.steppers.CompiledStepper` calls it once per control step.
Where the reference q^N(t) traces into a CasADi expression (:func:`symbolic_reference`: NumPy
ufuncs of t, checked against the Python values) the cycle also computes the window's new point
and slides the window itself; otherwise Python does, one point per cycle.
What it does not cover — sensors, filters, anti-windup, continuous FPI, solvers without a
whole-solve Function (only "newton-compiled" and "riccati-newton" have one), other formulations,
path constraints / state bounds — :func:`why_not_compiled` names.
"""
from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import casadi as ca
import numpy as np

from workbench.core.compile import FAST_FLAGS, CompileInfo, compile_function
from workbench.core.fastcall import BufferedFunction
from workbench.loop.signals import CYCLE_ROW
from workbench.loop.warmstart import fall_back, shift

__all__ = ["why_not_compiled", "cycle_function", "symbolic_reference", "CompiledCycle", "ROW_SIGNALS"]

#: times at which a traced q^N(t) must equal the Python one (:func:`symbolic_reference`)
PROBE_TIMES = (0.0, 1e-4, 0.0371, 0.25, 1.0, 3.7, 12.5)

#: The cycle's logged signals in ``row`` order (:data:`workbench.loop.signals.CYCLE_ROW`).
ROW_SIGNALS = CYCLE_ROW


def why_not_compiled(controller, sensor=None, filter=None) -> str | None:
    """None where the compiled cycle applies to ``controller`` (with this sensor and filter),
    otherwise the reason it does not."""
    from workbench.blocks.control.fpi import Deformation
    from workbench.blocks.filters.lowpass import ThirdOrderLowPass
    from workbench.loop.rhc import RHCTracking

    if not isinstance(controller, RHCTracking):
        return "the controller is not an RHCTracking"
    from workbench.core.solvers import SOLVERS

    rhc = controller.rhc
    nlp = getattr(rhc, "nlp", None)
    if nlp is None or not nlp.controls_only or not hasattr(SOLVERS.get(rhc.solver), "whole_solve"):
        return (f"the compiled cycle needs the embedded formulation with a whole-solve solver "
                f"(newton-compiled, riccati-newton), not {rhc.formulation}/{rhc.solver}")
    if nlp.n_h:
        return "path constraints / state bounds need the augmented-Lagrangian outer loop, which the compiled cycle lacks"
    if (rhc.solver_options or {}).get("shooting") == "multiple":
        return ("shooting='multiple' (the gap-tolerant phase) is a Python loop over small Functions; the compiled "
                "cycle runs the single-shooting solve")
    if getattr(rhc.problem, "has_control_rates", False):
        return "control rates need the previous control as an NLP parameter, which the compiled cycle does not carry"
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


def symbolic_reference(reference, nq: int, probe_times=PROBE_TIMES) -> ca.Function | None:
    """q^N(t) as a CasADi Function ``t -> q^N`` (nq), traced from the Python callable with a
    symbolic t — where that works: NumPy's ufuncs on a CasADi value give CasADi expressions — and
    equal to the Python values at ``probe_times`` (to 1e-12 relative); None otherwise (a branch
    on t, ``math.sin``, an interpolation table, … raise on a symbol: the cycle then takes the
    point from Python). Inside the cycle the new point of the sliding window costs no Python."""
    t = ca.SX.sym("t")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # CasADi's notice on NumPy functions of its values
            out = reference(t)
            if isinstance(out, (np.ndarray, list, tuple)):
                out = ca.vertcat(*[ca.SX(v) for v in (out.ravel() if isinstance(out, np.ndarray) else out)])
            expr = ca.vec(ca.SX(out))
        if expr.numel() != nq or any(not ca.is_equal(v, t) for v in ca.symvar(expr)):
            return None
        fn = ca.Function("reference_point", [t], [expr])
        for tp in probe_times:
            want = np.asarray(reference(float(tp)), float).ravel()
            got = np.asarray(fn(tp), float).ravel()
            if want.shape != got.shape or not np.all(np.abs(got - want) <= 1e-12 * np.maximum(1.0, np.abs(want))):
                return None
        return fn
    except Exception:  # noqa: BLE001 — any failure to trace means: keep the Python reference
        return None


def cycle_function(controller, solver_options: dict | None = None,
                   reference: ca.Function | None = None) -> ca.Function:
    """One control cycle of ``controller`` (an RHCTracking) as a CasADi Function.

    Inputs: w0 (warm start), p (= [x(1); vec q^N window; p_model]), state (the controller's:
    smoother state y (3×nq, column-major), e_Int, stored q̈^Def), meas (= [q; q̇; q̈^Real of the
    previous cycle; started]) and p_ctc (approximate parameters). Outputs: w_next (the next
    warm start: w* — or w0 where the solve failed — shifted by one control, the last repeated),
    info (the whole solve's [J, converged, steps, code, ‖∇J‖∞, violation, finite]), x_next
    (x(2)), state (the next controller state), row (the logged signals, :data:`ROW_SIGNALS`,
    then the solve signals of :data:`workbench.loop.signals.SOLVE` with NaN for the solve time,
    which the stepper measures) and row_norm2 (Σ row_i² over the row less the time: NaN or ∞ when
    a value is, so the stepper tests the whole row against the divergence limit with one number).

    ``reference`` (q^N(t) as a Function, :func:`symbolic_reference`): the window's last point is
    computed inside — one more input t_new (its time) — and the slid window comes out
    (``window_next``: the window's points 1…HL−1, the stepper lands them in the next cycle's p),
    so the sliding costs no Python."""
    from workbench.core.solvers import SOLVERS

    reason = why_not_compiled(controller)
    if reason is not None:
        raise ValueError(f"controller: {reason}")
    rhc, tracker, smoother = controller.rhc, controller.tracker, controller.smoother
    nlp, prob = rhc.nlp, rhc.problem
    m = prob.model
    nq, nx, nu = m.nq, m.nx, m.nu
    # the solver's whole solve (newton-compiled: dense Newton; riccati-newton: O(HL) Riccati steps),
    # without the stationarity of a result its last step did not test: the cycle does not log it
    solve = SOLVERS.get(rhc.solver).whole_solve(nlp, {**rhc.solver_options, **(solver_options or {})},
                                                with_trajectories=False, with_stationarity=False)
    sym = ca.MX.sym
    w0, p_in = sym("w0", nlp.n_w), sym("p", int(nlp.p.numel()))
    nw = nq * prob.horizon  # the q^N window in p: point-major, after x(1)
    t_new = sym("t_new", 1 if reference is not None else 0)
    if reference is not None:
        window = ca.vertcat(p_in[nx:nx + nw - nq], reference(t_new))
        p = ca.vertcat(p_in[:nx], window, p_in[nx + nw:])
    else:
        p = p_in
    state, meas, p_ctc = sym("state", 5 * nq), sym("meas", 3 * nq + 1), sym("p_ctc", m.n_parameters)
    y, ei, qdef = state[:3 * nq], state[3 * nq:4 * nq], state[4 * nq:]
    q, qd, qdd_resp, started = meas[:nq], meas[nq:2 * nq], meas[2 * nq:3 * nq], meas[3 * nq]
    w_star, info = solve(w0, p)
    w = fall_back(info[6], w_star, w0)  # a failed (non-finite) solve → its warm start, the shifted previous controls
    x1, pm = p[:nx], p[nx + nq * prob.horizon:]
    u1 = ca.DM(prob.control_scales) * w[:nu] if prob.is_scaled else w[:nu]  # embedded: w = vec U (scaled)
    q_opt, qd_opt = x1[:nq], x1[nq:]
    qdd_opt = m.forward_dynamics(q_opt, qd_opt, u1, pm)
    # x(2) of the roll-out, its first Euler step x(1) + Δt·[q̇; q̈^O] (the operations of
    # nlp.decode's roll-out, without rolling the rest of the horizon out)
    x_next = ca.vertcat(q_opt + prob.dt * qd_opt, qd_opt + prob.dt * qdd_opt)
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
    w_next = shift(w, nu)  # embedded: w = vec U
    # the solve signals (workbench.loop.signals.solve_row, in C): the stepper writes only the time
    J, finite = info[0], info[6]
    ok = finite != 0
    solve = ca.vertcat(np.nan, 1 - ok, ca.logic_and(info[1] != 0, ok), info[2],
                       ca.if_else(ca.logic_and(ok, J >= 0), ca.log10(1 + J), 0))
    signals = ca.vertcat(q, qd, p[nx:nx + nq], q_opt, qd_opt, qdd_opt, u1, *target, force, des, dfm, err, ei, adapt)
    row = ca.vertcat(signals, solve)
    # Σ row² less the time (NaN here): the driver's cheap divergence test of the row, one number
    norm2 = ca.sumsqr(signals) + ca.sumsqr(solve[1:])
    ins, outs = [w0, p_in, state, meas, p_ctc], [w_next, info, x_next, ca.vertcat(y_next, ei_next, qdef_next), row, norm2]
    names_in, names_out = ["w0", "p", "state", "meas", "p_ctc"], ["w_next", "info", "x_next", "state_next", "row", "row_norm2"]
    if reference is not None:
        ins, names_in = ins + [t_new], names_in + ["t_new"]
        outs, names_out = outs + [p[nx + nq:nx + nw]], names_out + ["window_next"]
    return ca.Function("control_cycle", ins, outs, names_in, names_out)


@dataclass
class CompiledCycle:
    """The compiled cycle of one controller: the buffered Function and how it was made."""

    function: BufferedFunction
    info: CompileInfo | None
    build_time: float
    #: q^N(t) computed inside the cycle (:func:`symbolic_reference`), else taken from Python
    reference_inside: bool = False

    @classmethod
    def build(cls, controller, jit: bool = True, flags: tuple[str, ...] = FAST_FLAGS) -> "CompiledCycle":
        t0 = time.perf_counter()
        opts = dict(controller.rhc.solver_options)
        flags = tuple(opts.pop("flags", flags))
        jit = bool(opts.pop("jit", jit)) and jit
        reference = symbolic_reference(controller.rhc.reference, controller.rhc.problem.model.nq)
        fn = cycle_function(controller, opts, reference)
        info = None
        if jit:
            fn, info = compile_function(fn, flags)
        return cls(BufferedFunction(fn), info, time.perf_counter() - t0, reference is not None)
