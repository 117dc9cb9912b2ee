"""The simulated plant: a model's forward dynamics with a chosen (usually the *exact*) parameter
variant, Euler-integrated at a fixed Δt, plus disturbances with hidden state that the controller
never sees (first of all LuGre friction, eq. 3.30) and actuator limits.

The plant is the box *Dyn. System* of Fig. 3.1: it receives the generalized force Q that the
controller computed, applies the actuator limit, subtracts the disturbance forces and advances

    q̈^Real = H⁻¹(q)(Q_applied − F_dist − h(q, q̇)),    x⁺ = x + Δt·[q̇; q̈^Real]     (3.26/3.27)

(explicit Euler, the integrator the thesis uses everywhere). ``qdd_real`` is the realized
acceleration of the last step — the response f(q̈^Def) of eq. (3.1) that the fixed-point
deformations feed back.

Interface (used by :mod:`workbench.loop.simulate` and by the noise / identification helpers):
``Plant.reset(x0)``, ``Plant.step(Q) -> x``, attributes ``x, q, qd, qdd_real, applied_force,
disturbance_force`` (and ``step_norm2``: Σ of the squares of applied_force, qdd_real and x after
an undisturbed step, NaN after any other), ``Plant.parameters`` (swap with :meth:`Plant.set_parameters`),
``Plant.hidden_state()`` (e.g. the LuGre z, for logs only), ``Plant.signals()`` (what the loop
logs after a step).

:class:`KinematicPlant` is the first-order plant of the inverse-kinematics runs: x = q, the
control is q̇, q ← q + Δt q̇.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from workbench.core.fastcall import BufferedFunction
from workbench.core.model import Model

__all__ = ["LuGreFriction", "ActuatorLimit", "Plant", "KinematicPlant", "TABLE_3_3", "TABLE_3_8"]

# Table 3.3 (Furuta, §3.3.1.1) and Table 3.8 (van der Pol, §3.5.1.1): LuGre parameters of (3.30).
TABLE_3_3 = {"sigma0": 20.0, "sigma1": 8.0, "F_C": 2.2, "F_S": 1.1, "F_v": 0.3, "v_s": 0.5}
TABLE_3_8 = {"sigma0": 5000.0, "sigma1": 1000.0, "F_C": 10.0, "F_S": 20.0, "F_v": 10.0, "v_s": 1.0}


def _positive(name: str, value: float, allow_zero: bool = False) -> float:
    value = float(value)
    ok = math.isfinite(value) and (value >= 0 if allow_zero else value > 0)
    if not ok:
        raise ValueError(f"{name}: must be a finite number {'>= 0' if allow_zero else '> 0'}, got {value}")
    return value


class LuGreFriction:
    """LuGre friction, eq. (3.30), one bristle state z per affected joint (hidden from the controller).

        ż = v − σ0·|v| / (F_C + F_S·exp(−|v|/v_s)) · z                 (3.30a)
        F = σ0·z + σ1·ż + F_v·v                                         (3.30b)

    At constant velocity z saturates at z_ss = sign(v)·(F_C + F_S e^(−|v|/v_s))/σ0, i.e. near
    F_C/σ0 for |v| ≫ v_s — the stick-slip memory of the bristles.

    integrator: ``"exponential"`` (default) integrates (3.30a) exactly over one step with v frozen,
    z⁺ = z_ss + (z − z_ss)·exp(−a Δt), a = σ0|v|/g(v); it stays stable for the stiff Table 3.8
    values where explicit Euler (``"euler"``, selectable) would need a·Δt < 2.
    joints: indices of the coordinates the friction acts on (default: all).
    """

    def __init__(self, sigma0: float, sigma1: float, F_C: float, F_S: float, F_v: float, v_s: float,
                 joints: Sequence[int] | None = None, integrator: str = "exponential") -> None:
        self.sigma0 = _positive("sigma0", sigma0)
        self.sigma1 = _positive("sigma1", sigma1, allow_zero=True)
        self.F_C = _positive("F_C", F_C)
        self.F_S = _positive("F_S", F_S, allow_zero=True)
        self.F_v = _positive("F_v", F_v, allow_zero=True)
        self.v_s = _positive("v_s", v_s)
        if integrator not in ("exponential", "euler"):
            raise ValueError(f"integrator: expected 'exponential' or 'euler', got {integrator!r}")
        self.integrator = integrator
        self.joints = None if joints is None else [int(j) for j in joints]
        self.z = np.zeros(0)
        self.zdot = np.zeros(0)
        self.force = np.zeros(0)

    @classmethod
    def from_table(cls, table: Mapping[str, float], **kwargs) -> "LuGreFriction":
        return cls(**{**table, **kwargs})

    def config(self) -> dict:
        return {"type": "lugre", "sigma0": self.sigma0, "sigma1": self.sigma1, "F_C": self.F_C, "F_S": self.F_S,
                "F_v": self.F_v, "v_s": self.v_s, "joints": self.joints, "integrator": self.integrator}

    def _select(self, nq: int) -> list[int]:
        joints = list(range(nq)) if self.joints is None else self.joints
        for j in joints:
            if not 0 <= j < nq:
                raise ValueError(f"joints: index {j} out of range for {nq} coordinates")
        return joints

    def reset(self, nq: int) -> None:
        self._idx = self._select(nq)
        self._nq = nq
        self.z = np.zeros(len(self._idx))
        self.zdot = np.zeros(len(self._idx))
        self.force = np.zeros(nq)

    def stribeck(self, v: np.ndarray) -> np.ndarray:
        """g(v) = F_C + F_S·exp(−|v|/v_s), the steady-state friction level."""
        return self.F_C + self.F_S * np.exp(-np.abs(v) / self.v_s)

    def rate(self, v: np.ndarray, z: np.ndarray) -> np.ndarray:
        """ż of (3.30a)."""
        return v - self.sigma0 * np.abs(v) / self.stribeck(v) * z

    def evaluate(self, qd: np.ndarray) -> np.ndarray:
        """The friction force (3.30b) at the current z and velocity (per coordinate; 0 where absent)."""
        v = np.asarray(qd, float)[self._idx]
        self.zdot = self.rate(v, self.z)
        out = np.zeros(self._nq)
        out[self._idx] = self.sigma0 * self.z + self.sigma1 * self.zdot + self.F_v * v
        self.force = out
        return out

    def advance(self, qd: np.ndarray, dt: float) -> None:
        """Advance z over one step of length dt at the velocity qd."""
        v = np.asarray(qd, float)[self._idx]
        if self.integrator == "euler":
            self.z = self.z + dt * self.rate(v, self.z)
            return
        a = self.sigma0 * np.abs(v) / self.stribeck(v)
        decay = np.exp(-a * dt)
        # a → 0 (sticking): ż = v exactly, z⁺ = z + v·dt; otherwise relax towards z_ss = v/a.
        with np.errstate(divide="ignore", invalid="ignore"):
            z_ss = np.where(a > 1e-300, v / np.where(a > 1e-300, a, 1.0), 0.0)
        self.z = np.where(a * dt > 1e-12, z_ss + (self.z - z_ss) * decay, self.z + v * dt)

    def hidden_state(self) -> dict[str, np.ndarray]:
        full_z = np.zeros(self._nq)
        full_z[self._idx] = self.z
        return {"friction_z": full_z, "friction_force": self.force.copy()}


@dataclass
class ActuatorLimit:
    """Hard actuator saturation |Q_j| ≤ Q_max,j (the drive cannot exert more, §3.5)."""

    limit: float | Sequence[float]

    def __post_init__(self) -> None:
        arr = np.atleast_1d(np.asarray(self.limit, dtype=float))
        if not np.all(arr > 0) or np.any(np.isnan(arr)):
            raise ValueError(f"limit: actuator limits must be > 0, got {self.limit}")
        self._arr = arr

    def apply(self, Q: np.ndarray) -> np.ndarray:
        return np.clip(Q, -self._arr, self._arr)

    def config(self) -> dict:
        return {"type": "actuator_limit", "limit": self._arr.tolist()}


def _euler_step(model: Model, dt: float):
    """(x, u, p) -> (x + dt·[q̇; q̈], q̈) with q̈ the model's forward dynamics: one Function for
    the undisturbed step, evaluated in CasADi's virtual machine (the same IEEE operations as
    q + dt·q̇ and q̇ + dt·q̈ in NumPy, bit for bit), and Σ u² + Σ q̈² + Σ x_new²: the closed
    loop's cheap divergence test of the step's logged values (NaN or ∞ when one is)."""
    import casadi as ca
    nq = model.nq
    x, u, p = ca.SX.sym("x", model.nx), ca.SX.sym("u", model.nu), ca.SX.sym("p", model.n_parameters)
    qdd = model.forward_dynamics(x[:nq], x[nq:], u, p)
    x_new = ca.vertcat(x[:nq] + dt * x[nq:], x[nq:] + dt * qdd)
    return ca.Function("plant_step", [x, u, p], [x_new, qdd, ca.sumsqr(u) + ca.sumsqr(qdd) + ca.sumsqr(x_new)])


class Plant:
    """Exact-model plant: forward dynamics of ``model`` with ``parameters`` (a variant name, a
    mapping or a vector; default ``"exact"``), explicit Euler at ``dt``.

    disturbances: objects with ``reset(nq)``, ``evaluate(qd) -> force``, ``advance(qd, dt)``,
        ``hidden_state()`` and ``config()`` (e.g. :class:`LuGreFriction`); their forces oppose
        the drive: Q_net = Q_applied − Σ F_dist.
    actuator_limit: optional :class:`ActuatorLimit` (or a number) clipping Q before it acts.
    """

    def __init__(self, model: Model, dt: float, parameters: "str | Mapping[str, float] | np.ndarray" = "exact",
                 disturbances: Sequence = (), actuator_limit: "ActuatorLimit | float | None" = None,
                 x0: Sequence[float] | None = None) -> None:
        if not isinstance(model, Model):
            raise ValueError(f"model: expected a workbench Model, got {type(model).__name__}")
        if model.order != 2:
            raise ValueError("model: the plant needs a second-order (inverse-dynamics) model")
        self.model = model
        self.dt = _positive("dt", dt)
        self.set_parameters(parameters)
        self.disturbances = list(disturbances)
        if actuator_limit is not None and not isinstance(actuator_limit, ActuatorLimit):
            actuator_limit = ActuatorLimit(actuator_limit)
        self.actuator_limit = actuator_limit
        self._qdd = BufferedFunction(model.forward_dynamics)  # ≈1 µs per call in the loop
        self._step = BufferedFunction(_euler_step(model, self.dt))  # the common step in one call
        # With an input matrix (Q = B u) the disturbance forces, generalized like Q, enter as H⁻¹F.
        self._mass = BufferedFunction(model.mass_matrix) if model.input_matrix is not None else None
        self.reset(x0 if x0 is not None else np.zeros(model.nx))

    def set_parameters(self, parameters: "str | Mapping[str, float] | np.ndarray") -> None:
        """Swap the plant's parameter vector (variant name, mapping or vector)."""
        if isinstance(parameters, (str, Mapping)):
            self.parameters = self.model.parameter_values(parameters)
        else:
            arr = np.asarray(parameters, dtype=float).reshape(-1)
            if arr.size != self.model.n_parameters or not np.all(np.isfinite(arr)):
                raise ValueError(f"parameters: expected {self.model.n_parameters} finite values, got {arr}")
            self.parameters = arr

    def reset(self, x0: Sequence[float]) -> np.ndarray:
        """Put the plant in state x0 = [q; q̇] and clear every hidden disturbance state."""
        self.x = self.model.check_state(x0, "x0").copy()
        nq = self.model.nq
        for d in self.disturbances:
            d.reset(nq)
        self.qdd_real = np.zeros(nq)
        self.applied_force = np.zeros(nq)
        self.disturbance_force = np.zeros(nq)
        self._no_force = np.zeros(nq)  # the undisturbed step's disturbance force, shared: read-only
        self._no_force.flags.writeable = False
        self.step_norm2 = math.nan  # Σ of the squares of the last step's logged values, NaN: not known
        return self.x

    @property
    def q(self) -> np.ndarray:
        return self.x[: self.model.nq]

    @property
    def qd(self) -> np.ndarray:
        return self.x[self.model.nq:]

    def step(self, Q: Sequence[float]) -> np.ndarray:
        """Apply the controls Q for one step Δt (the generalized forces for a model without input
        matrix; the nu controls u of Q = B u otherwise); returns the new state."""
        nq, nu = self.model.nq, self.model.nu
        if (not self.disturbances and self.actuator_limit is None and type(Q) is np.ndarray
                and Q.shape == (nu,) and Q.dtype == float):
            # the common case: one buffered call of the Euler step (the same operations as below)
            f = self._step
            a = f.args
            a[0][:], a[1][:], a[2][:] = self.x, Q, self.parameters
            f._eval()
            out = f.outputs
            x_new, qdd = out[0].copy(), out[1].copy()
            self.applied_force, self.qdd_real, self.step_norm2 = Q.copy(), qdd, float(out[2][0])
            self.disturbance_force = self._no_force
            self.x = x_new
            return x_new
        Q = np.asarray(Q, dtype=float).reshape(-1)
        if Q.size != nu:
            raise ValueError(f"Q: expected {nu} " + ("generalized forces" if self._mass is None else "controls")
                             + f", got {Q.size}")
        if self.actuator_limit is not None:
            Q = self.actuator_limit.apply(Q)
        q, qd = self.q.copy(), self.qd.copy()
        F = np.zeros(nq)
        for d in self.disturbances:
            F = F + d.evaluate(qd)
        if self._mass is None:
            qdd = self._qdd(q, qd, Q - F, self.parameters)[0].copy()
        else:
            qdd = self._qdd(q, qd, Q, self.parameters)[0].copy()
            if self.disturbances:
                qdd = qdd - np.linalg.solve(self._mass(q, qd, self.parameters)[0], F)
        for d in self.disturbances:
            d.advance(qd, self.dt)
        self.applied_force, self.disturbance_force, self.qdd_real = Q, F, qdd
        self.step_norm2 = math.nan  # not summed on this path: the closed loop tests the values
        self.x = np.concatenate([q + self.dt * qd, qd + self.dt * qdd])
        return self.x

    def hidden_state(self) -> dict[str, np.ndarray]:
        """What the controller never sees (for logs): e.g. LuGre z and friction force."""
        out: dict[str, np.ndarray] = {}
        for d in self.disturbances:
            out.update(d.hidden_state())
        return out

    @property
    def coordinates(self) -> tuple[str, ...]:
        return tuple(self.model.coordinates)

    def signals(self) -> dict[str, np.ndarray]:
        """What the closed loop logs of the last step (:data:`workbench.loop.signals.PLANT` and
        the hidden state)."""
        return {"force_applied": self.applied_force, "qdd_real": self.qdd_real,
                "disturbance_force": self.disturbance_force, **self.hidden_state()}

    def config(self) -> dict:
        return {"model": self.model.name, "dt": self.dt,
                "parameters": dict(zip(self.model.parameter_names, self.parameters.tolist())),
                "disturbances": [d.config() for d in self.disturbances],
                "actuator_limit": None if self.actuator_limit is None else self.actuator_limit.config()}


