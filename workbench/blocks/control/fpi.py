"""Fixed-point-iteration deformations (box *Deformation* of Fig. 3.1).

The approximate model 𝔄 and the real system 𝔈 compose the *response function*
q̈^Real = f(q̈^Def) (3.1). A deformation block iterates, one step per control cycle,

    q̈^Def(t_{n+1}) = G(q̈^Def(t_n), f(q̈^Def(t_n)), q̈^Des(t_{n+1}))

so that q̈^Def converges to the fixed point q̈_* with f(q̈_*) = q̈^Des. Every block here has the
same interface:

``reset()``                            forget the iteration (the next step starts at q̈^Def = q̈^Des, 4.2a)
``step(qdd_desired, qdd_response)``    one iteration; ``qdd_response`` is the realized acceleration
                                       caused by the *previous* deformed value (None at the first step)
``overwrite(qdd)``                     replace the stored q̈^Def (anti-windup's "clip" reading of §3.5 step 3)
``contraction_factor(jacobian)``       the linearised iteration's spectral radius for df/dq̈^Def = J;
                                       < 1 means the thesis' contraction condition holds
``signal``                             the adaptation signal of the last step (for logs/figures)

Blocks: :class:`RFPT` (3.14), :class:`Dineva` (3.20), :class:`AbstractRotation` (Algorithm 1),
:class:`ContinuousFPI` (4.2/4.4), :class:`NoDeformation` (plain CTC, q̈^Def = q̈^Des).
"""
from __future__ import annotations

import math
from typing import Callable, Sequence

import casadi as ca
import numpy as np

from workbench.core.registry import Registry

__all__ = ["Deformation", "NoDeformation", "RFPT", "Dineva", "AbstractRotation", "ContinuousFPI",
           "SIGMOIDS", "iterate_static", "DEFORMATIONS", "make_deformation"]


def _algebraic(x):
    """σ(x) = x / (1 + |x|), the sigmoid of the §3.5 limitations."""
    return x / (1.0 + np.abs(x))


SIGMOIDS: dict[str, Callable[[np.ndarray], np.ndarray]] = {"tanh": np.tanh, "algebraic": _algebraic}
_SYMBOLIC_SIGMOIDS = {"tanh": ca.tanh, "algebraic": lambda x: x / (1.0 + ca.fabs(x))}


def _sigmoid(name: str) -> Callable[[np.ndarray], np.ndarray]:
    if name not in SIGMOIDS:
        raise ValueError(f"sigmoid: expected one of {sorted(SIGMOIDS)}, got {name!r}")
    return SIGMOIDS[name]


def _finite(name: str, value) -> float:
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name}: must be finite, got {value}")
    return value


def _vec(name: str, value) -> np.ndarray:
    arr = np.asarray(value, dtype=float).reshape(-1)
    return arr


#: name → deformation class (``make_deformation(NAME, **params)``); the blocks of this module.
DEFORMATIONS: Registry[type] = Registry("deformation", home=__name__)


