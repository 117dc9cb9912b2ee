"""Unscented Kalman filter baseline, thesis §4.5.1 III — FilterPy's filter, not a re-implementation.

``filterpy.kalman.UnscentedKalmanFilter`` with ``MerweScaledSigmaPoints``; the process model
fx is the Euler-discretised *approximate* model (4.10), built once as a CasADi Function from the
workbench :class:`~workbench.core.model.Model` (the same equations the controller inverts).

State order here is x = [q, q̇] (the workbench's); the thesis writes [q̇, q], so its diagonal
Q = diag(1e-1, 1e-3) and R = diag(1e-2, 1e-3) are given in [q̇, q] order and mapped here.

Named configurations (:data:`UKF_CONFIGS`)
-----------------------------------------
* ``ukf-thesis``: Table 4.2 scaling α = 1e-2, β = 1e-3, κ = 0; Q = diag(q̇: 1e-1, q: 1e-3);
  scalar measurement z = q with R = 1e-2 (the first number of the thesis' R "vector").
* ``ukf-thesis-2z``: the same scaling and Q with z = [q̇ by backward difference of q_o, q],
  R = diag(1e-2, 1e-3) (R read as the 2-vector of §4.5.1).
* ``ukf-standard``: α = 1, β = 2, κ = 0; z = q with R = the actual noise variance (floor
  ``r_floor`` when there is no noise); Q = FilterPy's discrete white-noise acceleration model with
  variance σ_a², σ_a = RMS of the approximate model's acceleration error along the nominal
  trajectory (derived a priori from the two models; never tuned on closed-loop results).

Note: FilterPy's centre covariance weight is W₀ᶜ = λ/(n+λ) + 1 − α² + β; Table 4.2 prints
1 − α + β. With α = 1e-2 the two differ by ≈ 1e-2 against W₀ᶜ ≈ −1e4; we use FilterPy's.

Cholesky failures
-----------------
With α = 1e-2 the centre weight is ≈ −1e4, so P can lose positive definiteness and
``scipy.linalg.cholesky`` raises "not positive definite". Every such failure is caught and
counted (``failures``). With ``repair=True`` the matrix is symmetrised and jitter
(``jitter``·max(1, |diag|)) added, escalating ×10 up to 6 times, before giving up. If a step still
fails, the step falls back to the model prediction x⁺ = fx(x̂, u) with P reset to P₀
(``resets``). A run never crashes on it; both counts are reported.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import scipy.linalg
from filterpy.common import Q_discrete_white_noise
from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter

from workbench.core.model import Model

__all__ = ["UKFConfig", "UKF_CONFIGS", "UKFEstimator", "euler_step_function", "acceleration_error_std"]

MEASUREMENTS = ("q", "qd-q")
DISCRETISATIONS = ("explicit", "symplectic")


@dataclass(frozen=True)
class UKFConfig:
    """A named UKF configuration (§4.5.1 III, Table 4.2).

    alpha, beta, kappa: Merwe scaling; q_noise: diag of Q in [q̇, q] order (thesis order) or
    ``"model"`` (discrete white-noise acceleration from the model error, see module doc);
    measurement: ``"q"`` (scalar z = q) or ``"qd-q"`` (z = [q̇ backward difference, q]);
    r_noise: diag of R in z order, or ``"actual"`` (the true noise variance; for ``"qd-q"`` the
    q̇ entry is 2σ²/δt², eq. 4.20).
    """

    name: str
    alpha: float
    beta: float
    kappa: float
    q_noise: tuple[float, float] | str
    measurement: str
    r_noise: tuple[float, ...] | str
    description: str = ""

    def __post_init__(self) -> None:
        if self.measurement not in MEASUREMENTS:
            raise ValueError(f"measurement: expected one of {MEASUREMENTS}, got {self.measurement!r}")
        if isinstance(self.q_noise, str) and self.q_noise != "model":
            raise ValueError(f"q_noise: expected a (q̇, q) pair or 'model', got {self.q_noise!r}")
        if isinstance(self.r_noise, str):
            if self.r_noise != "actual":
                raise ValueError(f"r_noise: expected a tuple or 'actual', got {self.r_noise!r}")
        elif len(self.r_noise) != (1 if self.measurement == "q" else 2):
            raise ValueError(f"r_noise: {len(self.r_noise)} values for measurement {self.measurement!r}")
        if not self.alpha > 0:
            raise ValueError(f"alpha: must be > 0, got {self.alpha}")

    def config(self) -> dict:
        return {"name": self.name, "alpha": self.alpha, "beta": self.beta, "kappa": self.kappa,
                "q_noise": self.q_noise, "measurement": self.measurement, "r_noise": self.r_noise}


UKF_CONFIGS: dict[str, UKFConfig] = {
    "ukf-thesis": UKFConfig("ukf-thesis", 1e-2, 1e-3, 0.0, (1e-1, 1e-3), "q", (1e-2,),
                            "Table 4.2 scaling; scalar z = q, R = 1e-2"),
    "ukf-thesis-2z": UKFConfig("ukf-thesis-2z", 1e-2, 1e-3, 0.0, (1e-1, 1e-3), "qd-q", (1e-2, 1e-3),
                               "Table 4.2 scaling; z = [q̇ backward difference, q], R = diag(1e-2, 1e-3)"),
    "ukf-standard": UKFConfig("ukf-standard", 1.0, 2.0, 0.0, "model", "q", "actual",
                              "α = 1, β = 2; R = actual noise variance; Q from the model's acceleration error"),
}


def euler_step_function(model: Model, discretisation: str = "explicit") -> ca.Function:
    """CasADi Function (x, u, p, dt) -> x⁺ of the Euler-discretised model (4.10).

    ``explicit``: x⁺ = x + δt·f(x, u). ``symplectic``: q̇⁺ = q̇ + δt·q̈(q, q̇, u), q⁺ = q + δt·q̇⁺
    (the second line of (4.10) uses the new velocity)."""
    if discretisation not in DISCRETISATIONS:
        raise ValueError(f"discretisation: expected one of {DISCRETISATIONS}, got {discretisation!r}")
    if model.order != 2:
        raise ValueError(f"model: the UKF process model needs a second-order model, {model.name!r} is order {model.order}")
    n = model.nq
    x, u = ca.SX.sym("x", model.nx), ca.SX.sym("u", model.nu)
    p, dt = ca.SX.sym("p", model.n_parameters), ca.SX.sym("dt")
    if discretisation == "explicit":
        x_next = model.euler_step(x, u, p, dt)
    else:
        qd_next = x[n:] + dt * model.forward_dynamics(x[:n], x[n:], u, p)
        x_next = ca.vertcat(x[:n] + dt * qd_next, qd_next)
    return ca.Function(f"{model.name}_euler_{discretisation}", [x, u, p, dt], [x_next], ["x", "u", "p", "dt"], ["x_next"])


def acceleration_error_std(model: Model, approximate: str, exact: str, q_nominal, qd_nominal, qdd_nominal) -> float:
    """σ_a: RMS over the nominal samples of q̈ − q̈_approx(q, q̇, u) with u = the exact inverse
    dynamics of the nominal motion — how wrong the approximate model's acceleration is a priori."""
    p_ex, p_ap = model.parameter_values(exact), model.parameter_values(approximate)
    q, qd, qdd = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (q_nominal, qd_nominal, qdd_nominal))
    inv = model.inverse_dynamics.map(q.shape[1])
    fwd = model.forward_dynamics.map(q.shape[1])
    u = inv(q, qd, qdd, np.repeat(p_ex[:, None], q.shape[1], axis=1))
    qdd_ap = np.asarray(fwd(q, qd, u, np.repeat(p_ap[:, None], q.shape[1], axis=1)))
    return float(np.sqrt(np.mean((qdd - qdd_ap) ** 2)))


