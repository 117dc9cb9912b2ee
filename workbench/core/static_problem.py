"""``StaticProblem``: min f(x; θ) s.t. g_k(x; θ) = 0 (thesis eq. 2.1), e.g. the toy problem (2.4)
or one step of differential inverse kinematics (§2.2)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import casadi as ca
import numpy as np

from workbench.core.boundary.validation import COST, Returns, call_user, finite_vector, tolerance

__all__ = ["StaticProblem"]


@dataclass
class StaticProblem:
    """min f(x; θ) subject to g_k(x; θ) = 0, k = 1..K (eq. 2.1).

    objective(x, theta) -> scalar, constraints(x, theta) -> K expressions (x, theta are
    CasADi SX columns; theta is empty unless ``parameters`` are given). Instead of callables,
    ``objective`` and ``constraints`` may be CasADi expressions (SX or MX) in the symbols passed
    as ``x`` (and ``theta`` when there are parameters) — the f and g a user already has. ``x0`` is the
    starting point every solver uses (the thesis starts the toy problem at the unconstrained
    minimum). ``parameters`` names the θ entries with default values, so one built problem
    serves a sequence of instances (e.g. inverse-kinematics steps).
    """

    name: str
    variables: Sequence[str]
    objective: Callable[[ca.SX, ca.SX], ca.SX]
    constraints: Callable[[ca.SX, ca.SX], Sequence | ca.SX]
    x0: Sequence[float]
    parameters: Mapping[str, float] = field(default_factory=dict)
    description: str = ""
    x: "ca.SX | ca.MX | None" = None
    theta: "ca.SX | ca.MX | None" = None
    feasibility_tol: float = 1e-6

    def __post_init__(self) -> None:
        if isinstance(self.variables, str) or not isinstance(self.variables, (list, tuple)):
            raise ValueError(f"variables: expected a list of names, got {self.variables!r}")
        self.variables = tuple(self.variables)
        if not all(isinstance(v, str) and v.strip() for v in self.variables):
            raise ValueError(f"variables: every name must be a non-empty string, got {list(self.variables)!r}")
        if len(set(self.variables)) != len(self.variables):
            twice = sorted({v for v in self.variables if self.variables.count(v) > 1})
            raise ValueError(f"variables: names must be unique; given twice: {', '.join(twice)}")
        self.feasibility_tol = tolerance(self.feasibility_tol)
        if not self.variables:
            raise ValueError("variables: at least one decision variable is required")
        self.x0 = finite_vector("x0", self.x0, len(self.variables))
        if not isinstance(self.parameters, Mapping):
            raise ValueError(f"parameters: expected a mapping name → value, got {type(self.parameters).__name__}")
        for k, v in dict(self.parameters).items():
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not math.isfinite(v):
                raise ValueError(f"parameters: {k!r} must be a finite number, got {v!r}")
        self.parameters = {k: float(v) for k, v in dict(self.parameters).items()}
        x = ca.SX.sym("x", len(self.variables))
        theta = ca.SX.sym("theta", len(self.parameters))
        objective, constraints = self._callable("objective", self.objective), self._callable("constraints", self.constraints)
        f = call_user("objective", objective, x, theta, returns=COST)
        if not ca.depends_on(f, x):
            raise ValueError("objective: the cost does not depend on the decision variables")
        g = call_user("constraints", constraints, x, theta,
                      returns=Returns("column", meaning="equality", what="equality constraints g(x) = 0"))
        # a constant row (neither x nor θ in it) holds always or never; one in θ alone is a row of a
        # generic build whose Jacobian row vanishes (a planar chain's out-of-plane rows) and holds at θ = 0
        free = [i for i in range(g.numel()) if not ca.depends_on(g[i], ca.vertcat(x, theta))]
        if free:
            raise ValueError(f"constraints: entry {free[0]} ({g[free[0]]}) is a constant, it depends on neither the "
                             "variables nor the parameters; a constant constraint g = 0 either always holds or never "
                             "does — leave it out")
        self._x, self._theta, self._f, self._g = x, theta, f, g

    def _callable(self, what: str, spec):
        """``spec`` itself if callable; a CasADi expression in ``self.x`` (/``self.theta``)
        turned into (x, θ) -> expression, shapes checked."""
        if callable(spec):
            return spec
        if spec is None and what == "constraints":
            return lambda x, th: ca.SX(0, 1)
        if isinstance(spec, (list, tuple)):
            spec = ca.vertcat(*spec) if spec else ca.SX(0, 1)
        if not isinstance(spec, (ca.SX, ca.MX, ca.DM)):
            raise ValueError(f"{what}: expected a callable (x, theta) -> expression or a CasADi expression, "
                             f"got {type(spec).__name__}")
        if self.x is None:
            raise ValueError(f"{what}: a CasADi expression needs its decision symbols; pass x=<the SX/MX column it uses>")
        xs = self.x
        if not xs.is_valid_input() or xs.numel() != len(self.variables):
            raise ValueError(f"x: expected a purely symbolic column of {len(self.variables)} entries "
                             f"(one per variable), got shape {xs.shape}")
        args = [xs]
        if self.parameters:
            if self.theta is None or self.theta.numel() != len(self.parameters):
                raise ValueError(f"theta: the expressions use {len(self.parameters)} parameter(s); pass theta=<their symbols>")
            args.append(self.theta)
        elif self.theta is not None and self.theta.numel():
            raise ValueError("theta: symbols given but no parameters (name them in parameters={...})")
        fn = ca.Function(what, args, [spec])
        return (lambda x, th: fn(x, th)) if self.parameters else (lambda x, th: fn(x))

    @property
    def n(self) -> int:
        return len(self.variables)

    @property
    def n_constraints(self) -> int:
        return int(self._g.numel())

    def symbols(self) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX]:
        """(x, θ, f, g) — built once at construction."""
        return self._x, self._theta, self._f, self._g

    def parameter_values(self, **values: float) -> np.ndarray:
        """θ as a vector: defaults with overrides; unknown names raise ValueError."""
        out = dict(self.parameters)
        for k, v in values.items():
            if k not in out:
                raise ValueError(f"parameters: unknown parameter {k!r}; known: {sorted(out)}")
            v = float(v)
            if not math.isfinite(v):
                raise ValueError(f"parameters: {k!r} must be finite, got {v}")
            out[k] = v
        return np.array(list(out.values()), dtype=float)
