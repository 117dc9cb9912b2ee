"""The cost-shape library as CasADi expressions (thesis eqs. 3.29, 3.31 and §2.2.2).

Every shape works element-wise on a CasADi expression ``x`` and returns the *sum* over its
elements, so ``tracking_power(q_ref - q, ...)`` is the joint sum Σ_j Φ_j of the thesis.

Smoothing of |x|
----------------
The shapes are powers of |x|. Where smooth derivatives are needed (every solver here uses
exact gradients and Hessians), ``|z|^P`` of the *normalised* variable ``z = x/Δ`` is computed
as

    abs_power(z, P) = (z² + ε²)^(P/2) − ε^P,       ε = SMOOTHING = 1e-6 by default,

which equals |z|^P to within ε² P/2·|z|^(P−2) away from 0, is exactly 0 at z = 0, and is C∞.
For P ≥ 2 this changes nothing measurable; for P = 1 (the §3.3.1 force penalty) it rounds
the kink of |F| over |F| ≲ εΔ. The choice lives in the problem, so every formulation and solver
of a comparison sees the same function. Pass ``smoothing=0`` for the exact (x²)^(P/2).

The piecewise shape (3.29) switches between z² and |z|^P at |z| = 1 with ``if_else``: the value
is continuous, the slope jumps from 2 to P there (exactly as published).
"""
from __future__ import annotations

import casadi as ca

__all__ = [
    "SMOOTHING",
    "abs_power",
    "quadratic",
    "power",
    "quadratic_inside_power_outside",
    "tolerant",
    "dead_zone",
]

SMOOTHING = 1e-6


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not value > 0:
        raise ValueError(f"{name}: must be > 0, got {value}")
    return value


def abs_power(z, exponent: float, smoothing: float = SMOOTHING):
    """Smoothed |z|^P = (z² + ε²)^(P/2) − ε^P, element-wise (see the module docstring)."""
    exponent = _positive("exponent", exponent)
    if smoothing == 0:
        return _power(z * z, exponent / 2)
    return _power(z * z + smoothing**2, exponent / 2) - smoothing**exponent


def _power(y, h: float):
    """y^h for y ≥ 0. A half-integer h = k + ½ (P = 3 of eq. 3.29) as y^k·√y: CasADi emits C's
    pow() for a non-integer constant exponent — tens of cycles where √ is one instruction — and
    differentiates √ into √ and divisions (integer h it already writes as products)."""
    k, half = divmod(2 * h, 2)  # 2h = 2k + half
    if half == 1:
        return y ** int(k) * ca.sqrt(y) if k else ca.sqrt(y)
    return y ** h


def quadratic(x, scale: float = 1.0, weight: float = 1.0):
    """C·Σ (x/Δ)²."""
    z = x / _positive("scale", scale)
    return weight * ca.sum1(ca.vec(z * z))


def power(x, scale: float = 1.0, exponent: float = 2.0, weight: float = 1.0, smoothing: float = SMOOTHING):
    """C·Σ |x/Δ|^P (the force term Φ^F of eq. 3.29 with C_F, ΔF, P_F)."""
    z = x / _positive("scale", scale)
    return weight * ca.sum1(ca.vec(abs_power(z, exponent, smoothing)))


def quadratic_inside_power_outside(x, scale: float, exponent: float, weight: float = 1.0,
                                   smoothing: float = SMOOTHING):
    """Eq. (3.29), Φ^q: C·|x/Δ|² where |x/Δ| ≤ 1 and C·|x/Δ|^P outside (C_q, Δq, P_q)."""
    z = x / _positive("scale", scale)
    inside = z * z
    outside = abs_power(z, exponent, smoothing)
    return weight * ca.sum1(ca.vec(ca.if_else(z * z > 1, outside, inside)))


def tolerant(x, delta_small: float, delta_large: float, exponent: float, weight: float = 1.0,
             smoothing: float = SMOOTHING):
    """Eq. (3.31), Φ^q: C·|x/δ|^(p+1) / (1 + |x/Δ|^p) — flat (tolerant) for |x| ≪ Δ,
    asymptotically linear for |x| ≫ Δ."""
    a = abs_power(x / _positive("delta_small", delta_small), exponent + 1, smoothing)
    b = abs_power(x / _positive("delta_large", delta_large), exponent, smoothing)
    return weight * ca.sum1(ca.vec(a / (1 + b)))


def dead_zone(u, half_width: float, exponent: float, weight: float = 1.0, smoothing: float = SMOOTHING):
    """Eq. (3.31), Φ^F: C_u·|F − Δ_u|^p_u above Δ_u, 0 inside [−Δ_u, Δ_u], C_u·|F + Δ_u|^p_u below.

    Written as C_u·max(|F| − Δ_u, 0)^p_u. For p_u ≥ 2 it is C¹ at the band edges; for
    1 < p_u < 2 the slope is continuous but the curvature is not.
    """
    if half_width < 0:
        raise ValueError(f"half_width: must be >= 0, got {half_width}")
    excess = ca.fmax(ca.fabs(u) - half_width, 0)
    return weight * ca.sum1(ca.vec(abs_power(excess, exponent, 0.0 if exponent >= 2 else smoothing)))