class _Buffered:
    """A dense-output CasADi Function evaluated through ``Function.buffer()`` into preallocated
    arrays (≈ 1 µs a call instead of ≈ 40 µs of argument conversion; FilterPy calls fx once per
    sigma point). The returned array is overwritten by the next call."""

    def __init__(self, fn: ca.Function) -> None:
        self._buf, self._eval = fn.buffer()
        self.args = [np.zeros(fn.nnz_in(i)) for i in range(fn.n_in())]
        self.out = np.zeros(fn.nnz_out(0))
        for i, a in enumerate(self.args):
            self._buf.set_arg(i, memoryview(a))
        self._buf.set_res(0, memoryview(self.out))

    def __call__(self, *inputs) -> np.ndarray:
        for a, v in zip(self.args, inputs):
            a[:] = v
        self._eval()
        return self.out


@dataclass
class _SqrtCounter:
    """Cholesky for FilterPy's sigma points that counts failures and optionally repairs P."""

    repair: bool = False
    jitter: float = 1e-12
    failures: int = 0
    repairs: int = 0
    messages: list = field(default_factory=list)

    def __call__(self, matrix: np.ndarray) -> np.ndarray:
        try:
            return scipy.linalg.cholesky(matrix)
        except (np.linalg.LinAlgError, ValueError) as exc:
            self.failures += 1
            if len(self.messages) < 5:
                self.messages.append(str(exc))
            if not self.repair:
                raise _CholeskyFailure(str(exc)) from None
        sym = 0.5 * (matrix + matrix.T)
        scale = max(1.0, float(np.max(np.abs(np.diag(sym)))))
        eps = self.jitter * scale
        for _ in range(7):
            try:
                out = scipy.linalg.cholesky(sym + eps * np.eye(sym.shape[0]))
                self.repairs += 1
                return out
            except (np.linalg.LinAlgError, ValueError):
                eps *= 10.0
        raise _CholeskyFailure("not positive definite after symmetrising and jitter")


