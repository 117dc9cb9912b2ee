"""Identification cost from logged data (thesis §5.1.2 and §5.2.2).

For a candidate parameter vector θ and logged samples (q_k, q̇_k, u_k, q̈_k^obs), k in a window,

    C(θ) = Σ_k Σ_i | q̈_i^pred(q_k, q̇_k, u_k; θ) − q̈_{i,k}^obs |,
    q̈^pred = H⁻¹(q; θ)(u − h(q, q̇; θ))     (the model's forward dynamics),

"the absolute value of the difference between the observed and the estimated q̈ values"
(§5.1.2), summed over the joints, "Cost = Σ_i |q̈_i^Real − q̈_i^Est|" (§5.2). Reading: the
window's samples are *summed* too (the thesis does not say sum or mean; the minimiser is
the same).

The whole swarm is evaluated by ONE call of a CasADi ``map``: per sample, the cost of all P
particles is the per-sample cost ``map``-ped over the particle columns, inlined into SX with
common subexpressions merged (``ca.cse``: the data-only terms such as the trigonometry of q
are shared by the particles); that function is ``map``-ped over the window with Θ shared
(``reduce_in``) and the costs summed inside (``reduce_out``). Swarms larger than
``PARTICLE_BLOCK_MAX`` use nested maps instead (window inside, particles outside). The
Function is JIT-compiled to C when a compiler is available (``jit="auto"``); measured for the
3-DOF robot, 32 particles × 1000 samples: ≈0.8 ms JIT at -O1 (≈4–6 ms without the CSE, ≈20–40 ms in
the virtual machine). Functions are built once per (window length, swarm size) and cached.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping, Sequence

import casadi as ca
import numpy as np

from workbench.core.compile import compiled_if
from workbench.core.fastcall import BufferedFunction, compiler_available
from workbench.core.model import Model

__all__ = ["IdentificationData", "IdentificationCost"]


def _as_samples(name: str, values, nq: int) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.ndim == 1 and nq == 1:
        arr = arr[:, None]
    if arr.ndim != 2 or arr.shape[1] != nq:
        raise ValueError(f"{name}: expected shape (samples, {nq}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: values must be finite (found {np.count_nonzero(~np.isfinite(arr))} non-finite)")
    return arr


@dataclass(frozen=True)
class IdentificationData:
    """Logged visited points, one row per sample: q, q̇, u (the applied force) and the observed
    q̈ (q̈^Real of the plant). Shapes (samples, nq)."""

    q: np.ndarray
    qd: np.ndarray
    u: np.ndarray
    qdd: np.ndarray

    @classmethod
    def from_arrays(cls, q, qd, u, qdd, nq: int | None = None) -> "IdentificationData":
        q0 = np.asarray(q, dtype=float)
        nq = nq if nq is not None else (1 if q0.ndim == 1 else q0.shape[1])
        arrays = {n: _as_samples(n, v, nq) for n, v in (("q", q), ("qd", qd), ("u", u), ("qdd", qdd))}
        lengths = {n: a.shape[0] for n, a in arrays.items()}
        if len(set(lengths.values())) != 1:
            raise ValueError(f"samples: q, qd, u, qdd must have the same number of rows, got {lengths}")
        if lengths["q"] == 0:
            raise ValueError("samples: at least one sample is required")
        return cls(**arrays)

    @property
    def n_samples(self) -> int:
        return self.q.shape[0]

    def window(self, stop: int | None = None, length: int | None = None) -> "IdentificationData":
        """The ``length`` samples before row ``stop`` (default: the last ones), e.g. the last 12
        visited points of the online mode (§5.1.2)."""
        stop = self.n_samples if stop is None else int(stop)
        start = 0 if length is None else max(0, stop - int(length))
        return IdentificationData(self.q[start:stop], self.qd[start:stop], self.u[start:stop], self.qdd[start:stop])

    def subsample(self, n: int | None) -> "IdentificationData":
        """``n`` evenly spaced samples (all if n is None or ≥ the number of samples)."""
        if n is None or n >= self.n_samples:
            return self
        if n < 1:
            raise ValueError(f"samples: expected a positive number of samples, got {n}")
        idx = np.unique(np.linspace(0, self.n_samples - 1, int(n)).round().astype(int))
        return IdentificationData(self.q[idx], self.qd[idx], self.u[idx], self.qdd[idx])

    def columns(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The data as nq × N matrices (CasADi's column-per-sample layout)."""
        return self.q.T, self.qd.T, self.u.T, self.qdd.T


