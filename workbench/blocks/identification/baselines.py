"""Maintained-library baselines on the same identification problem (scipy, pyswarms: the yardsticks of the thesis' PSO (5.2)).

The cost is the same :class:`~.cost.IdentificationCost` object (one CasADi call per swarm):

* :func:`pyswarms_gbest` — pyswarms' ``GlobalBestPSO`` (inertia PSO, Kennedy–Eberhart with
  inertia weight). Reading: Clerc's constriction-equivalent coefficients w = 0.7298,
  c1 = c2 = 1.49618 (pyswarms has no defaults); bounds as for the thesis PSO; seeded through
  NumPy's global generator (what pyswarms draws from), restored afterwards. pyswarms' Reporter
  would reconfigure the root logger and write ``report.log`` into the working directory at
  import and construction; that set-up is suppressed (see ``_quiet_pyswarms``).
* :func:`differential_evolution` — ``scipy.optimize.differential_evolution`` with
  ``vectorized=True`` (the whole population in one call), ``polish=False`` (the L1 cost is not
  smooth), seeded.
* :func:`least_squares` — ``scipy.optimize.least_squares`` on the stacked residual
  r(θ) = vec(q̈^pred − q̈^obs) with the *exact* CasADi Jacobian, trust-region reflective within
  the bounds, from the approximate model. Note: this minimises Σ r² (a regression; the model
  is a regression in parameter ratios), not the thesis' Σ|r|; on noise-free data both vanish
  at the truth. ``loss="soft_l1"`` is selectable for an L1-like fit.

Each returns a :class:`~.pso.PSOResult` (same fields: x, cost = Σ|r| at x, evaluations, time).
"""
from __future__ import annotations

import contextlib
import time
from typing import Sequence

import numpy as np

from workbench.blocks.identification.cost import IdentificationCost, IdentificationData
from workbench.blocks.identification.pso import PSOResult
from workbench.metrics.identification import relative_errors

__all__ = ["pyswarms_gbest", "differential_evolution", "least_squares", "run_baselines"]


@contextlib.contextmanager
def _numpy_seed(seed: int | None):
    state = np.random.get_state()
    if seed is not None:
        np.random.seed(seed)
    try:
        yield
    finally:
        np.random.set_state(state)


@contextlib.contextmanager
def _quiet_pyswarms():
    """pyswarms' Reporter calls ``logging.config.dictConfig`` (root logger + ``report.log`` in
    the working directory) at import and on every optimiser; make that a no-op meanwhile."""
    import logging.config
    original = logging.config.dictConfig
    logging.config.dictConfig = lambda config: None
    try:
        yield
    finally:
        logging.config.dictConfig = original


def pyswarms_gbest(cost: IdentificationCost, data: IdentificationData, lower: Sequence[float],
                   upper: Sequence[float], *, n_particles: int = 32, iterations: int = 300, seed: int | None = 0,
                   w: float = 0.7298, c1: float = 1.49618, c2: float = 1.49618) -> PSOResult:
    """pyswarms ``GlobalBestPSO`` on C(θ); costs evaluated for the whole swarm per call."""
    with _quiet_pyswarms():
        from pyswarms.single import GlobalBestPSO

    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    f = cost.swarm_callable(data)
    hist: list[float] = []
    n_eval = 0

    def objective(X: np.ndarray) -> np.ndarray:
        nonlocal n_eval
        c = f(X)
        n_eval += X.shape[0]
        c = np.where(np.isfinite(c), c, np.inf)
        hist.append(min(hist[-1], float(c.min())) if hist else float(c.min()))
        return c

    t0 = time.perf_counter()
    with _numpy_seed(seed), _quiet_pyswarms():
        opt = GlobalBestPSO(n_particles=n_particles, dimensions=cost.n, options={"c1": c1, "c2": c2, "w": w},
                            bounds=(lo, hi))
        best_cost, best_pos = opt.optimize(objective, iters=int(iterations), verbose=False)
    return PSOResult(x=np.asarray(best_pos, float), cost=float(best_cost), iterations=int(iterations),
                     n_evaluations=n_eval, history_cost=np.array(hist), history_x=np.zeros((0, cost.n)),
                     wall_time=time.perf_counter() - t0, method="pyswarms-GlobalBestPSO",
                     extra={"w": w, "c1": c1, "c2": c2, "n_particles": n_particles, "seed": seed})