class KinematicPlant:
    """The kinematic plant of the IK runs (§2.2, §3.4): the state is the joint position x = q, the
    control the joint rate q̇, advanced by explicit Euler q ← q + Δt q̇ — the same update for every
    IK method, so they compare head to head.

    coordinates: joint names; x0: the start pose. ``qd`` is the rate of the last step (zero after
    :meth:`reset`); there is no realized acceleration (``qdd_real`` is None) and nothing else to
    log after a step. The control is logged as ``"qdot"``."""

    control_name = "qdot"
    qdd_real = None

    def __init__(self, coordinates: Sequence[str], dt: float, x0: Sequence[float] | None = None) -> None:
        self.coordinates = tuple(str(c) for c in coordinates)
        if not self.coordinates:
            raise ValueError("coordinates: a kinematic plant needs at least one joint")
        self.dt = _positive("dt", dt)
        self.reset(np.zeros(len(self.coordinates)) if x0 is None else x0)

    def reset(self, x0: Sequence[float]) -> np.ndarray:
        x = np.asarray(x0, dtype=float).reshape(-1)
        if x.size != len(self.coordinates) or not np.all(np.isfinite(x)):
            raise ValueError(f"x0: expected {len(self.coordinates)} finite joint positions, got {x0}")
        self.x = x.copy()
        self.qd = np.zeros(x.size)
        return self.x

    @property
    def q(self) -> np.ndarray:
        return self.x

    def step(self, qdot: Sequence[float]) -> np.ndarray:
        qdot = np.asarray(qdot, dtype=float).reshape(-1)
        if qdot.size != self.x.size:
            raise ValueError(f"qdot: expected {self.x.size} joint rates, got {qdot.size}")
        self.x = self.x + self.dt * qdot
        self.qd = qdot.copy()
        return self.x

    def signals(self) -> dict[str, np.ndarray]:
        return {}

    def config(self) -> dict:
        return {"type": "kinematic", "coordinates": list(self.coordinates), "dt": self.dt}
