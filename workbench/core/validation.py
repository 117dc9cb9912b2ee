"""Input checks at the API boundary, written once: a clear ValueError naming the field."""
from __future__ import annotations

import numpy as np

__all__ = ["finite_vector"]


def finite_vector(name: str, value, size: int | None = None, noun: str = "values") -> np.ndarray:
    """``value`` as a finite float vector of ``size`` entries, or ValueError naming ``name``
    (e.g. "x0: expected 4 values (q1, q2, dq1, dq2), got 3")."""
    arr = np.asarray(value, dtype=float).reshape(-1)
    if size is not None and arr.size != size:
        raise ValueError(f"{name}: expected {size} {noun}, got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: values must be finite, got {arr}")
    return arr
