"""Kinematic block (*Kinematic Needs* of Fig. 3.1): the desired acceleration q̈^Des from the
tracking error, eqs. (3.2)–(3.4).

    e = q^N − q,  ė = q̇^N − q̇,  e_Int = ∫ e dt                                    (3.2)
    PID (3.3):  q̈^Des = q̈^N + Λ³ e_Int + 3Λ² e + 3Λ ė      from (Λ + d/dt)³ e_Int ≡ 0
    PD  (3.4):  q̈^Des = q̈^N + Λ² e + 2Λ ė                    from (Λ + d/dt)² e ≡ 0

Anti-windup hooks of §3.5: ``e_int_max`` clamps the integral (step 1), and ``step(..., weight=λ)``
returns λ·q̈^Des_PID + (1 − λ)·q̈^Des_PD (step 2). ``qdd_max`` optionally moderates the output
as q̈_max·tanh(q̈^Des/q̈_max) (Table 3.5's q̈_max,k of the kinematic block).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

__all__ = ["KinematicBlock", "KinematicOutput"]


@dataclass
class KinematicOutput:
    """Result of one kinematic step (all arrays of length nq)."""

    qdd_desired: np.ndarray
    qdd_pid: np.ndarray
    qdd_pd: np.ndarray
    error: np.ndarray
    error_rate: np.ndarray
    error_integral: np.ndarray


class KinematicBlock:
    """PID (3.3) / PD (3.4) desired acceleration from one tracking exponent Λ [1/s].

    kind: ``"PID"`` or ``"PD"`` (the default weight λ: 1 for PID, 0 for PD).
    dt: integration step of e_Int (explicit Euler, e_Int(t+Δt) = e_Int(t) + Δt·e(t)).
    e_int_max: optional clamp |e_Int,j| ≤ e_int_max (§3.5 step 1); None = no clamp.
    qdd_max: optional moderation q̈_max·tanh(·/q̈_max) of the output; None = none.

    The integral is updated *after* it is used, so step k sees ∫ e over [t0, t_k).
    """

    def __init__(self, Lambda: float, dt: float, nq: int, kind: str = "PID",
                 e_int_max: float | None = None, qdd_max: float | None = None) -> None:
        Lambda, dt = float(Lambda), float(dt)
        if not (math.isfinite(Lambda) and Lambda > 0):
            raise ValueError(f"Lambda: must be a finite number > 0, got {Lambda}")
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt: must be a finite number > 0, got {dt}")
        if kind not in ("PID", "PD"):
            raise ValueError(f"kind: expected 'PID' or 'PD', got {kind!r}")
        if e_int_max is not None and not e_int_max > 0:
            raise ValueError(f"e_int_max: must be > 0 or None, got {e_int_max}")
        if qdd_max is not None and not qdd_max > 0:
            raise ValueError(f"qdd_max: must be > 0 or None, got {qdd_max}")
        if int(nq) < 1:
            raise ValueError(f"nq: must be >= 1, got {nq}")
        self.Lambda, self.dt, self.nq, self.kind = Lambda, dt, int(nq), kind
        self.e_int_max, self.qdd_max = e_int_max, qdd_max
        self.reset()

    def reset(self) -> None:
        self.error_integral = np.zeros(self.nq)

    def config(self) -> dict:
        return {"type": "kinematic", "kind": self.kind, "Lambda": self.Lambda, "dt": self.dt,
                "e_int_max": self.e_int_max, "qdd_max": self.qdd_max}

    def step(self, q_nominal, qd_nominal, qdd_nominal, q, qd, weight: "float | np.ndarray | None" = None) -> KinematicOutput:
        """q̈^Des for the nominal (q^N, q̇^N, q̈^N) and the measured (q, q̇).

        weight: λ ∈ [0, 1] (scalar or per joint) of the PID/PD interpolation (§3.5 step 2);
            default from ``kind``.
        """
        L = self.Lambda
        e = np.asarray(q_nominal, float).reshape(-1) - np.asarray(q, float).reshape(-1)
        ed = np.asarray(qd_nominal, float).reshape(-1) - np.asarray(qd, float).reshape(-1)
        qddn = np.asarray(qdd_nominal, float).reshape(-1)
        if e.size != self.nq or ed.size != self.nq or qddn.size != self.nq:
            raise ValueError(f"q_nominal/qd_nominal/qdd_nominal/q/qd: expected {self.nq} values each")
        ei = self.error_integral
        pid = qddn + L**3 * ei + 3 * L**2 * e + 3 * L * ed
        pd = qddn + L**2 * e + 2 * L * ed
        lam = (1.0 if self.kind == "PID" else 0.0) if weight is None else np.asarray(weight, dtype=float)
        if not np.all((0.0 <= lam) & (lam <= 1.0)):
            raise ValueError(f"weight: the PID/PD interpolation λ must lie in [0, 1], got {lam}")
        des = lam * pid + (1 - lam) * pd
        if self.qdd_max is not None:
            des = self.qdd_max * np.tanh(des / self.qdd_max)
        out = KinematicOutput(des, pid, pd, e, ed, ei.copy())
        ei = ei + self.dt * e
        if self.e_int_max is not None:
            ei = np.clip(ei, -self.e_int_max, self.e_int_max)
        self.error_integral = ei
        return out

    def symbolic_step(self, q_nominal, qd_nominal, qdd_nominal, q, qd, error_integral):
        """:meth:`step` with the default weight as CasADi expressions (for a compiled control
        cycle): returns (q̈^Des, e, ė, e_Int at the next step)."""
        L = self.Lambda
        e, ed = q_nominal - q, qd_nominal - qd
        if self.kind == "PID":
            des = qdd_nominal + L**3 * error_integral + 3 * L**2 * e + 3 * L * ed
        else:
            des = qdd_nominal + L**2 * e + 2 * L * ed
        if self.qdd_max is not None:
            des = self.qdd_max * ca.tanh(des / self.qdd_max)
        ei = error_integral + self.dt * e
        if self.e_int_max is not None:
            ei = ca.fmin(ca.fmax(ei, -self.e_int_max), self.e_int_max)
        return des, e, ed, ei
