"""Serial kinematic chains from data: axes, shifts, joint types and a TCP vector (thesis §2.2.1).

A chain of n joints is given by
  * the unit joint axes e^(i) in the home position, the columns of E (eq. 2.15),
  * the shifts L^(i), the columns of R (eq. 2.16),
  * the joint types, "r" (rotational) or "s" (shifting / prismatic),
  * the homogeneous TCP vector r̃ in the frame of the last joint (r̃ = [1, 0, 0, 1] for the arm).

Homogeneous matrices
  rotational (2.7): H^(i) = [[O(ξ_i, e^(i)), L^(i)], [0ᵀ, 1]],
  shifting   (2.9): H^(i) = [[I, ξ_i e^(i) + L^(i)], [0ᵀ, 1]],
with the Rodrigues formula (2.8)/(3.37) O = I + sin ξ·𝒢 + (1 − cos ξ)·𝒢², 𝒢 the skew generator
of e. The pose is T(ξ) = H^(1)···H^(n); the TCP is r = (T r̃)[0:3], the tool orientation O = T[0:3, 0:3].

Reading (stated): the generator in (2.7) is printed with last row [e2, e1, 0], which is not
skew-symmetric; (3.37) prints the correct [−e2, e1, 0], which is used here.

Jacobians, both by CasADi AD (never finite differences):
  * ``jacobian`` — the 6-row Jacobian of (2.10)/(2.11): column i holds the independent entries
    [G12, G13, G23, G14, G24, G34] of G^(i) = (∂T/∂ξ_i)·T⁻¹ (the twist of the tool at the
    identity, eq. 2.6), so that [ṙ; 0] = (Σ ξ̇_i G^(i)) [r; 1];
  * ``task_jacobian`` — ∂F/∂ξ of the model function F of (3.37),
    F = [O^A_12, O^A_13, O^A_23, r1, r2, r3] with O^A = (O − Oᵀ)/2.

Singularity indicators: Yoshikawa's manipulability √det(J Jᵀ) and the smallest singular value of
the (2.11) Jacobian. (√det(JJᵀ) is the same for the (ω, ṙ_TCP) Jacobian: the change of the
6-vector is block-triangular with unit determinant up to a signed permutation.)
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import casadi as ca
import numpy as np

from workbench.core.boundary.validation import finite_vector

__all__ = ["skew", "rodrigues", "homogeneous", "SerialChain", "orientation_error", "twist_to_goal",
           "twist_vector", "skew_part_components"]

# (row, col) 0-based of the six independent entries of G in (2.11): G12, G13, G23, G14, G24, G34.
TWIST_ENTRIES = ((0, 1), (0, 2), (1, 2), (0, 3), (1, 3), (2, 3))


def skew(e) -> ca.SX:
    """The rotation generator 𝒢 = [[0, −e3, e2], [e3, 0, −e1], [−e2, e1, 0]] (eq. 3.37)."""
    return ca.vertcat(ca.horzcat(0, -e[2], e[1]), ca.horzcat(e[2], 0, -e[0]), ca.horzcat(-e[1], e[0], 0))


def rodrigues(angle, e) -> ca.SX:
    """Rodrigues formula (2.8): O = I + sin ξ·𝒢 + (1 − cos ξ)·𝒢² for a unit axis e."""
    G = skew(e)
    return ca.SX.eye(3) + ca.sin(angle) * G + (1 - ca.cos(angle)) * ca.mtimes(G, G)


def homogeneous(xi, e, shift, joint_type: str) -> ca.SX:
    """H^(i)(ξ_i, e^(i), L^(i)): (2.7) for a rotational joint "r", (2.9) for a shifting joint "s"."""
    shift = ca.SX(ca.DM(np.asarray(shift, float).reshape(3, 1)))
    e_num = np.asarray(e, float).reshape(3)
    if joint_type == "r":
        O, p = rodrigues(xi, ca.SX(ca.DM(e_num))), shift
    elif joint_type == "s":
        O, p = ca.SX.eye(3), xi * ca.SX(ca.DM(e_num)) + shift
    else:
        raise ValueError(f"joint_types: expected 'r' or 's', got {joint_type!r}")
    return ca.vertcat(ca.horzcat(O, p), ca.horzcat(ca.SX.zeros(1, 3), ca.SX(1)))


def skew_part_components(M) -> list:
    """[A12, A13, A23] of the skew-symmetric part A = (M − Mᵀ)/2 (eqs. 2.14, 3.37)."""
    return [(M[0, 1] - M[1, 0]) / 2, (M[0, 2] - M[2, 0]) / 2, (M[1, 2] - M[2, 1]) / 2]


def orientation_error(O_goal: np.ndarray, O_act: np.ndarray) -> np.ndarray:
    """Eq. (2.14): [O^goal − O^act]·O^act⁻¹ ≅ 𝒢ξ; returns the three independent entries
    (12, 13, 23) of its skew-symmetric part (for a small rotation ≈ angle × (−e3, e2, −e1))."""
    O_goal, O_act = np.asarray(O_goal, float), np.asarray(O_act, float)
    M = (O_goal - O_act) @ O_act.T  # O^act is orthogonal: O⁻¹ = Oᵀ
    return np.array([(M[0, 1] - M[1, 0]) / 2, (M[0, 2] - M[2, 0]) / 2, (M[1, 2] - M[2, 1]) / 2])


def twist_vector(omega_entries: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Stack [G12, G13, G23] and [G14, G24, G34] into the 6-vector ẋ of (2.11)."""
    return np.concatenate([np.asarray(omega_entries, float).reshape(3), np.asarray(v, float).reshape(3)])


