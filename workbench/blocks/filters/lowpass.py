"""Third-order low-pass filter / trajectory smoother, eqs. (3.32) and (4.1):

    (Λ_filt + d/dt)³ y(t) = Λ_filt³ u(t),   y(t0) = ẏ(t0) = ÿ(t0) = 0

i.e.  y⃛ = Λ³(u − y) − 3Λ²ẏ − 3Λÿ. It is unity at zero frequency and falls off as s⁻³, and it
delivers y, ẏ and ÿ at once: in §3.3.2 it smooths the optimized trajectory q^O into
(q^Os, q̇^Os, q̈^Os); in §4.1/§4.5 it filters the noisy measurement q_o into (q_s, q̇_s, q̈_s).

Discretisation (selectable): ``"euler"`` (default; explicit Euler like every thesis simulation,
stable for Λ·Δt < 1, since the triple pole maps to 1 − ΛΔt) or ``"exact"`` (zero-order hold,
matrix exponential, exact for piecewise-constant input).
Each call of :meth:`ThirdOrderLowPass.step` takes u(t_k) and returns the state at t_{k+1}.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import casadi as ca
from scipy.linalg import expm

__all__ = ["ThirdOrderLowPass"]


class ThirdOrderLowPass:
    """(Λ + d/dt)³ y = Λ³ u for ``n`` independent channels (3.32/4.1).

    Lambda: Λ_filt > 0 [1/s]; dt: step [s]; n: number of channels; method: "euler" | "exact";
    initial: y(t0) used by :meth:`reset` without argument (None: zero, as in 3.32);
    initial_rate: ẏ(t0) likewise (None: zero) — to start on a moving trajectory.
    """

    def __init__(self, Lambda: float, dt: float, n: int = 1, method: str = "euler",
                 initial: Sequence[float] | float | None = None,
                 initial_rate: Sequence[float] | float | None = None) -> None:
        Lambda, dt = float(Lambda), float(dt)
        if not (math.isfinite(Lambda) and Lambda > 0):
            raise ValueError(f"Lambda: must be a finite number > 0, got {Lambda}")
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt: must be a finite number > 0, got {dt}")
        if int(n) < 1:
            raise ValueError(f"n: must be >= 1, got {n}")
        if method not in ("euler", "exact"):
            raise ValueError(f"method: expected 'euler' or 'exact', got {method!r}")
        if method == "euler" and Lambda * dt >= 2.0:
            raise ValueError(f"Lambda: explicit Euler is unstable for Λ·Δt = {Lambda * dt:g} >= 2; use method='exact'")
        self.Lambda, self.dt, self.n, self.method = Lambda, dt, int(n), method
        self.initial = initial
        self.initial_rate = initial_rate
        L = Lambda
        A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-L**3, -3 * L**2, -3 * L]])
        b = np.array([0.0, 0.0, L**3])
        if method == "euler":
            self._Ad, self._bd = np.eye(3) + dt * A, dt * b
        else:
            M = np.zeros((4, 4))
            M[:3, :3], M[:3, 3] = A, b
            E = expm(M * dt)
            self._Ad, self._bd = E[:3, :3], E[:3, 3]
        self.reset()

    def reset(self, initial: Sequence[float] | float | None = None) -> None:
        """Zero initial conditions (3.32), or y(t0) = ``initial`` with ẏ(t0) = ÿ(t0) = 0."""
        initial = self.initial if initial is None else initial
        self.state = np.zeros((3, self.n))
        if initial is not None:
            y0 = np.broadcast_to(np.asarray(initial, float).reshape(-1), (self.n,))
            if not np.all(np.isfinite(y0)):
                raise ValueError("initial: values must be finite")
            self.state[0] = y0
        if self.initial_rate is not None:
            self.state[1] = np.broadcast_to(np.asarray(self.initial_rate, float).reshape(-1), (self.n,))

    def step(self, u: Sequence[float] | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Feed u(t_k); returns (y, ẏ, ÿ) at t_{k+1}, each of length n."""
        u = np.broadcast_to(np.asarray(u, float).reshape(-1), (self.n,))
        self.state = self._Ad @ self.state + np.outer(self._bd, u)
        return self.state[0].copy(), self.state[1].copy(), self.state[2].copy()

    def symbolic_step(self, state, u):
        """:meth:`step` as CasADi expressions: ``state`` is the 3×n state (rows y, ẏ, ÿ);
        returns the next state."""
        return ca.mtimes(ca.DM(self._Ad), state) + ca.mtimes(ca.DM(self._bd), u.T)

    @property
    def output(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.state[0].copy(), self.state[1].copy(), self.state[2].copy()

    def config(self) -> dict:
        init = None if self.initial is None else np.asarray(self.initial, float).reshape(-1).tolist()
        rate = None if self.initial_rate is None else np.asarray(self.initial_rate, float).reshape(-1).tolist()
        return {"type": "lowpass3", "Lambda": self.Lambda, "dt": self.dt, "n": self.n, "method": self.method,
                "initial": init, "initial_rate": rate}