def differential_evolution(cost: IdentificationCost, data: IdentificationData, lower: Sequence[float],
                           upper: Sequence[float], *, iterations: int = 300, popsize: int = 15,
                           seed: int | None = 0, tol: float = 1e-10) -> PSOResult:
    """scipy ``differential_evolution`` (vectorised population, no polishing) on C(θ)."""
    from scipy import optimize

    f = cost.swarm_callable(data)
    n_eval = 0

    def objective(X: np.ndarray) -> np.ndarray:  # X: n × S (scipy's vectorized layout)
        nonlocal n_eval
        X2 = np.atleast_2d(X.T) if X.ndim == 2 else X[None, :]
        n_eval += X2.shape[0]
        c = f(X2)
        return np.where(np.isfinite(c), c, np.inf) if X.ndim == 2 else float(c[0])

    t0 = time.perf_counter()
    res = optimize.differential_evolution(objective, list(zip(lower, upper)), maxiter=int(iterations),
                                          popsize=popsize, seed=seed, tol=tol, polish=False, vectorized=True,
                                          updating="deferred")
    return PSOResult(x=np.asarray(res.x, float), cost=float(res.fun), iterations=int(res.nit), n_evaluations=n_eval,
                     history_cost=np.array([res.fun]), history_x=np.asarray(res.x, float)[None, :],
                     wall_time=time.perf_counter() - t0, method="scipy-differential_evolution",
                     extra={"popsize": popsize, "seed": seed, "message": str(res.message)})


def least_squares(cost: IdentificationCost, data: IdentificationData, lower: Sequence[float],
                  upper: Sequence[float], x0: Sequence[float], *, loss: str = "linear",
                  max_nfev: int = 200) -> PSOResult:
    """scipy ``least_squares`` on r(θ) with the exact CasADi Jacobian ∂r/∂θ, from ``x0``."""
    from scipy import optimize

    if loss not in ("linear", "soft_l1", "huber", "cauchy", "arctan"):
        raise ValueError(f"loss: expected a scipy least_squares loss, got {loss!r}")
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    x0 = np.clip(cost.check_theta(x0), lo, hi)
    cache: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}

    def both(th):
        key = np.asarray(th, float).tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = cost.residuals(th, data)
        return cache[key]

    t0 = time.perf_counter()
    res = optimize.least_squares(lambda th: both(th)[0], x0, jac=lambda th: both(th)[1], bounds=(lo, hi),
                                 method="trf", loss=loss, x_scale="jac", max_nfev=max_nfev,
                                 xtol=1e-14, ftol=1e-14, gtol=1e-14)
    return PSOResult(x=np.asarray(res.x, float), cost=cost(res.x, data), iterations=int(res.nfev),
                     n_evaluations=int(res.nfev), history_cost=np.array([cost(x0, data), cost(res.x, data)]),
                     history_x=np.array([x0, res.x]), wall_time=time.perf_counter() - t0,
                     method=f"scipy-least_squares({loss}, exact Jacobian)",
                     extra={"status": int(res.status), "message": str(res.message), "njev": int(res.njev or 0)})


def run_baselines(cost: IdentificationCost, data: IdentificationData, lower, upper, x0, *, seed: int = 0,
                  iterations: int = 300, n_particles: int = 32, truth: Sequence[float] | None = None) -> dict:
    """All three baselines; returns {method: {"identified", "cost", "relative_errors"?, "wall_time", ...}}."""
    out = {}
    runs = {"pyswarms": lambda: pyswarms_gbest(cost, data, lower, upper, n_particles=n_particles,
                                                iterations=iterations, seed=seed),
            "differential_evolution": lambda: differential_evolution(cost, data, lower, upper,
                                                                     iterations=iterations, seed=seed),
            "least_squares": lambda: least_squares(cost, data, lower, upper, x0)}
    for name, run in runs.items():
        res = run()
        entry = {"method": res.method, "identified": dict(zip(cost.names, res.x.tolist())), "cost": res.cost,
                 "n_evaluations": res.n_evaluations, "wall_time": res.wall_time}
        if truth is not None:
            entry["relative_errors"] = relative_errors(cost.names, res.x, truth)
        out[name] = entry
    return out
