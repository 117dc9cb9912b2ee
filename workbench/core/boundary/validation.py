"""Input checks at the API boundary, written once: a clear ValueError naming the field.

Every function a user hands in — a model's inverse dynamics or right-hand side, an input matrix,
a cost, a constraint, a reference, a static problem's objective and constraints — is called
through :func:`call_user`, which names the argument and the place in the user's file
(``file:line``) when the function raises (the original exception chained), and checks what comes
back: its type and shape (:class:`Returns`) and, for expressions, their meaning
(:func:`check_expression`): a comparison (``x == 1``, ``qd <= 5``) is 0/1-valued, not the
g(x) = 0 or h(x) ≤ 0 it was meant for, and a NaN or infinite constant poisons every solve.
"""
from __future__ import annotations

import math
import os
import traceback
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import casadi as ca
import numpy as np

__all__ = ["finite_vector", "call_user", "ParameterSymbols", "Returns", "check_expression", "user_location",
           "COMPARISONS", "COST", "tolerance", "check_names"]

_PACKAGE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))  # .../workbench
_LIBRARIES = tuple({os.path.dirname(os.path.abspath(m.__file__)) for m in (ca, np)} | {os.path.dirname(os.__file__)})
#: CasADi operations whose value is 0 or 1 (a comparison or a logical operation)
COMPARISONS = {ca.OP_EQ: "==", ca.OP_NE: "!=", ca.OP_LE: "<=", ca.OP_LT: "<", ca.OP_NOT: "not", ca.OP_AND: "and",
               ca.OP_OR: "or"}


def finite_vector(name: str, value, size: int | None = None, noun: str = "values") -> np.ndarray:
    """``value`` as a finite float vector of ``size`` entries, or ValueError naming ``name``
    (e.g. "x0: expected 4 values (q1, q2, dq1, dq2), got 3")."""
    if value is None or isinstance(value, (str, bytes, dict)):
        raise ValueError(f"{name}: expected {size if size is not None else 'a list of'} {noun}, got {value!r}")
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected numbers, got {_shown(value)}") from None
    if size is not None and arr.size != size:
        raise ValueError(f"{name}: expected {size} {noun}, got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: values must be finite, got {arr}")
    return arr


class ParameterSymbols(dict):
    """The model's parameter symbols by name, as handed to a user's model functions; an unknown
    name says which names exist."""

    def __missing__(self, key):
        raise KeyError(f"{key!r} is not a parameter of the model; its parameters: {', '.join(self)}")


