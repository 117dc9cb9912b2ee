"""The receding-horizon loop (thesis §3.2–§3.3) and the RHC + adaptive-tracking controller.

:class:`RecedingHorizon` solves one :class:`~workbench.core.problem.HorizonProblem` per cycle with any
formulation × solver of the core (built once; the initial state, the reference window and the
model parameters are NLP parameters), warm-started by shifting its own previous controls
(u(2..M), u(M) repeated, :func:`workbench.loop.warmstart.shift`) through ``nlp.guess_from_controls``.

Modes
-----
``"hypothetical"`` (§3.3, default): the optimization runs on a hypothetical (heavy) model and the
    next horizon starts from that model's own computed state, x(1) ← the optimized x(2); no
    measurement enters the optimization. The real plant is driven along the optimized
    trajectory by the adaptive tracker.
``"classic"``: the next horizon starts from the measured state of the plant.

Failures
--------
A solve that raises or returns non-finite values is *failed* (:func:`~workbench.loop.warmstart.solve_failed`):
it is logged (``failed``, status, message) and replaced by its warm start, the shifted previous
solution (:func:`~workbench.loop.warmstart.fall_back`), and the run continues. A solve that only
hits its iteration limit is *not converged*: its (improved) iterate is used and counted apart.

:class:`RHCTracking` is the controller of Fig. 3.15 for :func:`workbench.loop.simulate.simulate`
(either stepper: the Python blocks, or the cycle compiled whole by :mod:`workbench.loop.compiled`):
RHC → optional third-order smoothing (3.32) → :class:`~workbench.blocks.control.AdaptiveTracker`
(or, with ``apply="optimized-force"``, the optimized force u(1) exerted directly).
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable, Mapping, Sequence

import casadi as ca
import numpy as np

from workbench.core.fastcall import BufferedFunction
from workbench.core.formulations import build_nlp
from workbench.core.problem import HorizonProblem
from workbench.core.solvers import prepared
from workbench.loop.signals import SOLVE, solve_row
from workbench.loop.warmstart import fall_back, shift, solve_failed

__all__ = ["HorizonStep", "RecedingHorizon", "RHCTracking"]


@dataclass
class HorizonStep:
    """One RHC cycle at time t: the optimized state x^O(t) = x(1) of this horizon, its
    acceleration q̈^O(t) = f(x(1), u(1)) on the optimization model, the first force u(1), the
    next initial state x(2), and how the solve went."""

    t: float
    q_opt: np.ndarray
    qd_opt: np.ndarray
    qdd_opt: np.ndarray
    force_opt: np.ndarray
    x_next: np.ndarray
    cost: float
    status: str
    iterations: int
    solve_time: float
    failed: bool
    converged: bool
    message: str = ""


class RecedingHorizon:
    """RHC on ``problem`` with ``formulation`` × ``solver`` (defaults: embedded × gradient-newton).

    parameters: model parameters of the optimization (default: the problem's variant, e.g. heavy);
    reference: q^N(t) (default ``problem.reference``); mode: "hypothetical" | "classic".
    """

    def __init__(self, problem: HorizonProblem, formulation: str = "embedded", solver: str = "gradient-newton",
                 solver_options: Mapping | None = None, formulation_options: Mapping | None = None,
                 mode: str = "hypothetical", parameters=None,
                 reference: Callable[[float], Sequence[float]] | None = None) -> None:
        if not isinstance(problem, HorizonProblem):
            raise ValueError(f"problem: expected a HorizonProblem, got {type(problem).__name__}")
        if mode not in ("hypothetical", "classic"):
            raise ValueError(f"mode: expected 'hypothetical' or 'classic', got {mode!r}")
        if problem.order != 2:
            raise ValueError("problem: the receding-horizon tracker needs a second-order model")
        if problem.has_control_rates:
            raise ValueError("problem: the receding-horizon tracker does not carry the previous control that "
                             "control-rate terms need (compare the problem instead)")
        self.problem, self.mode = problem, mode
        self.reference = reference or problem.reference
        if self.reference is None:
            raise ValueError("reference: the problem has no reference trajectory; pass one")
        self.formulation, self.solver = formulation, solver
        self.solver_options = dict(solver_options or {})
        self.formulation_options = dict(formulation_options or {})
        self.nlp = build_nlp(problem, formulation, **self.formulation_options)
        # options checked here; built by prepare() — simulate calls it before its clock starts —
        # or on the first step (workbench.loop.compiled never calls it, so never builds it)
        self._solver = prepared(self.nlp, solver, lazy=True, **self.solver_options)
        self._solve = self._solver  # what step() calls: tests and benchmarks may wrap it
        model = problem.model
        if parameters is None:
            self.parameters = problem.default_parameters.copy()
        elif isinstance(parameters, (str, Mapping)):
            self.parameters = model.parameter_values(parameters)
        else:
            self.parameters = np.asarray(parameters, float).reshape(-1)
        self._cycle = BufferedFunction(_cycle_function(self.nlp, problem))  # (w, p) -> (x(2), q̈^O)
        self._window_cache: tuple | None = None  # (reference, {time: q^N}) of recent steps
        self._sizes = (model.nq, problem.horizon, problem.dt, model.n_parameters)  # fixed with the NLP
        self.x = None
        self.U = None

    def prepare(self) -> None:
        """Build (and compile) the solver's Functions now, outside any timed loop."""
        self._solver.prepare()

    def reset(self, x0: Sequence[float]) -> None:
        """Start at x0 (the optimized model's state at t0) with no previous solution."""
        self.x = self.problem.model.check_state(x0, "x0").copy()
        self.U = None
        self._window_cache = None
        self.failed_solves = 0
        self.not_converged = 0

    def _shifted(self, p: np.ndarray) -> np.ndarray:
        if self.U is None:  # first step: zero controls, mapped by each formulation (states by roll-out)
            return np.zeros((self.problem.model.nu, self.problem.n_controls))
        return shift(self.U)

    def _pack(self, x1: np.ndarray, t: float) -> np.ndarray:
        """``problem.pack(x1, problem.reference_window(reference, t), parameters)`` without
        re-evaluating q^N at horizon points earlier steps already had. A point is reused only
        where its float time t + ℓΔt equals an earlier one *exactly* (a sliding horizon's times
        mostly do, not always: t_k + ℓΔt and t_{k−1} + (ℓ+1)Δt can differ in the last bit), so
        the vector is bit for bit ``pack``'s and q^N is evaluated ≈ 1.5–2.5 times per cycle
        instead of HL. Anything unusual (non-finite or wrongly sized values) goes through
        ``pack`` itself, which raises its ValueError."""
        prob, ref, pm = self.problem, self.reference, self.parameters
        nq, HL, dt, n_par = self._sizes
        if not isinstance(pm, np.ndarray) or pm.shape != (n_par,):
            return prob.pack(x1, prob.reference_window(ref, t), pm)
        cache = self._window_cache
        if cache is None or cache[0] is not ref:
            cache = self._window_cache = (ref, {})
        points = cache[1]  # exact float time -> q^N there (each a private copy)
        parts = [x1]
        for k in range(HL):
            tk = t + k * dt  # the float times of reference_window
            col = points.get(tk)
            if col is None:
                col = np.array(ref(tk), dtype=float).reshape(-1)
                if col.size != nq:
                    return prob.pack(x1, prob.reference_window(ref, t), pm)
                points[tk] = col
            parts.append(col)
        parts.append(pm)
        p = np.concatenate(parts)  # x(1), q^N column by column (pack's order "F"), p_model
        if not np.isfinite(p).all():
            points.clear()
            return prob.pack(x1, prob.reference_window(ref, t), pm)
        if len(points) > 4 * HL:  # drop the points before t: a later window (t' > t) cannot hit them
            self._window_cache = (ref, {tk: c for tk, c in points.items() if tk >= t})
        return p

    def step(self, t: float, x_measured: Sequence[float] | None = None) -> HorizonStep:
        """Solve the horizon starting at t; in classic mode from ``x_measured``."""
        if self.x is None:
            raise ValueError("reset: call reset(x0) before step()")
        model = self.problem.model
        if self.mode == "classic":
            if x_measured is None:
                raise ValueError("x_measured: the classic mode needs the measured state")
            x1 = model.check_state(x_measured, "x_measured")
        else:
            x1 = self.x
        p = self._pack(x1, t)
        U_guess = self._shifted(p)
        w0 = self.nlp.guess_from_controls(U_guess, p)
        tic = time.perf_counter()
        solution, status, message, iterations, converged = None, "", "", 0, False
        try:
            res = self._solve(w0, p)
            status, message, iterations = res.status, res.message, res.iterations
            if not solve_failed(res):
                converged = bool(res.success)
                solution = (np.asarray(res.u, float), float(res.cost))
        except Exception as exc:  # logged and replaced by the shifted previous solution
            status, message = "exception", f"{type(exc).__name__}: {exc}"
        solve_time = time.perf_counter() - tic
        failed = solution is None
        U, cost = fall_back(not failed, solution, (U_guess, float("nan")))
        if failed:
            self.failed_solves += 1
        elif not converged:
            self.not_converged += 1
        cyc = self._cycle
        cyc.args[0][:] = self.nlp.guess_from_controls(U, p)
        cyc.args[1][:] = p
        cyc._eval()
        x_next, qdd = cyc.outputs[0].copy(), cyc.outputs[1].copy()
        nq = model.nq
        self.U = U
        if self.mode == "hypothetical":
            self.x = x_next
        return HorizonStep(float(t), x1[:nq].copy(), x1[nq:].copy(), qdd, U[:, 0].copy(), x_next, cost, status,
                           iterations, solve_time, failed, converged, message)

    def config(self) -> dict:
        prob = self.problem
        return {"type": "receding_horizon", "problem": prob.name, "horizon": prob.horizon, "dt": prob.dt,
                "mode": self.mode, "formulation": self.formulation, "formulation_options": self.formulation_options,
                "solver": self.solver, "solver_options": self.solver_options,
                "parameters": dict(zip(prob.model.parameter_names, self.parameters.tolist()))}


def _cycle_function(nlp, problem: HorizonProblem) -> ca.Function:
    """(w, p) -> (x(2), q̈^O = f(x(1), u(1))): what a cycle derives from its solution, as one
    Function that *calls* ``nlp.decode`` and ``model.forward_dynamics`` (MX call nodes, so each
    evaluates its own algorithm and the numbers are those of separate calls). u(1) is the first
    column of the decoded controls (the user's units, whatever scaling the formulation uses) and
    x(1), p_model are slices of p (``pack`` lays out x(1), q^N, p_model)."""
    model = problem.model
    nq, nx = model.nq, model.nx
    w = ca.MX.sym("w", nlp.n_w)
    p = ca.MX.sym("p", int(nlp.p.numel()))
    q, qd, U = nlp.decode(w, p)
    pm = p[problem.parameter_slices["model"]]
    qdd = model.forward_dynamics(p[:nq], p[nq:nx], U[:, 0], pm)
    return ca.Function("rhc_cycle_outputs", [w, p], [ca.vertcat(q[:, 1], qd[:, 1]), qdd])


class RHCTracking:
    """Controller: RHC (hypothetical or classic) → optional smoother → adaptive tracker.

    rhc: :class:`RecedingHorizon`; tracker: :class:`~workbench.blocks.control.AdaptiveTracker` (None with
    ``apply="optimized-force"``); smoother: e.g. ``ThirdOrderLowPass(800, dt, nq)`` giving
    (q^Os, q̇^Os, q̈^Os) (None: track (q^O, q̇^O, q̈^O) directly, as for the Furuta pendulum);
    x0: the optimized model's initial state; nominal: q^N(t) for the logs (default: rhc's reference).
    In classic mode x^O(t) = x(1) is the measured state, so the tracker's position/velocity errors
    vanish and it only feeds q̈^O forward; ``apply="optimized-force"`` is the classic RHC.
    """

    def __init__(self, rhc: RecedingHorizon, tracker=None, smoother=None, x0: Sequence[float] | None = None,
                 apply: str = "tracker", nominal: Callable[[float], Sequence[float]] | None = None) -> None:
        if apply not in ("tracker", "optimized-force"):
            raise ValueError(f"apply: expected 'tracker' or 'optimized-force', got {apply!r}")
        if apply == "tracker" and tracker is None:
            raise ValueError("tracker: required when apply='tracker'")
        self.rhc, self.tracker, self.smoother, self.apply = rhc, tracker, smoother, apply
        self.x0 = None if x0 is None else np.asarray(x0, float)
        self.nominal = nominal or rhc.reference

    def prepare(self) -> None:
        """Build the RHC solver now (simulate calls this before its clock starts)."""
        self.rhc.prepare()

    def reset(self) -> None:
        if self.x0 is None:
            raise ValueError("x0: RHCTracking needs the initial state of the optimized model")
        self.rhc.reset(self.x0)
        if self.tracker is not None:
            self.tracker.reset()
        if self.smoother is not None:
            self.smoother.reset()

    def step(self, t: float, measurement) -> tuple[np.ndarray, dict]:
        # the measured state enters the optimization only in classic mode (hypothetical ignores it)
        x_meas = np.concatenate([measurement.q, measurement.qd]) if self.rhc.mode == "classic" else None
        h = self.rhc.step(t, x_meas)
        sig = {"q_nominal": np.asarray(self.nominal(t), float), "q_optimized": h.q_opt, "qd_optimized": h.qd_opt,
               "qdd_optimized": h.qdd_opt, "force_optimized": h.force_opt}
        sig.update(zip(SOLVE, solve_row(h.solve_time, h.failed, h.converged, h.iterations, h.cost)))
        if self.smoother is not None:
            qs, qds, qdds = self.smoother.output
            self.smoother.step(h.q_opt)
            target = (qs, qds, qdds)
            sig.update({"q_smoothed": qs, "qd_smoothed": qds, "qdd_smoothed": qdds})
        else:
            target = (h.q_opt, h.qd_opt, h.qdd_opt)
        if self.apply == "optimized-force":
            return h.force_opt, sig
        out = self.tracker.step(*target, measurement.q, measurement.qd, measurement.qdd)
        sig.update(out.signals())
        return out.force, sig

    def config(self) -> dict:
        return {"type": "rhc_tracking", "apply": self.apply, "rhc": self.rhc.config(),
                "tracker": None if self.tracker is None else self.tracker.config(),
                "smoother": None if self.smoother is None else self.smoother.config(),
                "x0": None if self.x0 is None else self.x0.tolist()}
