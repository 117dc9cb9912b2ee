"""Affine moving-window cascade, thesis §4.2 (used by FPI-1 in §4.4/§4.5.1 I).

Level 0 keeps the last L + 1 observed values {q_o(t − L + m)}, m = 0…L, fits the straight line
a₀·m + b₀ by least squares and takes its value at the window end, q_s = a₀·L + b₀.
Level 1 differentiates the *smoothed* signal backwards, q̇_o(t) = (q_s(t) − q_s(t − 1))/δt,
keeps the last L + 1 such values and fits a₁·m + b₁ in the same way, q̇_s = a₁·L + b₁.
Level 2 repeats this once more for q̈_s. One level per derivative; ``levels`` = 3 gives q, q̇, q̈.

Readings
--------
* Window size: §4.2 writes the buffer as m = 0, 1, …, L, i.e. L + 1 samples; that is the
  default (``samples="L+1"``). ``samples="L"`` uses L samples (m = 0…L − 1, estimate at L − 1).
* Start-up: the thesis does not say how the windows start. The default ``prefill=True``
  fills level 0 with the first measurement and the derivative levels with zeros, which is
  exact for a system at rest; ``prefill=False`` fits only the samples received so far.

Because the line is fitted to a window and evaluated at its end, the estimate is exact on a
straight line (no lag on a ramp) and biased on a curved signal: for q = ½·q̈·t² the level-0
bias is −q̈·δt²·(n − 1)(n − 2)/12 with n samples (n = 31: −7.3e-5·q̈ [m] at δt = 1e-3 s).
Each further level differentiates and fits again, so noise is attenuated level by level
while the biases add up.
"""
from __future__ import annotations

import numpy as np

__all__ = ["line_end_weights", "AffineWindowCascade"]


def line_end_weights(n: int) -> np.ndarray:
    """Weights w (length n) with Σ w_m y_m = the least-squares line a·m + b through
    y_0…y_{n−1} evaluated at the window end m = n − 1 (n = 1: the sample itself)."""
    if n < 1:
        raise ValueError(f"n: window must hold at least one sample, got {n}")
    if n == 1:
        return np.ones(1)
    m = np.arange(n, dtype=float)
    m_bar = m.mean()
    s_mm = np.sum((m - m_bar) ** 2)
    return 1.0 / n + (n - 1 - m_bar) * (m - m_bar) / s_mm


class AffineWindowCascade:
    """Cascade of affine moving windows, §4.2: estimates q_s, q̇_s, q̈_s at the window end.

    Parameters: window L ≥ 1 (thesis FPI-1: L = 30); dt = δt [s]; n channels (coordinates); levels
    (1–3: q, q̇, q̈); samples ``"L+1"`` (the thesis' m = 0…L) or ``"L"``; prefill (see module doc).
    ``step(q_measured)`` feeds one sample and returns (q_s, q̇_s, q̈_s) (NaN for levels not kept).
    """

    gives_acceleration = True

    def __init__(self, window: int = 30, dt: float = 1e-3, n: int = 1, levels: int = 3,
                 samples: str = "L+1", prefill: bool = True) -> None:
        if int(window) != window or window < 1:
            raise ValueError(f"window: L must be a positive integer, got {window!r}")
        if not dt > 0:
            raise ValueError(f"dt: must be > 0, got {dt!r}")
        if levels not in (1, 2, 3):
            raise ValueError(f"levels: expected 1, 2 or 3 (q, q̇, q̈), got {levels!r}")
        if samples not in ("L+1", "L"):
            raise ValueError(f"samples: expected 'L+1' (thesis m = 0…L) or 'L', got {samples!r}")
        self.window = int(window)
        self.dt = float(dt)
        if int(n) < 1:
            raise ValueError(f"n: must be >= 1 channel, got {n}")
        self.nq = int(n)
        self.levels = int(levels)
        self.samples = samples
        self.prefill = bool(prefill)
        self.n = self.window + 1 if samples == "L+1" else self.window
        self.gives_acceleration = self.levels >= 3
        self._weights = {k: line_end_weights(k) for k in range(1, self.n + 1)}
        self.reset()

    def reset(self, q0: np.ndarray | float | None = None) -> None:
        """Empty the windows; with ``prefill`` and a q0 they start full (system at rest at q0)."""
        self._buffers = [np.zeros((self.n, self.nq)) for _ in range(self.levels)]
        self._count = [0] * self.levels
        self._last = [None] * self.levels  # last smoothed value per level (for the backward difference)
        self._started = False
        if q0 is not None:
            self._start(np.asarray(q0, dtype=float).reshape(self.nq))

    def _start(self, q0: np.ndarray) -> None:
        self._started = True
        if not self.prefill:
            return
        for level in range(self.levels):
            value = q0 if level == 0 else np.zeros(self.nq)
            self._buffers[level][:] = value
            self._count[level] = self.n
            self._last[level] = value.copy()

    def _push(self, level: int, value: np.ndarray) -> np.ndarray:
        buf = self._buffers[level]
        buf[:-1] = buf[1:]
        buf[-1] = value
        self._count[level] = min(self._count[level] + 1, self.n)
        k = self._count[level]
        smoothed = self._weights[k] @ buf[self.n - k:]
        return smoothed

    def config(self) -> dict:
        return {"type": "affine-window", "window": self.window, "dt": self.dt, "n": self.nq,
                "levels": self.levels, "samples": self.samples, "prefill": self.prefill}

    def step(self, q_measured: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Feed q_o(t); return (q_s, q̇_s, q̈_s) at the window end."""
        value = np.asarray(q_measured, dtype=float).reshape(-1)
        if value.size != self.nq:
            raise ValueError(f"q_measured: expected {self.nq} values, got {value.size}")
        if not self._started:
            self._start(value)
        out = [np.full(self.nq, np.nan) for _ in range(3)]
        for level in range(self.levels):
            smoothed = self._push(level, value)
            out[level] = smoothed
            previous = self._last[level]
            self._last[level] = smoothed
            if level + 1 < self.levels:
                # backward difference of the smoothed signal feeds the next level (§4.2)
                value = np.zeros(self.nq) if previous is None else (smoothed - previous) / self.dt
        return out[0], out[1], out[2]