class IdentificationCost:
    """C(θ) of §5.1.2/§5.2.2 for a model, a subset θ of its parameters and logged data.

    Parameters
    ----------
    model: a second-order :class:`~workbench.core.model.Model`.
    identified: names of the identified parameters θ (default: all); the others keep the
        values of ``base``.
    base: variant name or mapping giving the values of the parameters that are not identified
        (e.g. g of the robot).
    jit: ``"auto"`` (JIT-compile the swarm Function if a C compiler is found), True or False.
    """

    PARTICLE_BLOCK_MAX = 64  # swarms up to this size get the inlined, CSE-merged per-sample function

    def __init__(self, model: Model, identified: Sequence[str] | None = None,
                 base: "str | Mapping[str, float]" = "exact", jit: "bool | str" = "auto") -> None:
        if model.order != 2:
            raise ValueError(f"model: identification needs a second-order model, {model.name!r} is first order")
        names = tuple(model.parameter_names if identified is None else identified)
        unknown = [n for n in names if n not in model.parameters]
        if unknown or not names or len(set(names)) != len(names):
            raise ValueError(f"identified: expected distinct names among {list(model.parameter_names)}, got {list(names)}")
        if jit not in ("auto", True, False):
            raise ValueError(f"jit: expected 'auto', True or False, got {jit!r}")
        self.model = model
        self.names = names
        self.index = [model.parameter_names.index(n) for n in names]
        self.base = model.parameter_values(base)
        self.jit = compiler_available() if jit == "auto" else bool(jit)
        nq, n = model.nq, len(names)
        q, qd, u, qdd = (ca.SX.sym(s, nq) for s in ("q", "qd", "u", "qdd_obs"))
        theta = ca.SX.sym("theta", n)
        p_full = ca.SX(ca.DM(self.base))
        for j, i in enumerate(self.index):
            p_full[i] = theta[j]
        residual = model.forward_dynamics(q, qd, u, p_full) - qdd
        self._residual = ca.Function("qdd_residual", [q, qd, u, qdd, theta], [residual],
                                     ["q", "qd", "u", "qdd_obs", "theta"], ["r"])
        self._sample_cost = ca.Function("qdd_mismatch", [q, qd, u, qdd, theta], [ca.sum1(ca.fabs(residual))],
                                        ["q", "qd", "u", "qdd_obs", "theta"], ["cost"])
        self._swarm_cache: dict[tuple[int, int], ca.Function] = {}
        self._buffered: dict[tuple[int, int], BufferedFunction] = {}
        self._jac_cache: dict[int, ca.Function] = {}

    # ------------------------------------------------------------------ parameters
    @property
    def n(self) -> int:
        return len(self.names)

    def full_parameters(self, theta) -> np.ndarray:
        """The model's full parameter vector with θ inserted."""
        p = self.base.copy()
        p[self.index] = self.check_theta(theta)
        return p

    def check_theta(self, theta) -> np.ndarray:
        arr = np.asarray(theta, dtype=float).reshape(-1)
        if arr.size != self.n:
            raise ValueError(f"theta: expected {self.n} values ({', '.join(self.names)}), got {arr.size}")
        return arr

    def theta_of(self, values: "str | Mapping[str, float]") -> np.ndarray:
        """θ of a model variant or mapping."""
        return self.model.parameter_values(values)[self.index]

    # ------------------------------------------------------------------ functions (built once)
    def swarm_function(self, n_samples: int, n_particles: int) -> ca.Function:
        """(Q, Q̇, U, Q̈_obs [nq × N], Θ [n × P]) -> costs [1 × P], one CasADi call."""
        key = (int(n_samples), int(n_particles))
        if key not in self._swarm_cache:
            N, P = key
            if P <= self.PARTICLE_BLOCK_MAX:
                # One sample, all particles: the particle map is inlined into SX and common
                # subexpressions are merged (ca.cse), so what depends on the data only (the
                # trigonometry of q) is computed once per sample instead of once per particle.
                nq = self.model.nq
                q, qd, u, qdd = (ca.SX.sym(s, nq) for s in ("q", "qd", "u", "qdd_obs"))
                thetas = ca.SX.sym("Theta", self.n, P)
                per_particle = self._sample_cost.map("particles", "serial", P, [0, 1, 2, 3], [])
                sample = ca.Function("sample_swarm_cost", [q, qd, u, qdd, thetas],
                                     [ca.cse(per_particle(q, qd, u, qdd, thetas))])
                # samples: Θ shared (input 4), the 1 × P costs summed over the window
                swarm = sample.map("swarm_cost", "serial", N, [4], [0])
            else:  # large populations (e.g. differential evolution): nested maps, no inlining
                window = self._sample_cost.map("window_cost", "serial", N, [4], [0])
                swarm = window.map("swarm_cost", "serial", P, [0, 1, 2, 3], [])
            if self.jit:
                nq = self.model.nq
                ins = [ca.MX.sym(s, nq, N) for s in ("Q", "Qd", "U", "Qdd")] + [ca.MX.sym("Theta", self.n, P)]
                # compiled with the workbench's JIT flags and cached on disk (workbench.core.compile)
                swarm = compiled_if(ca.Function(f"swarm_cost_{N}x{P}", ins, [swarm(*ins)]), True)
            self._swarm_cache[key] = swarm
        return self._swarm_cache[key]

    def residual_function(self, n_samples: int) -> ca.Function:
        """(Q, Q̇, U, Q̈_obs, θ) -> (r = vec(q̈^pred − q̈^obs) [nq·N], ∂r/∂θ [nq·N × n]) by AD."""
        N = int(n_samples)
        if N not in self._jac_cache:
            nq = self.model.nq
            ins = [ca.MX.sym(s, nq, N) for s in ("Q", "Qd", "U", "Qdd")]
            theta = ca.MX.sym("theta", self.n)
            r = ca.vec(self._residual.map("residuals", "serial", N, [4], [])(*ins, theta))
            self._jac_cache[N] = ca.Function(f"residual_jac_{N}", ins + [theta], [r, ca.jacobian(r, theta)])
        return self._jac_cache[N]

    def _evaluate(self, cols, thetas: np.ndarray) -> np.ndarray:
        """One call of the (buffered: no per-call argument conversion) swarm Function."""
        key = (cols[0].shape[1], thetas.shape[0])
        if key not in self._buffered:
            self._buffered[key] = BufferedFunction(self.swarm_function(*key))
        return self._buffered[key](*cols, thetas.T)[0].reshape(-1).copy()

    # ------------------------------------------------------------------ evaluation
    def swarm(self, thetas: np.ndarray, data: IdentificationData) -> np.ndarray:
        """Costs of a whole swarm; ``thetas`` has one particle per row (P × n) -> (P,)."""
        th = np.asarray(thetas, dtype=float)
        if th.ndim != 2 or th.shape[1] != self.n:
            raise ValueError(f"thetas: expected shape (particles, {self.n}), got {th.shape}")
        return self._evaluate(data.columns(), th)

    def swarm_callable(self, data: IdentificationData) -> Callable[[np.ndarray], np.ndarray]:
        """A (P × n) -> (P,) callable bound to ``data`` (what the optimisers call)."""
        cols = data.columns()

        def costs(thetas: np.ndarray) -> np.ndarray:
            return self._evaluate(cols, np.atleast_2d(np.asarray(thetas, dtype=float)))

        return costs

    def __call__(self, theta, data: IdentificationData) -> float:
        """C(θ) of one parameter vector."""
        return float(self.swarm(self.check_theta(theta)[None, :], data)[0])

    def per_particle_loop(self, thetas: np.ndarray, data: IdentificationData) -> np.ndarray:
        """Reference evaluation, one sample and one particle at a time (for tests only)."""
        th = np.asarray(thetas, dtype=float)
        out = np.zeros(th.shape[0])
        for j, theta in enumerate(th):
            out[j] = sum(float(self._sample_cost(data.q[k], data.qd[k], data.u[k], data.qdd[k], theta))
                         for k in range(data.n_samples))
        return out

    def residuals(self, theta, data: IdentificationData) -> tuple[np.ndarray, np.ndarray]:
        """r(θ) (stacked q̈ mismatch, nq·N) and its exact Jacobian ∂r/∂θ (nq·N × n)."""
        r, J = self.residual_function(data.n_samples)(*data.columns(), self.check_theta(theta))
        return np.asarray(r, dtype=float).reshape(-1), np.asarray(J, dtype=float)
