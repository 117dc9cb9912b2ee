"""A horizon problem's numbers and model checked before any NLP is built: bounds are pairs of
numbers with an admissible value, nominal magnitudes are positive, and the model and the user's
terms are finite at the problem's initial state (a mass matrix that is numerically invertible,
finite dynamics, input matrix, costs and constraints) — a ValueError naming the argument, the
model and the point otherwise."""
from __future__ import annotations

import casadi as ca
import numpy as np

__all__ = ["bounds_pair", "nominal_scale", "check_at_start"]

#: the largest condition number of H(q) = ∂Q/∂q̈ taken as invertible
MASS_MATRIX_MAX_CONDITION = 1e12


def bounds_pair(bounds, what: str, size: int) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) as two float vectors of ``size`` entries (None: ±inf): each side a number or
    ``size`` numbers, lower <= upper, no NaN, an admissible value on every entry."""
    if bounds is None:
        return np.full(size, -np.inf), np.full(size, np.inf)
    if isinstance(bounds, (str, bytes, dict)) or not isinstance(bounds, (list, tuple)) or len(bounds) != 2:
        raise ValueError(f"{what}: expected (lower, upper), each a number or {size} numbers (±inf for none), got "
                         f"{bounds!r}")
    sides = []
    for side, value in zip(("lower", "upper"), bounds):
        if isinstance(value, (ca.SX, ca.MX)):
            raise ValueError(f"{what}: the {side} bound is an expression ({value}); bounds are numbers — a bound "
                             "that depends on the state is a path constraint h ≤ 0")
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"{what}: the {side} bound must be a number or {size} numbers, got {value!r}") from None
        if arr.dtype == bool or isinstance(value, bool):
            raise ValueError(f"{what}: the {side} bound must be a number, got {value!r}")
        arr = np.broadcast_to(arr, (size,)).copy() if arr.ndim == 0 else arr.reshape(-1)
        if arr.shape != (size,):
            raise ValueError(f"{what}: expected a number or {size} values for the {side} bound, got shape {arr.shape}")
        sides.append(arr)
    lo, hi = sides
    if np.any(np.isnan(lo)) or np.any(np.isnan(hi)) or np.any(lo > hi):
        raise ValueError(f"{what}: need lower <= upper and no NaN, got {lo}, {hi}")
    if np.any(lo == np.inf) or np.any(hi == -np.inf):
        raise ValueError(f"{what}: a lower bound of +inf or an upper bound of -inf leaves no admissible value, got "
                         f"{lo}, {hi}; use -inf / +inf for 'no bound' on that side")
    return lo, hi


def nominal_scale(value, size: int, what: str) -> np.ndarray:
    """Nominal magnitudes: a positive finite scalar or ``size`` of them (None: ones)."""
    if value is None:
        return np.ones(size)
    if isinstance(value, (str, bytes, dict, bool)):
        raise ValueError(f"{what}: expected a scalar or {size} nominal magnitudes, got {value!r}")
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"{what}: expected a scalar or {size} nominal magnitudes, got {value!r}") from None
    if arr.size == 1:
        arr = np.full(size, float(arr[0]))
    if arr.size != size:
        raise ValueError(f"{what}: expected a scalar or {size} nominal magnitudes, got {arr.size}")
    if not np.all(np.isfinite(arr) & (arr > 0)):
        raise ValueError(f"{what}: nominal magnitudes must be finite and > 0, got {arr}")
    return arr


def check_at_start(problem, symbols: list, checks: list[tuple[str, ca.SX]]) -> None:
    """The model and the user's terms of ``problem`` (a HorizonProblem) at its initial state (:meth:`start_state`, else
    x = 0) with u = 0, q^N at t = 0 and the default parameters: finite dynamics, a mass matrix that is
    numerically invertible, a finite input matrix; and — where the problem says where it starts
    (an initial state or a reference) — every cost term and constraint in ``checks`` (name,
    expression in ``symbols`` = [x, u, q_ref, p]) finite there."""
    m = problem.model
    located = problem.initial_state is not None or problem.reference is not None
    x0 = problem.start_state() if located else np.zeros(m.nx)
    pm, u0 = problem.default_parameters, np.zeros(m.nu)
    point = f"x = {np.array2string(x0, precision=4)}, u = 0, parameters {problem.variant!r}"
    where = f"model {m.name!r} at the initial state of problem {problem.name!r} ({point})"
    if m.order == 2:
        H = np.asarray(m.mass_matrix(x0[:m.nq], x0[m.nq:], pm), float)
        if not np.all(np.isfinite(H)):
            raise ValueError(f"model: the mass matrix H(q) = ∂Q/∂q̈ is not finite at {where}: {H.tolist()}")
        cond = np.linalg.cond(H) if H.size else 1.0
        if not np.isfinite(cond) or cond > MASS_MATRIX_MAX_CONDITION:
            raise ValueError(f"model: the mass matrix H(q) = ∂Q/∂q̈ is singular (condition number {cond:.3g}) at "
                             f"{where}, so q̈ = H⁻¹(Q − h) does not exist; check the inverse dynamics (every "
                             "coordinate needs an acceleration term)")
        if m.input_matrix is not None:
            B = np.asarray(m.input_matrix(x0[:m.nq], pm), float)
            if not np.all(np.isfinite(B)):
                raise ValueError(f"model: the input matrix B(q) is not finite at {where}: {B.tolist()}")
    xdot = np.asarray(m.xdot(x0, u0, pm), float).ravel()
    if not np.all(np.isfinite(xdot)):
        raise ValueError(f"model: the dynamics ẋ = f(x, u) are not finite at {where}: ẋ = {xdot}")
    if not located:
        return
    ref = problem.reference_window(None, 0.0)[:, 0]
    for name, expr in checks:  # the expressions the user functions built, evaluated at the point
        try:
            arr = np.asarray(ca.Function("check", symbols, [expr])(x0, u0, ref, pm).full(), float).ravel()
        except RuntimeError:  # pragma: no cover - free symbols outside the arguments: refused elsewhere
            continue
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name}: not finite at the initial state of problem {problem.name!r} ({point}, "
                             f"q^N = {np.array2string(ref, precision=4)}): {arr}")
