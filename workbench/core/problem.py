"""Problem definitions: static constrained NLPs and receding-horizon problems.

``StaticProblem``  — min f(x; θ) s.t. g_k(x; θ) = 0 (thesis eq. 2.1), e.g. the toy problem
                     (2.4) or one step of differential inverse kinematics (§2.2).
``HorizonProblem`` — one receding-horizon step on a :class:`~workbench.core.model.Model`:
                     horizon HL, time step Δt, stage cost from :mod:`workbench.core.costs`,
                     optional terminal cost, control and state bounds and path constraints
                     c(q, q̇, u) ≤ 0 (problem data that every formulation carries); the initial state, the reference q^N over the
                     horizon and the model parameters are *NLP parameters*, so one built
                     problem serves every RHC step and every parameter variant.

Grid convention (eq. 3.27, 1-based as in the thesis): points ℓ = 1..HL; x(1) is given;
controls u(1..M) with M = HL − order; x(ℓ+1) = x(ℓ) + Δt·f(x(ℓ), u(ℓ)). For a second-order
model the last position is q(HL) = q(HL−1) + Δt·q̇(HL−1), so the positions q(3..HL) are the
ones the controls move and the ones the tracking cost sees. For a first-order model the
costed points are x(2..HL).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import casadi as ca
import numpy as np

from workbench.core.model import Model
from workbench.core.validation import ParameterSymbols, Returns, call_user, check_expression, finite_vector

__all__ = ["StaticProblem", "HorizonProblem"]


def _tolerance(value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not (math.isfinite(value) and value > 0):
        raise ValueError(f"feasibility_tol: must be a finite number > 0, got {value!r}")
    return float(value)


COST = Returns("scalar", meaning="cost", what="a scalar cost expression")

StateCost = Callable[[ca.SX, ca.SX], ca.SX]  # (q, q_ref) -> scalar
ControlCost = Callable[[ca.SX], ca.SX]  # (u) -> scalar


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
        self.feasibility_tol = _tolerance(self.feasibility_tol)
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
        free = [i for i in range(g.numel()) if not ca.depends_on(g[i], x)]
        if free:
            raise ValueError(f"constraints: entry {free[0]} ({g[free[0]]}) does not depend on the variables; a constant "
                             "constraint g = 0 either always holds or never does — leave it out")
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


@dataclass
class HorizonProblem:
    """One receding-horizon optimisation step on a model (eqs. 3.26 / 3.27).

    Parameters
    ----------
    model: the model whose (heavy) variant the optimiser uses.
    variant: parameter variant name (or mapping of values) used by default.
    horizon: HL, the number of grid points (≥ order + 1, i.e. ≥ 3 for a mechanical model).
    dt: Δt > 0, the grid resolution [s].
    state_cost: Φ^q(q(ℓ), q^N(ℓ)) per costed grid point ℓ, a scalar CasADi expression.
    control_cost: Φ^F(u(i)) per control, or None.
    control_points: "all" (default) penalises every decision control u(1..M);
        "paired" penalises only u(ℓ) paired with a costed point ℓ (the literal reading of 3.27,
        Σ_{ℓ≥3} Φ(q(ℓ), F(ℓ)), which leaves u(1..order) free).
    control_bounds: optional (lower, upper), each a scalar or one value per control, on every
        decision control u(1..M).
    state_bounds: optional (lower, upper), each a scalar or nx values (x = [q; q̇], ±inf for
        none), on every decision state x(2..M+1) (x(1) is data).
    path_constraints: optional c(q, qd, u, p) -> expression(s), required ≤ 0 at every pair
        (x(i+1), u(i)), i = 1..M: each decision control with the state it produces; p is the dict
        of model-parameter symbols by name (as for ``inverse_dynamics``); for an order-1 model q is
        the state and qd an empty column.
    terminal_cost: optional Φ^T(q, qd, q_ref) -> scalar added at the last point: q(HL), q̇(M+1),
        q^N(HL) (order 1: x(HL), empty, x^N(HL)).
    feasibility_tol: the largest violation (defects, bounds, path constraints) a solver may
        report as success; copied into every NLP.
    reference: optional q^N(t) returning nq values, used by scenarios and closed loops.
    """

    model: Model
    horizon: int
    dt: float
    state_cost: StateCost
    control_cost: ControlCost | None = None
    variant: "str | Mapping[str, float]" = "exact"
    control_points: str = "all"
    control_bounds: tuple | None = None
    reference: Callable[[float], Sequence[float]] | None = None
    name: str = ""
    state_bounds: tuple | None = None
    path_constraints: Callable | None = None
    terminal_cost: Callable | None = None
    feasibility_tol: float = 1e-6

    def __post_init__(self) -> None:
        if not isinstance(self.model, Model):
            raise ValueError(f"model: expected a workbench Model, got {type(self.model).__name__}")
        if (isinstance(self.horizon, bool) or not isinstance(self.horizon, (int, float, np.integer, np.floating))
                or not math.isfinite(self.horizon) or int(self.horizon) != self.horizon):
            raise ValueError(f"horizon: must be an integer, got {self.horizon!r}")
        self.horizon = int(self.horizon)
        least = self.model.order + 1
        if self.horizon < least:
            raise ValueError(
                f"horizon: HL must be >= {least} for an order-{self.model.order} model "
                f"(HL - {self.model.order} controls), got {self.horizon}"
            )
        if isinstance(self.dt, bool) or not isinstance(self.dt, (int, float, np.integer, np.floating)):
            raise ValueError(f"dt: must be a finite number > 0, got {self.dt!r}")
        dt = float(self.dt)
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt: must be a finite number > 0, got {self.dt!r}")
        self.dt = dt
        if self.control_points not in ("all", "paired"):
            raise ValueError(f"control_points: expected 'all' or 'paired', got {self.control_points!r}")
        self.default_parameters = self.model.parameter_values(self.variant)
        self.lbu, self.ubu = self._bounds(self.control_bounds)
        self.lbx, self.ubx = self._bounds(self.state_bounds, "state_bounds", self.model.nx)
        self.feasibility_tol = _tolerance(self.feasibility_tol)
        self.name = self.name or f"{self.model.name}-HL{self.horizon}"
        # Check the cost once here, so a bad cost fails at the API boundary.
        q, qr, u = ca.SX.sym("q", self.model.nq), ca.SX.sym("qr", self.model.nq), ca.SX.sym("u", self.model.nu)
        phi = call_user("state_cost", self.state_cost, q, qr, returns=COST)
        dep = ca.depends_on(phi, q)
        if self.control_cost is not None:
            psi = call_user("control_cost", self.control_cost, u, returns=COST)
            dep = dep or ca.depends_on(psi, u)
        if not dep:
            raise ValueError("state_cost/control_cost: the cost does not depend on the decision variables")
        qd = ca.SX.sym("qd", self.model.nq if self.order == 2 else 0)
        pm = ca.SX.sym("p", self.model.n_parameters)
        checks = [("state_cost", [q, qr], phi)] + ([("control_cost", [u], psi)] if self.control_cost is not None else [])
        if self.terminal_cost is not None:
            if not callable(self.terminal_cost):
                raise ValueError("terminal_cost: expected a callable (q, qd, q_ref) -> scalar")
            call_user("terminal_cost", self.terminal_cost, q, qd, qr, returns=COST)
        if self.path_constraints is not None:
            if not callable(self.path_constraints):
                raise ValueError("path_constraints: expected a callable (q, qd, u, p) -> expression(s) <= 0")
            c = self.stage_constraints(q, qd, u, pm)
            if c.numel() == 0:
                raise ValueError("path_constraints: returned no expression")
            if not ca.depends_on(c, ca.vertcat(q, qd, u)):
                raise ValueError("path_constraints: the constraints depend on neither the state nor the controls")
            checks.append(("path_constraints", [q, qd, u, pm], c))
        self._check_at_start(checks)

    def _check_at_start(self, checks: list) -> None:
        """The model and the problem's functions at its initial state (on the reference at t = 0,
        else x = 0) with the default parameters: finite dynamics, a mass matrix that is
        numerically invertible, finite costs and constraints — a ValueError naming the model and
        the point otherwise, before any NLP is built."""
        m = self.model
        x0 = self.initial_state() if self.reference is not None else np.zeros(m.nx)
        pm, u0 = self.default_parameters, np.zeros(m.nu)
        point = f"x = {np.array2string(x0, precision=4)}, u = 0, parameters {self.variant!r}"
        where = f"model {m.name!r} at the initial state of problem {self.name!r} ({point})"
        if m.order == 2:
            H = np.asarray(m.mass_matrix(x0[:m.nq], x0[m.nq:], pm), float)
            if not np.all(np.isfinite(H)):
                raise ValueError(f"model: the mass matrix H(q) = ∂Q/∂q̈ is not finite at {where}: {H.tolist()}")
            cond = np.linalg.cond(H) if H.size else 1.0
            if not np.isfinite(cond) or cond > 1e12:
                raise ValueError(f"model: the mass matrix H(q) = ∂Q/∂q̈ is singular (condition number {cond:.3g}) at "
                                 f"{where}, so q̈ = H⁻¹(Q − h) does not exist; check the inverse dynamics (every "
                                 "coordinate needs an acceleration term)")
            if m.input_matrix is not None:
                B = np.asarray(m.input_matrix(x0[:m.nq], pm), float)
                if not np.all(np.isfinite(B)):
                    raise ValueError(f"model: the input matrix B(q) is not finite at {where}: {B.tolist()}")
        xdot = np.asarray(m.xdot(x0, u0, pm), float).ravel()
        if not np.all(np.isfinite(xdot)):
            raise ValueError(f"model: the dynamics ẋ = f(x, u) are not finite at {where}: ẋ = {xdot}")
        if self.reference is None:
            return
        nq = m.nq
        q, qd = x0[:nq], (x0[nq:] if self.order == 2 else np.zeros(0))
        ref = self.reference_window(None, 0.0)[:, 0]
        numbers = {"state_cost": [q, ref], "control_cost": [u0], "path_constraints": [q, qd, u0, pm]}
        for name, symbols, expr in checks:  # the expressions the user functions built, evaluated at the point
            try:
                arr = np.asarray(ca.Function("check", symbols, [expr])(*numbers[name]).full(), float).ravel()
            except RuntimeError:  # pragma: no cover - free symbols outside the arguments: refused elsewhere
                continue
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"{name}: not finite at the initial state of problem {self.name!r} ({point}, "
                                 f"q^N = {np.array2string(ref, precision=4)}): {arr}")

    def _bounds(self, bounds, what: str = "control_bounds", size: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        nu = self.model.nu if size is None else size
        if bounds is None:
            return np.full(nu, -np.inf), np.full(nu, np.inf)
        if isinstance(bounds, (str, bytes, dict)) or not isinstance(bounds, (list, tuple)) or len(bounds) != 2:
            raise ValueError(f"{what}: expected (lower, upper), each a number or {nu} numbers (±inf for none), got "
                             f"{bounds!r}")
        sides = []
        for side, value in zip(("lower", "upper"), bounds):
            if isinstance(value, (ca.SX, ca.MX)):
                raise ValueError(f"{what}: the {side} bound is an expression ({value}); bounds are numbers — a bound "
                                 "that depends on the state is a path constraint h ≤ 0")
            try:
                arr = np.asarray(value, dtype=float)
            except (TypeError, ValueError):
                raise ValueError(f"{what}: the {side} bound must be a number or {nu} numbers, got {value!r}") from None
            if arr.dtype == bool or (isinstance(value, bool)):
                raise ValueError(f"{what}: the {side} bound must be a number, got {value!r}")
            arr = np.broadcast_to(arr, (nu,)).copy() if arr.ndim == 0 else arr
            if arr.shape != (nu,):
                raise ValueError(f"{what}: expected a number or {nu} values for the {side} bound, got shape {arr.shape}")
            sides.append(arr)
        lo, hi = sides
        if np.any(np.isnan(lo)) or np.any(np.isnan(hi)) or np.any(lo > hi):
            raise ValueError(f"{what}: need lower <= upper and no NaN, got {lo}, {hi}")
        if np.any(lo == np.inf) or np.any(hi == -np.inf):
            raise ValueError(f"{what}: a lower bound of +inf or an upper bound of -inf leaves no admissible value, got "
                             f"{lo}, {hi}; use -inf / +inf for 'no bound' on that side")
        return lo, hi

    # ------------------------------------------------------------------ sizes
    @property
    def order(self) -> int:
        return self.model.order

    @property
    def n_controls(self) -> int:
        """M = HL − order: the number of decision controls u(1..M)."""
        return self.horizon - self.order

    @property
    def has_bounds(self) -> bool:
        """Control bounds (the box on the decision controls)."""
        return bool(np.any(np.isfinite(self.lbu)) or np.any(np.isfinite(self.ubu)))

    @property
    def has_state_bounds(self) -> bool:
        return bool(np.any(np.isfinite(self.lbx)) or np.any(np.isfinite(self.ubx)))

    @property
    def has_constraints(self) -> bool:
        """Any bound or path constraint beyond the dynamics."""
        return self.has_bounds or self.has_state_bounds or self.path_constraints is not None

    @property
    def n_parameters(self) -> int:
        """Size of the NLP parameter vector [x(1); vec(q^N(1..HL)); p_model]."""
        return self.model.nx + self.model.nq * self.horizon + self.model.n_parameters

    # ------------------------------------------------------------------ parameters
    def pack(self, x0, q_ref, parameters: "np.ndarray | str | Mapping[str, float] | None" = None) -> np.ndarray:
        """The NLP parameter vector for an initial state x(1), a reference q^N (nq × HL, or a
        callable of time starting at t = 0) and model parameters (default: the problem's variant)."""
        m = self.model
        x0 = m.check_state(x0, "x0")
        if callable(q_ref):
            q_ref = self.reference_window(q_ref, 0.0)
        qr = np.asarray(q_ref, dtype=float)
        if qr.shape != (m.nq, self.horizon):
            raise ValueError(f"q_ref: expected shape ({m.nq}, {self.horizon}) (coordinates × horizon points), got {qr.shape}")
        if not np.all(np.isfinite(qr)):
            raise ValueError("q_ref: values must be finite")
        if parameters is None:
            pm = self.default_parameters
        elif isinstance(parameters, (str, Mapping)):
            pm = m.parameter_values(parameters)
        else:
            pm = finite_vector("parameters", parameters, m.n_parameters)
        return np.concatenate([x0, qr.reshape(-1, order="F"), pm])

    def reference_window(self, reference: Callable[[float], Sequence[float]] | None, t0: float) -> np.ndarray:
        """q^N at the horizon points t0 + (ℓ−1)Δt, ℓ = 1..HL, as nq × HL."""
        reference = reference or self.reference
        if reference is None:
            raise ValueError("reference: this problem has no reference trajectory; pass one")
        spec = Returns("numbers", self.model.nq, what=f"q^N(t): {', '.join(self.model.coordinates)}")
        cols = []
        for k in range(self.horizon):
            t = t0 + k * self.dt
            try:
                cols.append(call_user("reference", reference, t, returns=spec))
            except ValueError as exc:
                raise ValueError(f"{exc} (at t = {t:g} s)") from exc.__cause__
        return np.stack(cols, axis=1)

    def unpack_symbols(self, p: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
        """Split the symbolic parameter vector into x(1), q^N (nq × HL) and p_model."""
        m = self.model
        nx, nr = m.nx, m.nq * self.horizon
        x1 = p[:nx]
        qref = ca.reshape(p[nx:nx + nr], m.nq, self.horizon)
        pm = p[nx + nr:]
        return x1, qref, pm

    # ------------------------------------------------------------------ building blocks
    def positions(self, states: list) -> list:
        """q(1..HL) from the states x(1..M+1) (order 2: the last position by one kinematic step)."""
        m = self.model
        qs = [m.position(x) for x in states]
        if self.order == 2:
            last = states[-1]
            qs.append(last[: m.nq] + self.dt * last[m.nq:])
        return qs

    def objective(self, qs: list, us: list, qref: ca.SX, xs: list | None = None) -> ca.SX:
        """J = Σ_{ℓ=order+1}^{HL} Φ^q(q(ℓ), q^N(ℓ)) + Σ_i Φ^F(u(i)) (eq. 3.27 / 3.29), plus the
        terminal cost Φ^T (:meth:`terminal`, which needs the states ``xs``) where one is given."""
        J = 0
        for ell in range(self.order, self.horizon):  # 0-based index of points order+1..HL
            J = J + self.state_cost(qs[ell], qref[:, ell])
        if self.control_cost is not None:
            first = self.order if self.control_points == "paired" else 0
            for i in range(first, self.n_controls):
                J = J + self.control_cost(us[i])
        if self.terminal_cost is not None:
            if xs is None:
                raise ValueError("objective: a problem with a terminal cost needs the states xs")
            J = J + self.terminal(qs, xs, qref)
        return J

    def terminal(self, qs: list, xs: list, qref: ca.SX) -> ca.SX:
        """Φ^T(q(HL), q̇(M+1), q^N(HL)), or 0 without terminal cost."""
        if self.terminal_cost is None:
            return ca.SX(0)
        nq = self.model.nq
        qd = xs[-1][nq:] if self.order == 2 else ca.SX(0, 1)
        return self.terminal_cost(qs[-1], qd, qref[:, self.horizon - 1])

    def stage_constraints(self, q, qd, u, pm) -> ca.SX:
        """c(q, q̇, u; p) ≤ 0 of one stage as a column (empty without path constraints)."""
        if self.path_constraints is None:
            return ca.SX(0, 1)
        pdict = ParameterSymbols({k: pm[i] for i, k in enumerate(self.model.parameter_names)})
        return call_user("path_constraints", self.path_constraints, q, qd, u, pdict,
                         returns=Returns("column", meaning="inequality", what="path constraints h ≤ 0"))

    def path_rows(self, xs: list, us: list, pm) -> ca.SX:
        """All path constraints c(x(i+1), u(i)) ≤ 0, i = 1..M, stacked."""
        if self.path_constraints is None:
            return ca.SX(0, 1)
        nq = self.model.nq
        rows = []
        for i, u in enumerate(us):
            x = xs[i + 1]
            q, qd = (x[:nq], x[nq:]) if self.order == 2 else (x, ca.SX(0, 1))
            rows.append(self.stage_constraints(q, qd, u, pm))
        return ca.vertcat(*rows)

    def state_bound_rows(self, xs: list) -> ca.SX:
        """State bounds of x(2..M+1) as rows ≤ 0 (x − ub, lb − x; finite entries only): how a
        formulation without state variables (embedded) carries them."""
        rows = []
        lo, hi = np.isfinite(self.lbx), np.isfinite(self.ubx)
        for x in xs[1:]:
            for j in range(self.model.nx):
                if hi[j]:
                    rows.append(x[j] - float(self.ubx[j]))
                if lo[j]:
                    rows.append(float(self.lbx[j]) - x[j])
        return ca.vertcat(*rows) if rows else ca.SX(0, 1)

    def rollout(self, x1, us: list, pm) -> list:
        """x(1..M+1) by explicit Euler with the controls u(1..M) (eq. 3.27)."""
        xs = [x1]
        for u in us:
            xs.append(self.model.euler_step(xs[-1], u, pm, self.dt))
        return xs

    def initial_state(self, reference: Callable[[float], Sequence[float]] | None = None, t0: float = 0.0) -> np.ndarray:
        """The state on the reference at t0 (velocity by a forward difference, as in 3.27)."""
        r = self.reference_window(reference, t0)
        if self.order == 1:
            return r[:, 0].copy()
        return np.concatenate([r[:, 0], (r[:, 1] - r[:, 0]) / self.dt])
