"""Steppers of the closed-loop driver: how the controller's part of a step is computed.

:func:`workbench.loop.simulate.simulate` owns the loop — input checks, the plant step, the
observers, the stop rules, timing, progress bar and the :class:`~workbench.loop.log.RunLog`. A
stepper computes what happens *before* the plant step of step k: it reads the plant, runs the
controller and hands back the control and the controller's signals. Two are registered in
:data:`STEPPERS`:

* ``"python"`` (:class:`PythonStepper`) — sensor → filter → ``controller.step(t, Measurement)``,
  the blocks as Python objects; any controller, sensor and filter.
* ``"compiled"`` (:class:`CompiledStepper`) — an :class:`~workbench.loop.rhc.RHCTracking`
  controller's whole cycle (RHC solve, x(2), q̈^O, smoothing, FPI tracking, CTC) as ONE compiled
  CasADi Function (:mod:`workbench.loop.compiled`); Python does one buffered call and one row
  copy. :meth:`CompiledStepper.why_not` names what it does not cover.

``stepper="auto"`` takes the compiled stepper where it applies and says why not otherwise
(:func:`choose`). The protocol (both classes implement it; a new stepper registers itself):

``why_not(controller, sensor, filter) -> str | None``  (class method: None where it applies)
``start(plant, controller, sensor, filter, times)``    before the clock starts: build, reset
``control(k, line) -> (u, row)``   the control of step k (at ``times[k]``) and the controller's
        signals: ``row`` a dict (name → value, a str for a text signal), or None where they were
        written in place — into the layout given by ``bind``, whose row k is ``line`` (None
        before the layout is fixed) —, or :data:`WITHIN`: written in place, and the stepper
        itself found every value of its part finite and within ``divergence_limit`` (an
        attribute the driver sets before ``start`` where the stepper has it; the test must be
        sufficient: where unsure, return None and the driver tests)
``bind(names, views, block, span) -> None``   the log layout fixed after the first step
``finish(signals) -> dict``     the signals of the finished run (renamed, pruned)
``info() -> dict``              entries for the run's configuration (e.g. the compile record)
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from workbench.core.registry import Registry
from workbench.loop.signals import CYCLE_ROW, MEASURED, SOLVE

__all__ = ["Measurement", "NotApplicable", "STEPPERS", "PythonStepper", "CompiledStepper", "choose", "WITHIN",
           "fast_bound"]

#: name → stepper class (``simulate(..., stepper=NAME)``).
STEPPERS: Registry = Registry("stepper", home=__name__)


class _Within:
    def __repr__(self) -> str:
        return "WITHIN"


#: ``control``'s second value for a part written in place and tested by the stepper (see above).
WITHIN = _Within()


def fast_bound(limit: float) -> float:
    """limit²(1 − 1e-9): Σ v_i² ≤ it implies every |v_i| ≤ limit (false for NaN), with a margin far
    above the rounding of the sum; 0 where limit² would overflow (then only the exact test of
    max|v_i| decides)."""
    return limit * limit * (1.0 - 1e-9) if limit < 1e150 else 0.0


@dataclass(slots=True)
class Measurement:
    """What the controller sees at t_k: q, q̇ and the response q̈ of the previous cycle (None at k = 0)."""

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray | None
    q_measured: np.ndarray | None = None


class NotApplicable(ValueError):
    """A stepper asked for by name does not cover this controller/sensor/filter; ``reason`` says why."""

    def __init__(self, stepper: str, reason: str) -> None:
        super().__init__(f"stepper: {stepper!r} does not apply: {reason}")
        self.stepper, self.reason = stepper, reason


def choose(stepper, controller, sensor=None, filter=None):
    """(stepper object, why "auto" fell back or None) for ``simulate``'s ``stepper`` argument:
    a registered name, "auto", or an object implementing the protocol (checked with its
    ``why_not``). Raises :class:`NotApplicable` where the stepper asked for does not apply."""
    if isinstance(stepper, str):
        if stepper == "auto":
            reason = CompiledStepper.why_not(controller, sensor, filter)
            return (CompiledStepper(), None) if reason is None else (PythonStepper(), reason)
        if stepper not in STEPPERS:
            raise ValueError(f"stepper: expected 'auto' or one of {STEPPERS.names()}, got {stepper!r}")
        stepper = STEPPERS.get(stepper)()
    if not all(hasattr(stepper, a) for a in ("why_not", "start", "control", "bind", "finish", "info")):
        raise ValueError(f"stepper: {type(stepper).__name__} does not implement the stepper protocol "
                         "(why_not, start, control, bind, finish, info)")
    reason = stepper.why_not(controller, sensor, filter)
    if reason is not None:
        raise NotApplicable(stepper.name, reason)
    return stepper, None


@STEPPERS.register("python")
class PythonStepper:
    """The blocks as Python objects. Step k (t_k = t0 + kΔt):

    1. read the plant state (q, q̇) at t_k and the realized acceleration q̈^Real of the last step
       (the response to the previous control, fed back by the FPI deformations);
    2. ``sensor(k, q)`` → q_o (``sensor.measure`` or a callable; default q_o = q);
    3. ``filter.step(q_o)`` → (q, q̇, q̈) estimates; without a filter the controller gets q_o,
       the exact q̇ and the last q̈^Real;
    4. ``controller.step(t_k, Measurement) -> (u, signals)``.

    Logged: :data:`~workbench.loop.signals.MEASURED`, the controller's signals (one clashing with
    those names gets a ``ctrl_`` prefix) and u as ``plant.control_name`` (default "force_command").
    """

    def __init__(self) -> None:
        self.views = None

    @classmethod
    def why_not(cls, controller, sensor=None, filter=None) -> str | None:
        return None

    def start(self, plant, controller, sensor, filter, times) -> None:
        self.views = None  # until bind: a stepper object may run several times
        self.plant, self.controller, self.filter, self.times = plant, controller, filter, times
        self.measure = None if sensor is None else getattr(sensor, "measure", sensor)
        self.control_name = getattr(plant, "control_name", "force_command")
        if hasattr(controller, "prepare"):  # build/compile solvers before the clock starts
            controller.prepare()
        controller.reset()
        if filter is not None:
            filter.reset()

    def bind(self, names, views, block, span) -> None:
        # in place only where the row is exactly MEASURED + the controller's names + u (no ctrl_ renaming)
        n = len(MEASURED)
        if tuple(names[:n]) == MEASURED and names[-1] == self.control_name and len(names) > n:
            self.signal_names = tuple(names[n:-1])
            self.views = views

    def control(self, k: int, line):
        plant, t = self.plant, self.times[k]
        q, qd = plant.q.copy(), plant.qd.copy()
        qdd = plant.qdd_real
        qdd_prev = qdd.copy() if k > 0 and qdd is not None else None
        q_o = q if self.measure is None else np.asarray(self.measure(k, q), dtype=float).reshape(-1)
        if self.filter is not None:
            qs, qds, qdds = self.filter.step(q_o)
            meas = Measurement(np.asarray(qs, float), np.asarray(qds, float),
                               np.asarray(qdds, float) if k > 0 else None, q_o)
        else:
            meas = Measurement(q_o, qd, qdd_prev, q_o)
        u, signals = self.controller.step(t, meas)
        u = np.asarray(u, dtype=float).reshape(-1)
        v = self.views
        if v is not None and tuple(signals) == self.signal_names:  # the first row's layout: in place
            v[0][k], v[1][k], v[2][k], v[3][k], v[4][k], v[-1][k] = q, qd, q_o, meas.q, meas.qd, u
            for view, value in zip(v[5:-1], signals.values()):
                view[k] = value
            return u, None
        row = dict(zip(MEASURED, (q, qd, q_o, meas.q, meas.qd)))
        row.update({f"ctrl_{n}" if n in row else n: value for n, value in signals.items()})
        row[self.control_name] = u
        return u, row

    def finish(self, signals: dict) -> dict:
        return signals

    def info(self) -> dict:
        return {}


@STEPPERS.register("compiled")
class CompiledStepper:
    """An RHCTracking controller's whole control cycle as one compiled Function per step.

    jit: compile with the C compiler (False: CasADi's virtual machine — same Function, for tests);
    cycle: a prebuilt :class:`~workbench.loop.compiled.CompiledCycle` (else built in ``start``,
    before the clock). Same equations, same order as the Python stepper, one difference: the
    q^N window slides (one new point per cycle), so its point ℓ at step k is q^N at
    t_{k−1} + (ℓ+1)Δt, which can differ from q^N(t_k + ℓΔt) in the last bit of the time; the runs
    agree to rounding (tests/test_compiled_loop.py). Logs :data:`~workbench.loop.signals.CYCLE_ROW`
    (less the smoother's or the tracker's where the controller has none), the solve signals and
    ``force_command`` — not the sensor/estimator copies (there are none)."""

    def __init__(self, jit: bool = True, cycle=None) -> None:
        self.jit, self.cycle = bool(jit), cycle
        self.bound = False
        self.divergence_limit: float | None = None  # set by the driver: rows within it are WITHIN

    @classmethod
    def why_not(cls, controller, sensor=None, filter=None) -> str | None:
        from workbench.loop.compiled import why_not_compiled
        return why_not_compiled(controller, sensor, filter)

    def start(self, plant, controller, sensor, filter, times) -> None:
        from workbench.loop.compiled import CompiledCycle

        self.bound = False  # until bind: a stepper object may run several times (same controller)
        if self.cycle is None:
            self.cycle = CompiledCycle.build(controller, self.jit)
        fn = self.fn = self.cycle.function
        self.inside = self.cycle.reference_inside  # q^N(t) in the compiled call: no window slide in Python
        self.a_w, self.a_p, self.a_state, self.a_meas, a_pctc = fn.args[:5]
        self.a_t = fn.args[5] if self.inside else None
        self.o_wnext, self.o_info, self.o_xnext, self.o_state, self.o_row, self.o_norm2 = fn.outputs[:6]
        rhc, tracker, smoother = controller.rhc, controller.tracker, controller.smoother
        prob, model = rhc.problem, rhc.problem.model
        nq, nx, nu, HL = model.nq, model.nx, model.nu, prob.horizon
        self.plant, self.controller, self.times, self.nq, self.nx = plant, controller, times, nq, nx
        controller.reset()
        self.ref, self.last = rhc.reference, (HL - 1) * float(plant.dt)
        a_p = self.a_p
        a_p[nx + nq * HL:] = rhc.parameters
        self.a_w[:] = np.asarray(rhc.nlp.guess_from_controls(np.zeros((nu, prob.n_controls)), a_p), float).reshape(-1)
        self.a_state[:] = 0.0
        if smoother is not None:
            self.a_state[:3 * nq] = smoother.state.ravel(order="F")
        self.a_meas[:] = 0.0
        a_pctc[:] = tracker.ctc.parameters if tracker is not None else 0.0
        self.hypothetical = rhc.mode == "hypothetical"
        a_p[:nx] = rhc.x
        self.window = a_p[nx:nx + nq * HL].reshape(HL, nq)  # a view: row ℓ is q^N(t + ℓΔt)
        self.window[:] = prob.reference_window(self.ref, times[0]).T
        self.t_new = (times + self.last).tolist()  # the time of step k's new q^N point (Python floats)
        self.p_odd = a_p.copy()  # the odd steps' p: the model parameters, the rest written per step
        self.window_odd = self.p_odd[nx:nx + nq * HL].reshape(HL, nq)
        widths = [1 if n == "adaptation" else nq for n in CYCLE_ROW]
        self.row_slices, off = [], 0
        for w in widths:
            self.row_slices.append(slice(off, off + w) if w > 1 else off)
            off += w
        self.n_row = off
        applied = "force_optimized" if controller.apply == "optimized-force" else "force"
        self.f_apply = self.row_slices[CYCLE_ROW.index(applied)]
        self.eval_even, self.eval_odd = self._buffers()
        self.control = self._cycle()

    def _buffers(self):
        """Two buffers of the same Function: the even steps read the carry (warm start w,
        controller state) and p of one set and write the next carry and x(2) (into p[:nx]) into
        the other; the odd steps the other way round. Between cycles nothing of the carry is
        copied, only the q^N window's slide into the other p and the measurements."""
        bf, nx = self.fn, self.nx
        ins_even, outs_even = list(bf.args), list(bf._flat)
        outs_even[2] = self.p_odd[:nx]
        ins_odd, outs_odd = list(bf.args), list(bf._flat)
        ins_odd[0], ins_odd[1], ins_odd[2] = self.o_wnext, self.p_odd, self.o_state
        outs_odd[0], outs_odd[2], outs_odd[3] = self.a_w, self.a_p[:nx], self.a_state
        if self.inside:  # the slid window (points 1…HL−1) lands in the other side's p
            n_slid = bf._flat[6].size
            outs_even[6], outs_odd[6] = self.p_odd[nx:nx + n_slid], self.a_p[nx:nx + n_slid]
        evals, self._buffer_objects = [], []  # a buffer holds pointers into its arrays: kept with them
        for ins, outs in ((ins_even, outs_even), (ins_odd, outs_odd)):
            buf, ev = bf.fn.buffer()
            for i, a in enumerate(ins):
                buf.set_arg(i, memoryview(a))
            for i, o in enumerate(outs):
                buf.set_res(i, memoryview(o))
            self._buffer_objects.append((buf, ins, outs))
            evals.append(ev)
        return evals

    def bind(self, names, views, block, span) -> None:
        self.bound = tuple(names) == CYCLE_ROW + SOLVE and span.start == 0

    def control(self, k: int, line):
        """Step k's cycle: one call of the compiled Function (``start`` replaces this method by
        :meth:`_cycle`'s closure, which holds every buffer as a local: the per-cycle Python
        work is a few slice copies)."""
        raise RuntimeError("CompiledStepper: start() first")

    def _cycle(self):
        plant, nq, nx, ref, t_new, a_meas = self.plant, self.nq, self.nx, self.ref, self.t_new, self.a_meas
        sides = ((self.eval_even, self.a_p, self.window, self.window_odd),  # (eval, p, its window, the other's)
                 (self.eval_odd, self.p_odd, self.window_odd, self.window))
        o_row, o_norm2 = self.o_row, self.o_norm2
        limit = self.divergence_limit
        fast = fast_bound(limit) if limit is not None else -1.0  # -1: never WITHIN, the driver tests
        hypothetical, n, f_apply = self.hypothetical, self.n_row, self.f_apply
        slices, perf, width = self.row_slices, time.perf_counter, self.n_row + len(SOLVE)
        inside, a_t = self.inside, self.a_t

        def control(k: int, line):
            fn_eval, p, window, before = sides[k & 1]
            if inside:  # the compiled call computes the new q^N point and slides the window
                a_t[0] = t_new[k]
            if k > 0:  # the previous cycle wrote the carry (controls, state) and x(2) into this side
                if not hypothetical:
                    p[:nx] = plant.x
                if not inside:
                    window[:-1] = before[1:]  # slide: one new q^N point per cycle
                    window[-1] = ref(t_new[k])
                a_meas[2 * nq:3 * nq] = plant.qdd_real
                if k == 1:
                    a_meas[3 * nq] = 1.0  # started: a previous q̈^Real exists
            a_meas[:nx] = plant.x
            tic = perf()
            fn_eval()
            seconds = perf() - tic
            if line is not None and self.bound:  # the row (solve signals included) in place, then the time
                line[:width] = o_row
                line[n] = seconds
                # u: a view of row k of the log, which nothing overwrites; Σ row² (the time's too)
                # within the bound: every value finite and within the limit, the driver's test done
                return line[f_apply], (WITHIN if o_norm2[0] + seconds * seconds <= fast else None)
            row = {name: (o_row[sl].copy() if isinstance(sl, slice) else float(o_row[sl]))
                   for name, sl in zip(CYCLE_ROW, slices)}
            row.update(zip(SOLVE, [seconds, *o_row[n + 1:width].tolist()]))
            return o_row[f_apply].copy(), row
        return control

    def finish(self, signals: dict) -> dict:
        controller = self.controller
        rhc = controller.rhc
        done = len(next(iter(signals.values()))) if signals else 0
        rhc.failed_solves = int(np.sum(signals.get("solve_failed", np.zeros(0))))
        converged = signals.get("solve_converged", np.zeros(0))
        rhc.not_converged = int(done - rhc.failed_solves - np.sum(converged))
        applied = "force_optimized" if controller.apply == "optimized-force" else "force"
        if applied in signals:
            signals["force_command"] = signals[applied].copy()
        drop = []
        if controller.smoother is None:
            drop += ["q_smoothed", "qd_smoothed", "qdd_smoothed"]
        if controller.apply == "optimized-force":  # no tracker: its placeholders are not signals
            drop += ["force", "qdd_desired", "qdd_deformed", "error", "error_integral", "adaptation"]
        for name in drop:
            signals.pop(name, None)
        return signals

    def info(self) -> dict:
        ci = self.cycle.info if self.cycle is not None else None
        return {"compile": None if ci is None else {"mode": ci.mode, "key": ci.key, "compile_time": ci.compile_time},
                "reference_inside": bool(self.cycle is not None and self.cycle.reference_inside)}
