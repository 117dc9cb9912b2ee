"""The input and output layout of an exported solve: which entry of which C array is what.

An exported receding-horizon solve takes the NLP parameter vector p = [x(1); vec q^N; p_model
(; u(0))] of :meth:`workbench.core.problem.HorizonProblem.pack` as three arrays (four with
control rates), and the warm start:

* ``x0[i]``, i < nx: the initial state x(1) = [q; q̇] (order 2) or x (order 1);
* ``reference[l*nq + j]`` = ``q_ref[l][j]``: coordinate j of the reference q^N at grid point
  l = 0..HL−1, i.e. at t0 + l·Δt (the C array ``double q_ref[HL][nq]``);
* ``params[i]``: the model parameters in the model's order (named ``p[name]`` in the CSV files);
* ``u_prev[j]``, j < nu, only where the problem has control rates (a rate cost or rate bounds on
  Δu(1) = u(1) − u(0)): u(0), the control applied last, in the user's units (named ``u_prev[j]``
  in the CSV files);
* ``warm_start[k*nu + j]`` = ``warm[k*nu + j]``: control j at stage k = 0..M−1 (M = HL − order),
  the decision vector w = vec U of the embedded formulation (eq. 3.27) — the same layout as
  the solution ``controls`` (``u[i]``); on a scaled problem both are ũ = u/control_scale.

Without control rates there is no previous-control input (and the entry point has no
``u_prev``); the previous solution enters through the warm start either way (shifted by one
control, as the receding horizon does, :func:`workbench.loop.warmstart.shift`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.core.formulations.base import NLP
from workbench.core.problem import HorizonProblem

__all__ = ["InputLayout"]


@dataclass(frozen=True)
class InputLayout:
    """Sizes, names and documentation of an exported solve's inputs and outputs."""

    nx: int
    nq: int
    nu: int
    order: int
    horizon: int
    stages: int
    dt: float
    coordinates: tuple[str, ...]
    controls: tuple[str, ...]
    parameter_names: tuple[str, ...]
    parameter_descriptions: tuple[str, ...]
    default_parameters: tuple[float, ...]
    variant: str
    default_previous_control: tuple[float, ...] | None = None  # u(0) of the problem; None: no control rates
    control_scales: tuple[float, ...] | None = None  # warm start and controls are u/control_scale; None: unscaled

    @classmethod
    def of(cls, nlp: NLP) -> "InputLayout":
        prob = nlp.problem
        if not isinstance(prob, HorizonProblem):
            raise ValueError("problem: export needs a horizon problem (its inputs are x0, the reference window "
                             "and the model parameters); a static problem has none of them")
        m = prob.model
        variant = prob.variant if isinstance(prob.variant, str) else "custom"
        return cls(m.nx, m.nq, m.nu, prob.order, prob.horizon, prob.n_controls, float(prob.dt),
                   tuple(m.coordinates), tuple(m.controls), tuple(m.parameter_names),
                   tuple(m.parameters[k].description for k in m.parameter_names),
                   tuple(float(v) for v in prob.default_parameters), variant,
                   tuple(float(v) for v in prob.u_previous) if prob.has_control_rates else None,
                   tuple(float(v) for v in prob.control_scales) if prob.is_scaled else None)

    # ------------------------------------------------------------------ sizes
    @property
    def n_reference(self) -> int:
        return self.nq * self.horizon

    @property
    def n_params(self) -> int:
        return len(self.parameter_names)

    @property
    def has_previous_control(self) -> bool:
        """Control rates: u(0) is an input (``u_prev``) of every solve."""
        return self.default_previous_control is not None

    @property
    def n_previous(self) -> int:
        """nu with control rates (the entries of ``u_prev``), else 0."""
        return self.nu if self.has_previous_control else 0

    @property
    def n_p(self) -> int:
        """Entries of the NLP parameter vector p."""
        return self.nx + self.n_reference + self.n_params + self.n_previous

    @property
    def n_controls(self) -> int:
        """nu·M: the warm start and the solution."""
        return self.nu * self.stages

    # ------------------------------------------------------------------ names
    def state_names(self) -> list[str]:
        if self.order == 2:
            return list(self.coordinates) + [f"d{c}/dt" for c in self.coordinates]
        return list(self.coordinates)

    def input_columns(self) -> list[str]:
        """The columns of instances.csv, in the order main.c reads them."""
        return ([f"x0[{i}]" for i in range(self.nx)]
                + [f"q_ref[{l}][{j}]" for l in range(self.horizon) for j in range(self.nq)]
                + [f"p[{name}]" for name in self.parameter_names]
                + [f"u_prev[{j}]" for j in range(self.n_previous)]
                + [f"warm[{i}]" for i in range(self.n_controls)])

    def control_columns(self) -> list[str]:
        return [f"u[{i}]" for i in range(self.n_controls)]

    def control_name(self, i: int) -> str:
        k, j = divmod(i, self.nu)
        return f"{self.controls[j]} at stage {k}"

    # ------------------------------------------------------------------ values
    def split(self, p: np.ndarray) -> tuple[np.ndarray, ...]:
        """(x0, reference, params) of an NLP parameter vector p = [x(1); vec q^N; p_model], and
        u_prev with control rates (p = [...; u(0)])."""
        p = np.asarray(p, float).reshape(-1)
        if p.size != self.n_p:
            parts = "x0; reference; params" + ("; u_prev" if self.has_previous_control else "")
            raise ValueError(f"p: expected {self.n_p} entries [{parts}], got {p.size}")
        a = self.nx + self.n_reference
        b = a + self.n_params
        return (p[:self.nx], p[self.nx:a], p[a:b]) + ((p[b:],) if self.has_previous_control else ())

    def input_row(self, p: np.ndarray, warm: np.ndarray) -> np.ndarray:
        warm = np.asarray(warm, float).reshape(-1)
        if warm.size != self.n_controls:
            raise ValueError(f"warm: expected {self.n_controls} entries (nu·M), got {warm.size}")
        return np.concatenate([*self.split(p), warm])

    def config(self) -> dict:
        return {"nx": self.nx, "nq": self.nq, "nu": self.nu, "order": self.order, "horizon": self.horizon,
                "stages": self.stages, "dt_s": self.dt, "coordinates": list(self.coordinates),
                "controls": list(self.controls), "parameters": dict(zip(self.parameter_names, self.default_parameters)),
                "variant": self.variant,
                **({"previous_control": list(self.default_previous_control)} if self.has_previous_control else {})}
