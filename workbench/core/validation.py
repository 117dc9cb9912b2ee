"""Input checks at the API boundary, written once: a clear ValueError naming the field."""
from __future__ import annotations

import math

import numpy as np

__all__ = ["finite_vector", "call_user", "ParameterSymbols", "tolerance"]


def finite_vector(name: str, value, size: int | None = None, noun: str = "values") -> np.ndarray:
    """``value`` as a finite float vector of ``size`` entries, or ValueError naming ``name``
    (e.g. "x0: expected 4 values (q1, q2, dq1, dq2), got 3")."""
    arr = np.asarray(value, dtype=float).reshape(-1)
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


def call_user(name: str, fn, *args):
    """``fn(*args)`` for a function the user supplied as ``name`` (a model's inverse dynamics,
    a cost, a constraint): not callable, or raising while it builds its expression, is a
    ValueError naming ``name`` — never a traceback from deep inside CasADi."""
    if not callable(fn):
        raise ValueError(f"{name}: expected a function, got {type(fn).__name__}")
    try:
        return fn(*args)
    except ValueError:
        raise
    except KeyError as exc:
        raise ValueError(f"{name}: {exc.args[0] if exc.args else exc}") from None
    except Exception as exc:
        raise ValueError(f"{name}: raised {type(exc).__name__} while building its expression: {exc}") from None


def tolerance(value, name: str = "feasibility_tol") -> float:
    """A finite tolerance > 0, or ValueError naming ``name``."""
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: must be a finite number > 0, got {value!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name}: must be a finite number > 0, got {value!r}")
    return value