class Deformation:
    """Base class: stores q̈^Def and implements the first step (4.2a) and :meth:`overwrite`."""

    name = "deformation"

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self.qdd_deformed: np.ndarray | None = None
        self.signal = 0.0

    def overwrite(self, qdd: Sequence[float]) -> None:
        self.qdd_deformed = _vec("qdd", qdd).copy()

    def step(self, qdd_desired: Sequence[float], qdd_response: Sequence[float] | None = None) -> np.ndarray:
        des = _vec("qdd_desired", qdd_desired)
        if self.qdd_deformed is None or qdd_response is None:
            self.qdd_deformed = des.copy()  # (4.2a): q̈^Def(0) = q̈^Des(0)
            self.signal = 0.0
            return self.qdd_deformed.copy()
        resp = _vec("qdd_response", qdd_response)
        if resp.shape != des.shape or self.qdd_deformed.shape != des.shape:
            raise ValueError(f"qdd_response: expected {des.size} values like qdd_desired, got {resp.size}")
        self.qdd_deformed = self._update(self.qdd_deformed, resp, des)
        return self.qdd_deformed.copy()

    def _update(self, prev: np.ndarray, response: np.ndarray, desired: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def symbolic_step(self, qdd_desired, qdd_response, prev, started):
        """:meth:`step` as CasADi expressions for a compiled control cycle
        (:mod:`workbench.loop.compiled`): ``prev`` is the stored q̈^Def, ``started`` 1 where a
        previous value *and* a response exist (0: the first step 4.2a, q̈^Def = q̈^Des).
        Returns (q̈^Def⁺, adaptation signal)."""
        new, signal = self._symbolic_update(prev, qdd_response, qdd_desired)
        return ca.if_else(started, new, qdd_desired), ca.if_else(started, signal, 0.0)

    def _symbolic_update(self, prev, response, desired):
        raise NotImplementedError(f"{type(self).__name__}: no symbolic form, the compiled control cycle "
                                  f"does not support this deformation")

    def contraction_factor(self, jacobian) -> float:
        """Spectral radius of the linearised iteration at the fixed point for df/dq̈^Def = J."""
        raise NotImplementedError

    def config(self) -> dict:
        return {"type": self.name}


@DEFORMATIONS.register("none")
class NoDeformation(Deformation):
    """Non-adaptive computed torque control: q̈^Def = q̈^Des (no iteration)."""

    name = "none"

    def _update(self, prev, response, desired):
        return desired.copy()

    def _symbolic_update(self, prev, response, desired):
        return desired, type(desired)(0.0)  # SX or MX, like the inputs

    def contraction_factor(self, jacobian) -> float:
        return 0.0


@DEFORMATIONS.register("rfpt")
class RFPT(Deformation):
    """Robust Fixed Point Transformation, eq. (3.14), element-wise:

        q̈^Def⁺ = (K_c + q̈^Def)·[1 + B_c·σ(A_c·(f(q̈^Def) − q̈^Des))] − K_c

    K_c [m/s²] ≫ |q̈^Def|, B_c = ±1, A_c small; σ = tanh (default) or the algebraic sigmoid.
    Locally (3.16): dq̈^Def⁺/dq̈^Def = 1 + (K_c + q̈^Def)·A_c·B_c·σ'(0)·f'.
    """

    name = "rfpt"

    def __init__(self, K_c: float, B_c: float, A_c: float, sigmoid: str = "tanh") -> None:
        self.K_c, self.B_c, self.A_c = _finite("K_c", K_c), _finite("B_c", B_c), _finite("A_c", A_c)
        if self.K_c == 0:
            raise ValueError("K_c: must be non-zero")
        self.sigmoid_name, self.sigma = sigmoid, _sigmoid(sigmoid)
        super().__init__()

    def _update(self, prev, response, desired):
        new = (self.K_c + prev) * (1.0 + self.B_c * self.sigma(self.A_c * (response - desired))) - self.K_c
        self.signal = float(np.max(np.abs(new - desired)))
        return new

    def _symbolic_update(self, prev, response, desired):
        new = (self.K_c + prev) * (1.0 + self.B_c * _SYMBOLIC_SIGMOIDS[self.sigmoid_name](self.A_c * (response - desired))) - self.K_c
        return new, ca.mmax(ca.fabs(new - desired))

    def contraction_factor(self, jacobian) -> float:
        J = np.atleast_2d(np.asarray(jacobian, float))
        q_def = 0.0 if self.qdd_deformed is None else self.qdd_deformed
        G = np.eye(J.shape[0]) + np.diag(np.broadcast_to((self.K_c + q_def) * self.A_c * self.B_c, (J.shape[0],))) @ J
        return float(np.max(np.abs(np.linalg.eigvals(G))))

    def config(self) -> dict:
        return {"type": self.name, "K_c": self.K_c, "B_c": self.B_c, "A_c": self.A_c, "sigmoid": self.sigmoid_name}


@DEFORMATIONS.register("dineva")
class Dineva(Deformation):
    """Dineva's multivariable fixed point transformation, eq. (3.20):

        h = f(r) − r^Des,  e = h/‖h‖,  r⁺ = [F(A‖h‖ + x_*) − x_*]·e + r

    with F(x) = slope·x + D (thesis: slope 0.5) whose fixed point is x_* = D/(1 − slope).
    For this affine F the bracket is slope·A·‖h‖, so r⁺ = r + slope·A·h (3.21); the linearised
    iteration is I + F'(x_*)·A·∂f/∂r (3.25). Convergence needs F'(x_*)·A·f' ∈ (−2, 0).
    """

    name = "dineva"

    def __init__(self, A: float, D: float, slope: float = 0.5) -> None:
        self.A, self.D, self.slope = _finite("A", A), _finite("D", D), _finite("slope", slope)
        if self.slope == 1.0:
            raise ValueError("slope: F(x) = slope·x + D needs slope != 1 to have a fixed point")
        self.x_star = self.D / (1.0 - self.slope)
        super().__init__()

    def F(self, x):
        return self.slope * x + self.D

    def _update(self, prev, response, desired):
        h = response - desired
        norm = float(np.linalg.norm(h))
        self.signal = norm
        if norm == 0.0:
            return prev.copy()  # h = 0 is the fixed point: r⁺ = r
        return (self.F(self.A * norm + self.x_star) - self.x_star) * (h / norm) + prev

    def _symbolic_update(self, prev, response, desired):
        h = response - desired
        norm = ca.norm_2(h)
        moved = (self.F(self.A * norm + self.x_star) - self.x_star) * (h / ca.if_else(norm == 0, 1.0, norm)) + prev
        return ca.if_else(norm == 0, prev, moved), norm

    def contraction_factor(self, jacobian) -> float:
        J = np.atleast_2d(np.asarray(jacobian, float))
        G = np.eye(J.shape[0]) + self.slope * self.A * J
        return float(np.max(np.abs(np.linalg.eigvals(G))))

    def config(self) -> dict:
        return {"type": self.name, "A": self.A, "D": self.D, "slope": self.slope}


@DEFORMATIONS.register("abstract-rotation")
class AbstractRotation(Deformation):
    """Abstract-rotation fixed point transformation, Algorithm 1 (§5.2; [92]), for n joints.

    The desired A, the previous response B and the previous deformed value C are augmented by
    one component √|R_a² − ‖·‖²| so that ‖A‖ = ‖B‖ = ‖C‖ = R_a; the rotation O that turns B
    towards A by λ_a·φ (generalised Rodrigues formula) is applied to C, and the result is
    moderated: q̈^Def⁺ = q̈_max·tanh((O·C)[1:n]/q̈_max).

    Readings: ``perp="orthogonal"`` (default) uses A⊥B = A − (BᵀA)B/R_a², the component of A
    orthogonal to B that a rotation generator needs; ``perp="as-printed"`` uses the printed
    A − (BᵀB)B/R_a² (= A − B, not orthogonal to B). ε is not given in the thesis (default 1e-10).
    For R_a ≫ |q̈| the iteration behaves like q̈^Def⁺ ≈ q̈^Def + λ_a(q̈^Des − f(q̈^Def)), i.e. (3.7)
    with α = λ_a, which is what :meth:`contraction_factor` linearises.
    ``signal`` is the rotation angle φ [rad] (the "adaptive abstract rotation" of Fig. 3.20).
    """

    name = "abstract-rotation"

    def __init__(self, R_a: float, lambda_a: float = 1.0, eps: float = 1e-10, qdd_max: float = 1e4,
                 perp: str = "orthogonal") -> None:
        self.R_a = _finite("R_a", R_a)
        self.lambda_a = _finite("lambda_a", lambda_a)
        self.eps = _finite("eps", eps)
        self.qdd_max = _finite("qdd_max", qdd_max)
        if self.R_a <= 0 or self.qdd_max <= 0:
            raise ValueError("R_a, qdd_max: must be > 0")
        if not 0 < self.lambda_a <= 1:
            raise ValueError(f"lambda_a: must lie in ]0, 1], got {lambda_a}")
        if not 0 < self.eps < 1:
            raise ValueError(f"eps: must satisfy 0 < eps << 1, got {eps}")
        if perp not in ("orthogonal", "as-printed"):
            raise ValueError(f"perp: expected 'orthogonal' or 'as-printed', got {perp!r}")
        self.perp = perp
        super().__init__()

    def _augment(self, v: np.ndarray) -> np.ndarray:
        return np.append(v, math.sqrt(abs(self.R_a**2 - float(v @ v))))

    def _update(self, prev, response, desired):
        R2 = self.R_a**2
        A, B, C = self._augment(desired), self._augment(response), self._augment(prev)
        if self.perp == "orthogonal":
            AperpB = A - (B @ A) * B / R2
        else:
            AperpB = A - (B @ B) * B / R2
        norm = math.sqrt(abs(float(AperpB @ AperpB)))
        e_alpha = AperpB / abs(self.eps + norm)
        e_beta = B / self.R_a
        phi = math.asin(min(1.0, norm / self.R_a))
        self.signal = phi
        gen = np.outer(e_alpha, e_beta) - np.outer(e_beta, e_alpha)
        a = self.lambda_a * phi
        O = np.eye(A.size) + math.sin(a) * gen + (gen @ gen) * (1.0 - math.cos(a))  # Rodrigues formula
        transformed = O @ C
        return self.qdd_max * np.tanh(transformed[:-1] / self.qdd_max)

    def _symbolic_update(self, prev, response, desired):
        R2 = self.R_a**2

        def augment(v):
            return ca.vertcat(v, ca.sqrt(ca.fabs(R2 - ca.dot(v, v))))
        A, B, C = augment(desired), augment(response), augment(prev)
        AperpB = A - (ca.dot(B, A) if self.perp == "orthogonal" else ca.dot(B, B)) * B / R2
        norm = ca.sqrt(ca.fabs(ca.dot(AperpB, AperpB)))
        e_alpha, e_beta = AperpB / ca.fabs(self.eps + norm), B / self.R_a
        phi = ca.asin(ca.fmin(1.0, norm / self.R_a))
        gen = ca.mtimes(e_alpha, e_beta.T) - ca.mtimes(e_beta, e_alpha.T)
        a = self.lambda_a * phi
        # O·C without forming O: C + sin(a)·gen·C + (1 − cos a)·gen·(gen·C)   (Rodrigues formula)
        gC = ca.mtimes(gen, C)
        transformed = C + ca.sin(a) * gC + (1.0 - ca.cos(a)) * ca.mtimes(gen, gC)
        n = prev.shape[0]
        return self.qdd_max * ca.tanh(transformed[:n] / self.qdd_max), phi

    def contraction_factor(self, jacobian) -> float:
        J = np.atleast_2d(np.asarray(jacobian, float))
        G = np.eye(J.shape[0]) - self.lambda_a * J
        return float(np.max(np.abs(np.linalg.eigvals(G))))

    def config(self) -> dict:
        return {"type": self.name, "R_a": self.R_a, "lambda_a": self.lambda_a, "eps": self.eps,
                "qdd_max": self.qdd_max, "perp": self.perp}


@DEFORMATIONS.register("continuous")
class ContinuousFPI(Deformation):
    """Continuous-time fixed point iteration, eqs. (4.2)/(4.4):

        q̈^Def(i+1) = q̈^Def(i) + (Δt/τ)·A·σ((f(q̈^Def(i)) − q̈^Des)/w)

    With τ = Δt (thesis §4.4/§4.5) this is (4.2b). Linearised (4.3c): 1 + (Δt/τ)(A/w)σ'(0)f'.
    """

    name = "continuous"

    def __init__(self, A: float, w: float, tau: float, dt: float | None = None, sigmoid: str = "tanh") -> None:
        self.A, self.w, self.tau = _finite("A", A), _finite("w", w), _finite("tau", tau)
        if self.w == 0 or self.tau <= 0:
            raise ValueError("w: must be non-zero; tau: must be > 0")
        self.dt = self.tau if dt is None else _finite("dt", dt)
        if self.dt <= 0:
            raise ValueError(f"dt: must be > 0, got {dt}")
        self.sigmoid_name, self.sigma = sigmoid, _sigmoid(sigmoid)
        super().__init__()

    def _update(self, prev, response, desired):
        delta = (self.dt / self.tau) * self.A * self.sigma((response - desired) / self.w)
        self.signal = float(np.max(np.abs(delta)))
        return prev + delta

    def contraction_factor(self, jacobian) -> float:
        J = np.atleast_2d(np.asarray(jacobian, float))
        G = np.eye(J.shape[0]) + (self.dt / self.tau) * (self.A / self.w) * J
        return float(np.max(np.abs(np.linalg.eigvals(G))))

    def config(self) -> dict:
        return {"type": self.name, "A": self.A, "w": self.w, "tau": self.tau, "dt": self.dt, "sigmoid": self.sigmoid_name}


def iterate_static(deformation: Deformation, response: Callable[[np.ndarray], np.ndarray], qdd_desired,
                   iterations: int = 200, tol: float = 1e-8, blow_up: float = 1e12) -> dict:
    """Run a deformation on a *static* response function f (eq. 3.1 frozen in time).

    Returns {"converged", "diverged", "iterations", "error" (‖f(q̈^Def) − q̈^Des‖ per iteration),
    "qdd_deformed"}. Diverged: the error grew beyond ``blow_up`` or became non-finite.
    """
    des = _vec("qdd_desired", qdd_desired)
    deformation.reset()
    x = deformation.step(des, None)
    errors = []
    status = "max_iter"
    for i in range(int(iterations)):
        r = np.asarray(response(x), float).reshape(-1)
        err = float(np.linalg.norm(r - des))
        errors.append(err)
        if not math.isfinite(err) or err > blow_up:
            status = "diverged"
            break
        if err <= tol * (1 + float(np.linalg.norm(des))):
            status = "converged"
            break
        x = deformation.step(des, r)
    return {"converged": status == "converged", "diverged": status == "diverged" or
            (status == "max_iter" and len(errors) > 1 and errors[-1] > errors[0]),
            "status": status, "iterations": len(errors), "error": np.array(errors), "qdd_deformed": x}


def make_deformation(kind: str, **params) -> Deformation:
    """A deformation of :data:`DEFORMATIONS` by name: none | rfpt | dineva | abstract-rotation |
    continuous."""
    if kind not in DEFORMATIONS:
        raise ValueError(f"deformation: expected one of {sorted(DEFORMATIONS.names())}, got {kind!r}")
    return DEFORMATIONS.get(kind)(**params)
