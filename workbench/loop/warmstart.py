"""The receding horizon's warm start and its failed-solve fallback, written once.

* :func:`shift` — the next horizon starts from this one's controls moved by one step: u(2..M),
  u(M) repeated (§3.3). Works on NumPy arrays and CasADi matrices alike, so the Python blocks
  (:class:`~workbench.loop.rhc.RecedingHorizon`, :class:`~workbench.loop.ik.receding_horizon.RecedingHorizonIK`,
  the comparison harness) and the compiled cycle (:func:`~workbench.loop.compiled.cycle_function`)
  shift the same way.
* :func:`solve_failed` — what a *failed* solve is: it raised, or returned non-finite values. A
  solve that only hit its iteration limit is not failed (its improved iterate is used).
* :func:`fall_back` — the one fallback policy: a failed solve is replaced by its warm start (the
  shifted previous solution), numerically or as a CasADi ``if_else`` inside a compiled Function.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

__all__ = ["shift", "solve_failed", "fall_back"]

_SYMBOLIC = (ca.MX, ca.SX, ca.DM)


def shift(U, nu: int | None = None):
    """Drop the applied control u(1) and repeat the last one u(M).

    U: the controls as an nu × M matrix (NumPy or CasADi), one column per control step; or, with
    ``nu`` given, stacked column by column (vec U, the embedded formulation's decision vector)."""
    if nu is not None:
        nu = int(nu)
        if isinstance(U, _SYMBOLIC):
            return ca.vertcat(U[nu:], U[-nu:])
        U = np.asarray(U)
        return np.concatenate([U[nu:], U[-nu:]])
    if isinstance(U, _SYMBOLIC):
        return ca.horzcat(U[:, 1:], U[:, -1:])
    U = np.asarray(U)
    return np.concatenate([U[:, 1:], U[:, -1:]], axis=1)


def solve_failed(result) -> bool:
    """A :class:`~workbench.core.solvers.base.SolveResult` is failed when it is not finite."""
    return not result.finite or result.status == "non_finite"


def fall_back(ok, solution, warm_start):
    """``solution`` where the solve is ``ok``, else its ``warm_start``; ``ok`` a bool, or a
    CasADi expression (then the choice is an ``if_else`` node of the Function being built)."""
    if isinstance(ok, _SYMBOLIC):
        return ca.if_else(ok, solution, warm_start)
    return solution if ok else warm_start
