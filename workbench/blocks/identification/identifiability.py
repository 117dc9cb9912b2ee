"""Identifiability of the parameters from a window of data (thesis §5.1.2: which parameter combinations the data determine).

At a parameter point θ* (the optimum, or the truth on synthetic data) the residual
r(θ) = vec(q̈^pred − q̈^obs) is linearised in the *log*-parameters, J = ∂r/∂log θ =
(∂r/∂θ)·diag(θ) (exact CasADi Jacobian). Its SVD J = U Σ Vᵀ says which combinations the data
determine: a right singular vector v with singular value σ is the direction
log θ + ε v, i.e. the power product Π θ_i^{v_i}; a σ small relative to σ_max means that
product (a ratio such as k/m) leaves q̈ almost unchanged and cannot be recovered.

Optionally the sensitivities are also given in named combinations φ = T log θ (for the van
der Pol oscillator k/m, b/m, a²b/m and 1/m, §5.1.1): J_φ = J T⁻¹ column norms.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from workbench.blocks.identification.cost import IdentificationCost, IdentificationData

__all__ = ["IdentifiabilityReport", "identifiability"]


@dataclass
class IdentifiabilityReport:
    names: tuple[str, ...]
    singular_values: np.ndarray          # σ_1 ≥ … ≥ σ_n of ∂r/∂log θ
    directions: np.ndarray               # rows: right singular vectors v_j in log-parameter space
    relative: np.ndarray                 # σ_j / σ_1
    rank: int                            # number of σ_j / σ_1 above ``rtol``
    rtol: float
    n_samples: int
    parameter_sensitivity: dict[str, float]   # ‖∂r/∂log θ_i‖
    combination_sensitivity: dict[str, float] = field(default_factory=dict)

    def combination_text(self, j: int, threshold: float = 0.05) -> str:
        """The j-th direction as a power product, e.g. ``k^+0.71 · m^-0.71``."""
        v = self.directions[j]
        v = v * np.sign(v[np.argmax(np.abs(v))])
        terms = [f"{n}^{c:+.2f}" for n, c in zip(self.names, v) if abs(c) >= threshold]
        return " · ".join(terms) if terms else "(none)"

    def as_dict(self) -> dict:
        return {"names": list(self.names), "singular_values": self.singular_values.tolist(),
                "relative_singular_values": self.relative.tolist(), "rank": self.rank, "rtol": self.rtol,
                "n_samples": self.n_samples,
                "directions": [dict(zip(self.names, d.tolist())) for d in self.directions],
                "directions_text": [self.combination_text(j) for j in range(len(self.names))],
                "parameter_sensitivity": self.parameter_sensitivity,
                "combination_sensitivity": self.combination_sensitivity}

    def text(self) -> str:
        lines = [f"identifiability over {self.n_samples} samples: numerical rank {self.rank} of {len(self.names)} "
                 f"(σ_j/σ_1 > {self.rtol:g})",
                 "  σ_j/σ_1      direction in log-parameters (power product)"]
        for j in range(len(self.names)):
            lines.append(f"  {self.relative[j]:10.3e}   {self.combination_text(j)}")
        lines.append("  ‖∂r/∂log θ_i‖: " + ", ".join(f"{k}={v:.3g}" for k, v in self.parameter_sensitivity.items()))
        if self.combination_sensitivity:
            lines.append("  ‖∂r/∂log φ‖ for the combinations: "
                         + ", ".join(f"{k}={v:.3g}" for k, v in self.combination_sensitivity.items()))
        return "\n".join(lines)


def identifiability(cost: IdentificationCost, theta: Sequence[float], data: IdentificationData,
                    rtol: float = 1e-3, combinations: Mapping[str, Sequence[float]] | None = None) -> IdentifiabilityReport:
    """SVD of ∂r/∂log θ at ``theta`` (all θ_i must be positive) over ``data``.

    ``combinations``: name -> exponents over ``cost.names`` (a square, invertible set), e.g.
    {"k/m": (1, -1, 0, 0), …}; their sensitivities ‖∂r/∂log φ_j‖ are reported too.
    """
    th = cost.check_theta(theta)
    if np.any(th <= 0):
        raise ValueError(f"theta: log-parameters need positive values, got {dict(zip(cost.names, th))}")
    if not 0 < rtol < 1:
        raise ValueError(f"rtol: expected 0 < rtol < 1, got {rtol}")
    _, J = cost.residuals(th, data)
    J_log = J * th[None, :]
    _, s, Vt = np.linalg.svd(J_log, full_matrices=True)  # every direction, also where the data are too few
    s = np.concatenate([s, np.zeros(max(0, cost.n - s.size))])  # a direction without data has σ = 0
    rel = s / s[0] if s.size and s[0] > 0 else np.zeros_like(s)
    report = IdentifiabilityReport(
        names=cost.names, singular_values=s, directions=Vt, relative=rel, rank=int(np.sum(rel > rtol)), rtol=rtol,
        n_samples=data.n_samples,
        parameter_sensitivity={n: float(np.linalg.norm(J_log[:, i])) for i, n in enumerate(cost.names)})
    if combinations:
        T = np.array([np.asarray(e, dtype=float) for e in combinations.values()])
        if T.shape != (cost.n, cost.n) or abs(np.linalg.det(T)) < 1e-12:
            raise ValueError(f"combinations: need {cost.n} independent exponent vectors over {cost.names}")
        J_phi = J_log @ np.linalg.inv(T)
        report.combination_sensitivity = {k: float(np.linalg.norm(J_phi[:, j])) for j, k in enumerate(combinations)}
    return report