def _shown(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 70 else text[:67] + "…"


def user_location(exc: BaseException | None = None, fn: Callable | None = None) -> str:
    """``file:line`` of the user's code: the innermost frame of ``exc``'s traceback outside the
    workbench, CasADi, numpy and the standard library, else where ``fn`` is defined ("" if
    neither is known)."""
    if exc is not None and exc.__traceback__ is not None:
        for frame in reversed(traceback.extract_tb(exc.__traceback__)):
            path = os.path.abspath(frame.filename)
            if not path.startswith(_PACKAGE + os.sep) and not path.startswith(_LIBRARIES) and "<frozen" not in path:
                return f"{frame.filename}:{frame.lineno}"
    code = getattr(getattr(fn, "__func__", fn), "__code__", None)
    if code is not None:
        return f"{code.co_filename}:{code.co_firstlineno}"
    return ""


@dataclass(frozen=True)
class Returns:
    """What a user function must return.

    kind: "scalar" (one expression or number), "column" (``size`` expressions or numbers —
    an expression column, a flat list; None: any number), "matrix" (``shape``: an expression
    or numbers, a list of rows) or "numbers" (``size`` finite numbers, no expression: a
    reference value). meaning: how an expression is read — "cost" (a number to minimise),
    "equality" (g = 0), "inequality" (h ≤ 0) or "value" (used as it is) — for the comparison
    check; what: a short noun for messages ("the generalized forces").
    """

    kind: str
    size: int | None = None
    shape: tuple[int, int] | None = None
    meaning: str = "value"
    what: str = ""


#: what a cost term returns: one expression, read as a number to minimise
COST = Returns("scalar", meaning="cost", what="a scalar cost expression")


def call_user(name: str, fn, *args, returns: Returns | None = None):
    """``fn(*args)`` for a function the user supplied as ``name``: not callable, or raising (or
    calling sys.exit) while it runs, is a ValueError naming ``name`` and the user's ``file:line``
    (the original exception chained as its cause) — never a traceback from deep inside CasADi.
    With ``returns`` the result is checked and normalised (see :class:`Returns`): an SX/MX
    column or matrix, or a float vector for "numbers"."""
    if not callable(fn):
        raise ValueError(f"{name}: expected a function, got {type(fn).__name__}")
    try:
        out = fn(*args)
    except KeyboardInterrupt:
        raise
    except ValueError as exc:
        if str(exc).startswith(f"{name}:"):
            raise
        raise ValueError(f"{name}: {exc}{_at(exc, fn)}") from exc
    except KeyError as exc:
        raise ValueError(f"{name}: {exc.args[0] if exc.args else exc}{_at(exc, fn)}") from exc
    except SystemExit as exc:
        raise ValueError(f"{name}: called sys.exit({exc.code!r}){_at(exc, fn)}; a user function returns a value, it "
                         "does not end the program") from exc
    except Exception as exc:
        raise ValueError(f"{name}: raised {type(exc).__name__}: {exc}{_at(exc, fn)}") from exc
    if returns is None:
        return out
    return _checked(name, out, returns, fn)


def _at(exc: BaseException, fn: Callable) -> str:
    where = user_location(exc, fn)
    return f" (at {where})" if where else ""


def _defined(fn: Callable) -> str:
    where = user_location(None, fn)
    return f" (the function at {where})" if where else ""


_SYMBOLIC = (ca.SX, ca.MX, ca.DM)


def _as_expression(name: str, out: Any, spec: Returns, fn: Callable) -> Any:
    """``out`` as one SX/MX/DM (a list of entries stacked as a column, a list of rows as a matrix)."""
    noun = spec.what or {"scalar": "a scalar expression", "column": "expressions", "matrix": "a matrix"}[spec.kind]
    if out is None:
        raise ValueError(f"{name}: returned None{_defined(fn)}; it must return {noun} (a missing return?)")
    if isinstance(out, (bool, np.bool_)):
        raise ValueError(f"{name}: returned {out!r}{_defined(fn)}: a comparison of numbers, not {noun} — write the "
                         "expression whose value is the cost or the constraint (e.g. x - 1, not x == 1)")
    if isinstance(out, (str, bytes, dict, set)) or (not isinstance(out, (list, tuple, int, float, np.ndarray,
                                                                         np.number) + _SYMBOLIC)):
        raise ValueError(f"{name}: returned a {type(out).__name__} ({_shown(out)}){_defined(fn)}; it must return "
                         f"{noun}")
    if isinstance(out, _SYMBOLIC):
        return out
    if isinstance(out, (list, tuple)):
        items = list(out)
        if spec.kind == "matrix" and items and all(isinstance(r, (list, tuple)) for r in items):
            rows = [[_entry(name, v, fn, noun) for v in r] for r in items]
            if len({len(r) for r in rows}) != 1:
                raise ValueError(f"{name}: the rows have different lengths {[len(r) for r in rows]}{_defined(fn)}")
            return ca.vertcat(*[ca.horzcat(*r) for r in rows])
        flat = [_entry(name, v, fn, noun) for v in items]
        return ca.vertcat(*flat) if flat else ca.SX(0, 1)
    try:
        return ca.DM(np.asarray(out, dtype=float))
    except (TypeError, ValueError):
        raise ValueError(f"{name}: returned {_shown(out)}{_defined(fn)}; it must return {noun}") from None


def _entry(name: str, v: Any, fn: Callable, noun: str) -> Any:
    if isinstance(v, _SYMBOLIC):
        if v.numel() != 1:
            raise ValueError(f"{name}: a list entry has shape {v.shape[0]}×{v.shape[1]}{_defined(fn)}; give one "
                             f"expression per entry (or the column itself)")
        return v
    if isinstance(v, (bool, np.bool_)):
        raise ValueError(f"{name}: an entry is {v!r}{_defined(fn)}: a comparison of numbers, not an expression")
    if isinstance(v, (int, float, np.number)) and not isinstance(v, bool):
        return ca.DM(float(v))
    what = "a nested list" if isinstance(v, (list, tuple)) else f"a {type(v).__name__} ({_shown(v)})"
    raise ValueError(f"{name}: an entry of the returned list is {what}{_defined(fn)}; it must return {noun}, one per "
                     "entry (a flat list or a column)")


def _checked(name: str, out: Any, spec: Returns, fn: Callable) -> Any:
    if spec.kind == "numbers":
        if out is None or isinstance(out, (str, bytes, dict, set, bool)) or isinstance(out, (ca.SX, ca.MX)):
            raise ValueError(f"{name}: returned {_shown(out)}{_defined(fn)}; it must return "
                             f"{spec.size if spec.size is not None else 'a list of'} numbers"
                             + (f" ({spec.what})" if spec.what else ""))
        try:
            arr = np.asarray(out.full() if isinstance(out, ca.DM) else out, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise ValueError(f"{name}: returned {_shown(out)}{_defined(fn)}; it must return numbers") from None
        if spec.size is not None and arr.size != spec.size:
            raise ValueError(f"{name}: returned {arr.size} values{_defined(fn)}, expected {spec.size}"
                             + (f" ({spec.what})" if spec.what else ""))
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name}: returned non-finite values {arr}{_defined(fn)}; values must be finite")
        return arr
    expr = _as_expression(name, out, spec, fn)
    if spec.kind == "scalar" and expr.numel() != 1:
        raise ValueError(f"{name}: must return a scalar, got shape {expr.shape[0]}×{expr.shape[1]}{_defined(fn)}")
    if spec.kind == "column":
        if expr.shape[1] != 1 and expr.shape[0] != 1 and expr.numel():
            raise ValueError(f"{name}: must return a column of expressions, got a {expr.shape[0]}×{expr.shape[1]} "
                             f"matrix{_defined(fn)}")
        expr = ca.vec(expr)
        if spec.size is not None and expr.numel() != spec.size:
            raise ValueError(f"{name}: expected {spec.size} {spec.what or 'expressions'}, got {expr.numel()}"
                             f"{_defined(fn)}")
    if spec.kind == "matrix" and spec.shape is not None and tuple(expr.shape) != tuple(spec.shape):
        raise ValueError(f"{name}: expected shape {spec.shape[0]}×{spec.shape[1]} ({spec.what or 'rows × columns'}), "
                         f"got {expr.shape[0]}×{expr.shape[1]}{_defined(fn)}")
    check_expression(name, expr, spec.meaning, fn)
    return expr


_HOW = {
    "equality": "an equality constraint is an expression g with g = 0: write {a} - {b} for {a} = {b}",
    "inequality": "a path constraint is an expression h with h ≤ 0: write {a} - {b} for {a} ≤ {b}",
    "cost": "a cost is a number to minimise, not a test",
    "value": "give the expression itself",
}


def check_expression(name: str, expr: Any, meaning: str = "value", fn: Callable | None = None) -> None:
    """Refuse an expression that cannot mean what ``meaning`` says: an entry whose value is 0 or
    1 (a comparison ``==, !=, <=, <, >=, >`` or a logical operation at its top — CasADi builds
    ``x == 1`` as the number (x == 1), so "= 0" would mean x ≠ 1), and NaN or infinite constants
    anywhere in it."""
    where = _defined(fn) if fn is not None else ""
    if isinstance(expr, ca.DM):
        values = np.asarray(expr.full(), float).ravel()
        if not np.all(np.isfinite(values)):
            raise ValueError(f"{name}: contains non-finite values {values}{where}")
        return
    if not isinstance(expr, (ca.SX, ca.MX)):
        return
    entries = [expr[i] for i in range(expr.numel())] if isinstance(expr, ca.SX) else (
        [expr] if expr.numel() == 1 else [expr[i] for i in range(min(expr.numel(), 64))])
    for i, e in enumerate(entries):
        op = _top_op(e)
        if op in COMPARISONS:
            label = f"entry {i}" if len(entries) > 1 else "the expression"
            a, b = (str(e.dep(0)), str(e.dep(1))) if e.n_dep() == 2 else (str(e), "0")
            if op == ca.OP_EQ and meaning == "inequality":
                how = f"a path constraint is h ≤ 0; an equality {a} = {b} is two of them, {a} - {b} and {b} - {a}"
            elif op in (ca.OP_LE, ca.OP_LT) and meaning == "equality":
                how = (f"these constraints are equalities g = 0 (write {a} - {b} for {a} = {b}); an inequality "
                       f"{a} ≤ {b} belongs in a HorizonProblem's path_constraints as {a} - {b}")
            else:
                how = _HOW.get(meaning, _HOW["value"]).format(a=a, b=b)
            raise ValueError(f"{name}: {label} is the comparison {e} (its value is 0 or 1, so it cannot mean what "
                             f"was intended){where}; {how}")
    if isinstance(expr, ca.SX):
        bad = _non_finite_constants(expr)
        if bad:
            raise ValueError(f"{name}: contains the constant {bad[0]}{where}; NaN and infinite numbers have no place in "
                             "an expression (a bound of ±inf is given as a bound, not inside an expression)")


def _top_op(e: Any) -> int | None:
    try:
        if e.is_symbolic() or e.is_constant():
            return None
        return int(e.op())
    except (RuntimeError, AttributeError):  # pragma: no cover - an expression kind without ops
        return None


def _non_finite_constants(expr: ca.SX) -> list[float]:
    if expr.is_constant():
        values = np.asarray(ca.DM(expr).full(), float).ravel()
        return [v for v in values if not math.isfinite(v)]
    try:
        f = ca.Function("check", [ca.vertcat(*ca.symvar(expr))] if ca.symvar(expr) else [], [expr])
    except RuntimeError:  # pragma: no cover - free symbols of another kind
        return []
    return [c for k in range(f.n_instructions()) if f.instruction_id(k) == ca.OP_CONST
            for c in [f.instruction_constant(k)] if not math.isfinite(c)]


def tolerance(value, name: str = "feasibility_tol") -> float:
    """A finite number > 0 (not a bool, not a string), or ValueError naming ``name``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name}: must be a finite number > 0, got {value!r}")
    return float(value)


def check_names(kind: str, names: Sequence[str]) -> tuple[str, ...]:
    """A non-empty list of unique, non-empty names as a tuple, or ValueError naming ``kind``."""
    if isinstance(names, str):
        raise ValueError(f"{kind}: expected a list of names, got the string {names!r} (write [{names!r}] for one name)")
    if names is None or not isinstance(names, (list, tuple)):
        raise ValueError(f"{kind}: expected a list of names, got {names!r}")
    if not all(isinstance(n, str) and n.strip() for n in names):
        raise ValueError(f"{kind}: every name must be a non-empty string, got {list(names)!r}")
    names = tuple(names)
    if not names:
        raise ValueError(f"{kind}: at least one name is required")
    if len(set(names)) != len(names):
        raise ValueError(f"{kind}: names must be unique, got {names}")
    return names
