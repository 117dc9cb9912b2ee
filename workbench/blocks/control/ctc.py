"""Computed torque control with an approximate model (box *Appr. Model* 𝔄 of Fig. 3.1):

    Q = Ĥ(q)·q̈^Def + ĥ(q, q̇)                                                    (5.4a)

Without a deformation (q̈^Def = q̈^Des) this is the classical, non-adaptive CTC.
The approximate model is the *same* symbolic model with another parameter vector (a variant
name, a mapping or a raw vector); :meth:`ComputedTorque.set_parameters` swaps it at run time
(the PSO identification replaces the model's parameters while the loop runs), and ``force``
accepts a per-call ``parameters`` override too. The CasADi Function is built once (by the model).
"""
from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from workbench.core.fastcall import BufferedFunction
from workbench.core.model import Model

__all__ = ["ComputedTorque"]


class ComputedTorque:
    """Q = 𝔄(q, q̇, q̈) = Ĥ q̈ + ĥ with the approximate parameters ``parameters``."""

    def __init__(self, model: Model, parameters: "str | Mapping[str, float] | np.ndarray" = "exact") -> None:
        if not isinstance(model, Model) or model.order != 2:
            raise ValueError("model: computed torque control needs a second-order workbench Model")
        model.require_full_actuation("computed torque control (Q = Ĥq̈ + ĥ, eq. 5.4a)")
        self.model = model
        inverse = model.inverse_dynamics
        if model.input_matrix is not None:  # square invertible B: u = B⁻¹(Ĥq̈ + ĥ)
            import casadi as ca
            q, qd, qdd = (ca.SX.sym(n, model.nq) for n in ("q", "qd", "qdd"))
            p = ca.SX.sym("p", model.n_parameters)
            u = ca.solve(model.input_matrix(q, p), inverse(q, qd, qdd, p))
            inverse = ca.Function(f"{inverse.name()}_controls", [q, qd, qdd, p], [u], ["q", "qd", "qdd", "p"], ["u"])
        self.function = inverse  # (q, qd, qdd, p) -> u, symbolic (the tracker's compiled cycle calls it)
        self._inverse = BufferedFunction(inverse)  # built once, ≈1 µs per call
        self.set_parameters(parameters)

    def _vector(self, parameters) -> np.ndarray:
        if isinstance(parameters, (str, Mapping)):
            return self.model.parameter_values(parameters)
        arr = np.asarray(parameters, dtype=float).reshape(-1)
        if arr.size != self.model.n_parameters or not np.all(np.isfinite(arr)):
            raise ValueError(f"parameters: expected {self.model.n_parameters} finite values "
                             f"({', '.join(self.model.parameter_names)}), got {arr}")
        return arr

    def set_parameters(self, parameters: "str | Mapping[str, float] | np.ndarray") -> None:
        """Replace the approximate model's parameter vector (name, mapping or vector)."""
        self.parameters = self._vector(parameters).copy()

    def reset(self) -> None:
        """Stateless; present for the common block interface."""

    def force(self, q: Sequence[float], qd: Sequence[float], qdd: Sequence[float],
              parameters: "np.ndarray | None" = None) -> np.ndarray:
        """Q = Ĥ(q) q̈ + ĥ(q, q̇) for the (deformed) acceleration ``qdd``."""
        p = self.parameters if parameters is None else self._vector(parameters)
        return self._inverse(q, qd, qdd, p)[0].copy()

    step = force

    def config(self) -> dict:
        return {"type": "computed_torque", "model": self.model.name,
                "parameters": dict(zip(self.model.parameter_names, self.parameters.tolist()))}