class _CholeskyFailure(np.linalg.LinAlgError):
    pass


class UKFEstimator:
    """FilterPy UKF on the Euler-discretised approximate model (4.10) fed by the position sensor.

    ``step(q_measured, u_previous)`` runs FilterPy's predict (fx with the control applied over
    the last step) and update; returns (q̂, q̂̇, q̂̈) where q̂̈ is the approximate model's
    acceleration at the estimate under ``u_previous``.
    """

    gives_acceleration = True

    def __init__(self, model: Model, config: UKFConfig | str = "ukf-thesis", dt: float = 1e-3,
                 variant: str = "approximate", noise_std: float = 0.0, sigma_a: float | None = None,
                 discretisation: str = "explicit", repair: bool = False, jitter: float = 1e-12,
                 p0: float = 1e-6, r_floor: float = 1e-12) -> None:
        if isinstance(config, str):
            if config not in UKF_CONFIGS:
                raise ValueError(f"config: unknown UKF configuration {config!r}; known: {sorted(UKF_CONFIGS)}")
            config = UKF_CONFIGS[config]
        if model.nq != 1:
            raise ValueError(f"model: the chapter-4 UKF wrapper handles one coordinate, {model.name!r} has {model.nq}")
        if not dt > 0:
            raise ValueError(f"dt: must be > 0, got {dt!r}")
        if not (math.isfinite(noise_std) and noise_std >= 0):
            raise ValueError(f"noise_std: must be finite and ≥ 0, got {noise_std!r}")
        if config.q_noise == "model" and sigma_a is None:
            raise ValueError("sigma_a: configuration with q_noise='model' needs the acceleration-error std σ_a")
        self.model, self.settings, self.dt = model, config, float(dt)
        self.params = model.parameter_values(variant)
        self.step_fn = _Buffered(euler_step_function(model, discretisation))
        self.qdd_fn = _Buffered(model.forward_dynamics)
        self.discretisation = discretisation
        self.noise_std, self.sigma_a, self.p0, self.r_floor = float(noise_std), sigma_a, float(p0), float(r_floor)
        self.sqrt = _SqrtCounter(repair=repair, jitter=jitter)
        self.dim_z = 1 if config.measurement == "q" else 2
        self.points = MerweScaledSigmaPoints(2, alpha=config.alpha, beta=config.beta, kappa=config.kappa,
                                             sqrt_method=self.sqrt)
        self.ukf = UnscentedKalmanFilter(dim_x=2, dim_z=self.dim_z, dt=self.dt, hx=self._hx, fx=self._fx,
                                         points=self.points, sqrt_fn=self.sqrt)
        self.ukf.Q = self._process_covariance()
        self.ukf.R = self._measurement_covariance()
        self.resets = 0
        self._u = np.zeros(1)
        self.reset()

    # ------------------------------------------------------------------ model pieces
    def _fx(self, x: np.ndarray, dt: float, u: np.ndarray | None = None) -> np.ndarray:
        return self.step_fn(x, self._u if u is None else u, self.params, dt).copy()

    def _hx(self, x: np.ndarray) -> np.ndarray:
        return x[:1].copy() if self.dim_z == 1 else np.array([x[1], x[0]])

    def _process_covariance(self) -> np.ndarray:
        if self.settings.q_noise == "model":
            return Q_discrete_white_noise(dim=2, dt=self.dt, var=float(self.sigma_a) ** 2)
        q_qd, q_q = self.settings.q_noise  # thesis order [q̇, q]
        return np.diag([q_q, q_qd])

    def _measurement_covariance(self) -> np.ndarray:
        if self.settings.r_noise == "actual":
            var = max(self.noise_std**2, self.r_floor)
            diag = [var] if self.dim_z == 1 else [max(2 * self.noise_std**2 / self.dt**2, self.r_floor), var]
            return np.diag(diag)
        return np.diag(self.settings.r_noise)

    # ------------------------------------------------------------------ running
    @property
    def failures(self) -> int:
        """Cholesky failures caught (repaired or not)."""
        return self.sqrt.failures

    def reset(self, q0: float | np.ndarray = 0.0, qd0: float | np.ndarray = 0.0) -> None:
        """x̂₀ = [q0, q̇0], P₀ = p0·I; the backward difference starts from q0."""
        self.ukf.x = np.array([float(np.asarray(q0).reshape(-1)[0]), float(np.asarray(qd0).reshape(-1)[0])])
        self.ukf.P = self.p0 * np.eye(2)
        self._q_previous: float | None = None

    def step(self, q_measured: np.ndarray | float, u_previous: np.ndarray | float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        z_q = float(np.asarray(q_measured, dtype=float).reshape(-1)[0])
        self._u = np.asarray(u_previous, dtype=float).reshape(1)
        if self.dim_z == 1:
            z = np.array([z_q])
        else:
            qd_bd = 0.0 if self._q_previous is None else (z_q - self._q_previous) / self.dt
            z = np.array([qd_bd, z_q])
        self._q_previous = z_q
        x_before = self.ukf.x.copy()
        try:
            self.ukf.predict()
            self.ukf.update(z)
        except np.linalg.LinAlgError:
            # fall back to the model prediction, P reset to P₀ (counted; see module doc)
            self.resets += 1
            self.ukf.x = self._fx(x_before, self.dt)
            self.ukf.P = self.p0 * np.eye(2)
        if not np.all(np.isfinite(self.ukf.x)) or not np.all(np.isfinite(self.ukf.P)):
            self.resets += 1
            self.ukf.x = self._fx(x_before, self.dt) if np.all(np.isfinite(x_before)) else np.zeros(2)
            self.ukf.P = self.p0 * np.eye(2)
        x = self.ukf.x
        qdd = self.qdd_fn(x[:1], x[1:], self._u, self.params).copy()
        return x[:1].copy(), x[1:].copy(), qdd

    def config(self) -> dict:
        return {"type": "ukf", **self.report()}

    def report(self) -> dict:
        return {"config": self.settings.config(), "Q": self.ukf.Q.tolist(), "R": self.ukf.R.tolist(),
                "discretisation": self.discretisation, "cholesky_failures": self.sqrt.failures,
                "cholesky_repairs": self.sqrt.repairs, "resets": self.resets,
                "messages": list(self.sqrt.messages)}