def twist_to_goal(r_act, O_act, r_goal, O_goal, dt: float) -> np.ndarray:
    """The (2.11) 6-vector ẋ that moves the tool from (r_act, O_act) to (r_goal, O_goal) in dt
    to first order: Ω·dt = skew part of [O^goal − O^act]O^actᵀ (2.14), and, from (2.6),
    [ṙ; 0] = G[r; 1] ⇒ G_{1:3,4} = ṙ − Ω r with ṙ = (r_goal − r_act)/dt."""
    r_act, r_goal = np.asarray(r_act, float).reshape(3), np.asarray(r_goal, float).reshape(3)
    a12, a13, a23 = orientation_error(O_goal, O_act) / dt
    Omega = np.array([[0.0, a12, a13], [-a12, 0.0, a23], [-a13, -a23, 0.0]])
    rdot = (r_goal - r_act) / dt
    return twist_vector([a12, a13, a23], rdot - Omega @ r_act)


@dataclass
class SerialChain:
    """An open serial kinematic chain given by data (§2.2.1, Fig. 2.9/2.10).

    axes: E, 3 × n, unit joint axes in the home position (eq. 2.15).
    shifts: R, 3 × n, the shift vectors L^(i) (eq. 2.16).
    joint_types: n letters, "r" rotational or "s" shifting, e.g. "rrrsrrr".
    tcp: homogeneous TCP vector r̃ (4 values, last one 1) in the last joint's frame.
    """

    axes: np.ndarray
    shifts: np.ndarray
    joint_types: str
    tcp: Sequence[float] = (1.0, 0.0, 0.0, 1.0)
    name: str = "chain"  # a valid CasADi name: letters, digits, single underscores
    _functions: dict = field(default_factory=dict, init=False, repr=False)

    def __post_init__(self) -> None:
        E = np.asarray(self.axes, dtype=float)
        R = np.asarray(self.shifts, dtype=float)
        if E.ndim != 2 or E.shape[0] != 3:
            raise ValueError(f"axes: expected a 3 × n matrix of unit axes (eq. 2.15), got shape {E.shape}")
        n = E.shape[1]
        if R.shape != (3, n):
            raise ValueError(f"shifts: expected shape (3, {n}) like the axes (eq. 2.16), got {R.shape}")
        if not (np.all(np.isfinite(E)) and np.all(np.isfinite(R))):
            raise ValueError("axes/shifts: values must be finite")
        norms = np.linalg.norm(E, axis=0)
        if np.any(np.abs(norms - 1) > 1e-9):
            raise ValueError(f"axes: every column must be a unit vector, got norms {norms}")
        types = str(self.joint_types).lower()
        if len(types) != n or set(types) - {"r", "s"}:
            raise ValueError(f"joint_types: expected {n} letters 'r'/'s', got {self.joint_types!r}")
        tcp = np.asarray(self.tcp, dtype=float).reshape(-1)
        if tcp.size != 4 or not np.all(np.isfinite(tcp)) or tcp[3] != 1:
            raise ValueError(f"tcp: expected homogeneous coordinates [x, y, z, 1], got {self.tcp!r}")
        self.axes, self.shifts, self.joint_types, self.tcp = E, R, types, tcp
        self._build()

    @property
    def n(self) -> int:
        return self.axes.shape[1]

    # ------------------------------------------------------------------ symbolic, built once
    def _build(self) -> None:
        q = ca.SX.sym("q", self.n)
        T = ca.SX.eye(4)
        for i in range(self.n):
            T = ca.mtimes(T, homogeneous(q[i], self.axes[:, i], self.shifts[:, i], self.joint_types[i]))
        r = ca.mtimes(T, ca.DM(self.tcp))[:3]
        O = T[:3, :3]
        F = ca.vertcat(*skew_part_components(O), r)
        # G^(i) = (∂T/∂ξ_i) T⁻¹, with T⁻¹ = [[Oᵀ, −Oᵀp], [0, 1]] (T is a rigid motion).
        p = T[:3, 3]
        T_inv = ca.vertcat(ca.horzcat(O.T, -ca.mtimes(O.T, p)), ca.horzcat(ca.SX.zeros(1, 3), ca.SX(1)))
        dT = ca.jacobian(ca.vec(T), q)  # 16 × n, column-major vec
        cols = []
        for i in range(self.n):
            Gi = ca.mtimes(ca.reshape(dT[:, i], 4, 4), T_inv)
            cols.append(ca.vertcat(*[Gi[a, b] for a, b in TWIST_ENTRIES]))
        J = ca.horzcat(*cols)
        f = self._functions
        f["T"] = ca.Function(f"{self.name}_T", [q], [T], ["q"], ["T"])
        f["pose"] = ca.Function(f"{self.name}_pose", [q], [r, O], ["q"], ["r", "O"])
        f["F"] = ca.Function(f"{self.name}_F", [q], [F], ["q"], ["F"])
        f["J"] = ca.Function(f"{self.name}_J", [q], [J], ["q"], ["J"])
        f["J_task"] = ca.Function(f"{self.name}_J_task", [q], [ca.jacobian(F, q)], ["q"], ["J_task"])

    @property
    def transform_function(self) -> ca.Function:
        """q → T(q) = H^(1)···H^(n) (4 × 4)."""
        return self._functions["T"]

    @property
    def pose_function(self) -> ca.Function:
        """q → (r, O): TCP position (3) and tool orientation (3 × 3)."""
        return self._functions["pose"]

    @property
    def model_function(self) -> ca.Function:
        """q → F(q) = [O^A_12, O^A_13, O^A_23, r1, r2, r3] (eq. 3.37); symbolic or numeric."""
        return self._functions["F"]

    @property
    def jacobian_function(self) -> ca.Function:
        """q → J (6 × n) of (2.11); ẋ = J(q)ξ̇ with ẋ = [G12, G13, G23, G14, G24, G34]."""
        return self._functions["J"]

    @property
    def task_jacobian_function(self) -> ca.Function:
        """q → ∂F/∂q (6 × n), F of (3.37)."""
        return self._functions["J_task"]

    # ------------------------------------------------------------------ numeric helpers
    def check_q(self, q, what: str = "q") -> np.ndarray:
        return finite_vector(what, q, self.n, "joint coordinates")

    def pose(self, q) -> tuple[np.ndarray, np.ndarray]:
        r, O = self.pose_function(self.check_q(q))
        return np.asarray(r).reshape(3), np.asarray(O)

    def position(self, q) -> np.ndarray:
        return self.pose(q)[0]

    def forward(self, q) -> np.ndarray:
        """F(q) of (3.37) as a 6-vector."""
        return np.asarray(self.model_function(self.check_q(q))).reshape(-1)

    def jacobian(self, q) -> np.ndarray:
        """The 6 × n Jacobian of (2.11)."""
        return np.asarray(self.jacobian_function(self.check_q(q)))

    def task_jacobian(self, q) -> np.ndarray:
        return np.asarray(self.task_jacobian_function(self.check_q(q)))

    def twist(self, q, qdot) -> np.ndarray:
        """ẋ = J(q)ξ̇ (2.11)."""
        return self.jacobian(q) @ np.asarray(qdot, float).reshape(-1)

    def tcp_velocity(self, q, qdot) -> np.ndarray:
        """ṙ of the TCP from (2.6): [ṙ; 0] = G[r; 1], G = Σ ξ̇_i G^(i)."""
        x = self.twist(q, qdot)
        a12, a13, a23 = x[:3]
        Omega = np.array([[0.0, a12, a13], [-a12, 0.0, a23], [-a13, -a23, 0.0]])
        return Omega @ self.position(q) + x[3:]

    def manipulability(self, q) -> float:
        """Yoshikawa's measure √det(J Jᵀ) of the (2.11) Jacobian (0 at a singularity)."""
        J = self.jacobian(q)
        return float(np.sqrt(max(np.linalg.det(J @ J.T), 0.0)))

    def smallest_singular_value(self, q) -> float:
        """σ_min of the (2.11) Jacobian (0 at a singularity)."""
        return float(np.linalg.svd(self.jacobian(q), compute_uv=False)[-1])
