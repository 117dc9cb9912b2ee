"""The anti-windup scheme of §3.5 for fixed-point-iteration adaptive control.

The five steps, with σ(x) = x/(1 + |x|) (the thesis' sigmoid of the limitations):

1. clamp the integrated error, |e_Int| ≤ e_int,max       → ``KinematicBlock(e_int_max=...)``
2. interpolate q̈^Des = λ·q̈^Des_PID + (1 − λ)·q̈^Des_PD  → ``KinematicBlock.step(weight=λ)``
3. limit the deformed value  q̈̄^Def = q̈_max·σ(q̈^Def/q̈_max), input of the approximate model
4. limit the torque          Q_lim = Q_max·σ(Q/Q_max), exerted on the plant
5. update the weight         λ = 1 − σ(|Q_lim|/Q_max)     (used in the next cycle)

Steps 3–5 live in :class:`AntiWindup`; :class:`workbench.blocks.control.tracker.AdaptiveTracker`
wires all five together. With several joints, λ is computed per joint.

Step 3 as printed: "Introduce a maximal absolute value for the *deformed value* with a sigmoid
function q̈̄^Def = q̈_max σ(q̈^Def/q̈_max), and use this limited q̈̄^Def value as the input of the
approximate dynamic model". The limited value is the model's input only; the iteration keeps its
own q̈^Def (``deformed_state="free"``, the default). Writing q̈̄^Def back into the iteration every
cycle is *not* the scheme: since σ(x) = x/(1+|x|) shrinks every value, it acts as a leak of
≈ |q̈^Def|/q̈_max per cycle that cancels the iteration's correction even far inside the limit.

The text does not say whether the iteration's state itself is bounded; it only promises that
"the adaptive deformation cannot not diverge". ``deformed_state="clip"`` is that reading as an
option: while |q̈^Def| > q̈_max the stored state is clipped to ±q̈_max (no effect inside the
limit, so it cannot change small-amplitude tracking). With "free" the model input is bounded by
q̈_max and the state is not; with "clip" both are.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from workbench.blocks.control.fpi import SIGMOIDS

__all__ = ["AntiWindup", "DEFORMED_STATES"]

#: readings of what step 3 does to the iteration's own q̈^Def (see the module docstring)
DEFORMED_STATES = ("free", "clip")


class AntiWindup:
    """Steps 3–5 of §3.5: sigmoid limits of q̈^Def and Q, and the PID/PD weight λ.

    Q_max: torque limit [N or N·m] (scalar or per joint); qdd_max: deformed-value limit;
    e_int_max: the integral clamp handed to the kinematic block (step 1);
    sigmoid: ``"algebraic"`` (thesis, x/(1+|x|)) or ``"tanh"``; deformed_state: ``"free"``
    (step 3 as printed: only the model input is limited) or ``"clip"`` (the iteration's state is
    also clipped to ±q̈_max while it exceeds it; a reading, see the module docstring).
    """

    def __init__(self, Q_max: float | Sequence[float], qdd_max: float | Sequence[float],
                 e_int_max: float | None = None, sigmoid: str = "algebraic", deformed_state: str = "free") -> None:
        self.Q_max = np.atleast_1d(np.asarray(Q_max, dtype=float))
        self.qdd_max = np.atleast_1d(np.asarray(qdd_max, dtype=float))
        if not np.all(self.Q_max > 0) or not np.all(np.isfinite(self.Q_max)):
            raise ValueError(f"Q_max: must be finite and > 0, got {Q_max}")
        if not np.all(self.qdd_max > 0) or not np.all(np.isfinite(self.qdd_max)):
            raise ValueError(f"qdd_max: must be finite and > 0, got {qdd_max}")
        if e_int_max is not None and not (math.isfinite(e_int_max) and e_int_max > 0):
            raise ValueError(f"e_int_max: must be > 0 or None, got {e_int_max}")
        if sigmoid not in SIGMOIDS:
            raise ValueError(f"sigmoid: expected one of {sorted(SIGMOIDS)}, got {sigmoid!r}")
        if deformed_state not in DEFORMED_STATES:
            raise ValueError(f"deformed_state: expected one of {', '.join(DEFORMED_STATES)}, got {deformed_state!r}")
        self.e_int_max = e_int_max
        self.deformed_state = deformed_state
        self.sigmoid_name, self.sigma = sigmoid, SIGMOIDS[sigmoid]
        self.reset()

    def reset(self) -> None:
        """λ starts at 1 (pure PID) before any force has been computed."""
        self.weight: np.ndarray | float = 1.0

    def limit_deformed(self, qdd_deformed) -> np.ndarray:
        """Step 3: q̈_max·σ(q̈^Def/q̈_max)."""
        return self.qdd_max * self.sigma(np.asarray(qdd_deformed, float) / self.qdd_max)

    def bound_state(self, qdd_deformed) -> np.ndarray | None:
        """The iteration's next state under the ``deformed_state`` reading: with ``"clip"`` and
        |q̈^Def| > q̈_max somewhere, q̈^Def clipped to ±q̈_max; None where the state stays as it is
        (``"free"``, or every component inside the limit)."""
        x = np.asarray(qdd_deformed, float)
        if self.deformed_state != "clip" or not np.any(np.abs(x) > self.qdd_max):
            return None
        return np.clip(x, -self.qdd_max, self.qdd_max)

    def limit_force(self, Q) -> np.ndarray:
        """Step 4: Q_lim = Q_max·σ(Q/Q_max)."""
        return self.Q_max * self.sigma(np.asarray(Q, float) / self.Q_max)

    def update_weight(self, Q_lim) -> np.ndarray:
        """Step 5: λ = 1 − σ(|Q_lim|/Q_max), stored for the next cycle and returned."""
        self.weight = 1.0 - self.sigma(np.abs(np.asarray(Q_lim, float)) / self.Q_max)
        return self.weight

    def config(self) -> dict:
        return {"type": "anti_windup", "Q_max": self.Q_max.tolist(), "qdd_max": self.qdd_max.tolist(),
                "e_int_max": self.e_int_max, "sigmoid": self.sigmoid_name, "deformed_state": self.deformed_state}
