"""Problem definitions: static constrained NLPs and receding-horizon optimal-control problems.

``StaticProblem``  — min f(x; θ) s.t. g_k(x; θ) = 0 (thesis eq. 2.1), :mod:`workbench.core.static_problem`.
``HorizonProblem`` — one receding-horizon step on a :class:`~workbench.core.model.Model`; the
                     initial state, the reference q^N over the horizon, the model parameters (and
                     the control applied last, where control rates are used) are *NLP parameters*,
                     so one built problem serves every RHC step and every parameter variant.

Grid convention (eq. 3.27, 1-based as in the thesis): points ℓ = 1..HL; x(1) is given;
controls u(1..M) with M = HL − order; x(i+1) = x(i) + Δt·f(x(i), u(i)), i = 1..M. For a
second-order model the last position is q(HL) = q(M+1) + Δt·q̇(M+1) (the kinematic step, no control
acts on it), so the positions q(3..HL) are the ones the controls move and the ones the tracking
cost sees; for a first-order model x(HL) = x(M+1) and the costed points are x(2..HL).

Which points carry what (the same in every formulation; ``tests/test_general_ocp.py`` checks it):

* control bounds: u(1..M); control-rate bounds and cost: Δu(i) = u(i) − u(i−1), i = 1..M, with
  u(0) the control applied last (``previous_control``, an NLP parameter);
* state bounds: every decision state x(2..M+1) and, for a second-order model, the position
  bounds at the last position q(HL) as well;
* path constraints c(q, q̇, u, p) ≤ 0 and the stage cost L(x, u, q^N, p): every pair
  (x(i+1), u(i)), i = 1..M (each control with the state it produces); for a second-order model
  the path-constraint rows that depend on q also at the last position with the last velocity and
  control, (q(HL), q̇(M+1), u(M)) — the other rows would repeat those of x(M+1);
* terminal cost Φ^T and terminal constraints c_T ≤ 0: the last point, (q(HL), q̇(M+1), q^N(HL))
  (order 1: x(HL)).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Mapping, Sequence

import casadi as ca
import numpy as np

from workbench.core.boundary.problem_checks import bounds_pair, check_at_start, nominal_scale
from workbench.core.model import Model
from workbench.core.static_problem import StaticProblem
from workbench.core.boundary.validation import COST, ParameterSymbols, Returns, call_user, finite_vector, tolerance

__all__ = ["StaticProblem", "HorizonProblem"]

StateCost = Callable[[ca.SX, ca.SX], ca.SX]  # (q, q_ref) -> scalar
ControlCost = Callable[[ca.SX], ca.SX]  # (u) -> scalar


#: what path and terminal constraints return: a column read as h ≤ 0
INEQUALITIES = Returns("column", meaning="inequality", what="constraints h ≤ 0")


@dataclass
class HorizonProblem:
    """One receding-horizon optimisation step on a model (eqs. 3.26 / 3.27), a general discrete
    optimal-control problem on the Euler grid (points: the module docstring).

    The cost is the sum of the terms given (at least one must depend on the controls or states):

        J = Σ_{ℓ=order+1}^{HL} Φ^q(q(ℓ), q^N(ℓ)) + Σ_i Φ^F(u(i)) + Σ_{i=1}^{M} L(x(i+1), u(i), q^N(i+1), p)
            + Σ_{i=1}^{M} R(u(i) − u(i−1)) + Φ^T(q(HL), q̇(M+1), q^N(HL)).

    Parameters
    ----------
    model: the model whose (heavy) variant the optimiser uses.
    variant: parameter variant name (or mapping of values) used by default.
    horizon: HL, the number of grid points (≥ order + 1, i.e. ≥ 3 for a mechanical model).
    dt: Δt > 0, the grid resolution [s].
    state_cost: Φ^q(q(ℓ), q^N(ℓ)) per costed grid point ℓ (the thesis' tracking cost), or None.
    control_cost: Φ^F(u(i)) per control, or None.
    stage_cost: L(x, u, q_ref, p) -> scalar on the full state x = [q; q̇] (order 1: x) and the
        controls jointly, at each pair (x(i+1), u(i)), i = 1..M, with q_ref = q^N(i+1) (zeros
        without a reference) and p the dict of model-parameter symbols by name; or None.
    control_rate_cost: R(Δu) -> scalar at each Δu(i) = u(i) − u(i−1), i = 1..M, or None.
    control_rate_bounds: optional (lower, upper) on every Δu(i), scalars or nu values each.
    previous_control: u(0), the control applied before the first replayed step (default zeros);
        later replayed steps use the control the replay applied. Part of the NLP parameters only
        where a control-rate term exists.
    control_points: "all" (default) penalises every decision control u(1..M) with Φ^F;
        "paired" only u(ℓ) paired with a costed point ℓ (the literal reading of 3.27).
    control_bounds: optional (lower, upper), each a scalar or one value per control, on u(1..M).
    state_bounds: optional (lower, upper), each a scalar or nx values (x = [q; q̇], ±inf for
        none), on every decision state x(2..M+1) and — second-order model — the position part
        also on q(HL) (x(1) is data).
    path_constraints: optional c(q, qd, u, p) -> expression(s) ≤ 0 at every pair (x(i+1), u(i)),
        i = 1..M, and — second-order model — its rows that depend on q also at
        (q(HL), q̇(M+1), u(M)); for an order-1 model q is the state and qd an empty column.
    terminal_cost: optional Φ^T(q, qd, q_ref) -> scalar at the last point q(HL), q̇(M+1), q^N(HL)
        (order 1: x(HL), empty, x^N(HL)).
    terminal_constraints: optional c_T(q, qd, q_ref, p) -> expression(s) ≤ 0 at that same point.
    initial_state: optional x0 (nx values) or a callable t0 -> x0: where the first replayed step
        starts (:meth:`start_state`); with it ``reference`` and ``state_cost`` are optional.
    state_scale, control_scale: nominal magnitudes (a scalar or nx / nu values, default 1):
        every formulation works in x/state_scale and u/control_scale; every result (trajectories,
        cost, violation) and every tolerance is in the user's units.
    feasibility_tol: the largest violation (defects, bounds, path and terminal constraints) a
        solver may report as success, in the user's units; copied into every NLP.
    reference: optional q^N(t) returning nq values; without one q^N = 0.
    """

    model: Model
    horizon: int
    dt: float
    state_cost: StateCost | None = None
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
    initial_state: "Sequence[float] | Callable[[float], Sequence[float]] | None" = None
    stage_cost: Callable | None = None
    control_rate_cost: Callable | None = None
    control_rate_bounds: tuple | None = None
    previous_control: Sequence[float] | None = None
    terminal_constraints: Callable | None = None
    state_scale: "float | Sequence[float] | None" = None
    control_scale: "float | Sequence[float] | None" = None

    def __post_init__(self) -> None:
        if not isinstance(self.model, Model):
            raise ValueError(f"model: expected a workbench Model, got {type(self.model).__name__}")
        if (isinstance(self.horizon, bool) or not isinstance(self.horizon, (int, float, np.integer, np.floating))
                or not math.isfinite(self.horizon) or int(self.horizon) != self.horizon):
            raise ValueError(f"horizon: must be an integer, got {self.horizon!r}")
        self.horizon = int(self.horizon)
        m = self.model
        least = m.order + 1
        if self.horizon < least:
            raise ValueError(f"horizon: HL must be >= {least} for an order-{m.order} model "
                             f"(HL - {m.order} controls), got {self.horizon}")
        if isinstance(self.dt, bool) or not isinstance(self.dt, (int, float, np.integer, np.floating)):
            raise ValueError(f"dt: must be a finite number > 0, got {self.dt!r}")
        dt = float(self.dt)
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt: must be a finite number > 0, got {self.dt!r}")
        self.dt = dt
        if self.control_points not in ("all", "paired"):
            raise ValueError(f"control_points: expected 'all' or 'paired', got {self.control_points!r}")
        self.default_parameters = m.parameter_values(self.variant)
        self.lbu, self.ubu = bounds_pair(self.control_bounds, "control_bounds", m.nu)
        self.lbx, self.ubx = bounds_pair(self.state_bounds, "state_bounds", m.nx)
        self.lbdu, self.ubdu = bounds_pair(self.control_rate_bounds, "control_rate_bounds", m.nu)
        self.feasibility_tol = tolerance(self.feasibility_tol)
        self.state_scales = nominal_scale(self.state_scale, m.nx, "state_scale")
        self.control_scales = nominal_scale(self.control_scale, m.nu, "control_scale")
        self.u_previous = (np.zeros(m.nu) if self.previous_control is None
                           else finite_vector("previous_control", self.previous_control, m.nu))
        self.name = self.name or f"{m.name}-HL{self.horizon}"
        self._check_initial_state()
        self._check_terms()

    # ------------------------------------------------------------------ checks at the boundary
    def _check_initial_state(self) -> None:
        x0 = self.initial_state
        if x0 is None:
            return
        if callable(x0):
            self.model.check_state(call_user("initial_state", x0, 0.0, returns=Returns("numbers", self.model.nx)),
                                   "initial_state(t0)")
        else:
            self.initial_state = self.model.check_state(x0, "initial_state").copy()

    def _check_terms(self) -> None:
        """Every cost term and constraint evaluated once on symbols through :func:`call_user`
        (costs: scalars; constraints: columns read as h ≤ 0, a comparison refused): shapes,
        callables and the dependence on the decision variables fail here, at the API boundary,
        then the model and the terms at the initial state (:func:`check_at_start`)."""
        m = self.model
        q, qd = ca.SX.sym("q", m.nq), ca.SX.sym("qd", m.nx - m.nq)  # named: a message shows qd<=5, not x_1<=5
        x, u, qr = ca.vertcat(q, qd), ca.SX.sym("u", m.nu), ca.SX.sym("qr", m.nq)
        pm = ca.SX.sym("p", m.n_parameters)
        terms: list[tuple[str, ca.SX]] = []
        for what, fn, args in (("state_cost", self.state_cost, (q, qr)), ("control_cost", self.control_cost, (u,)),
                               ("stage_cost", self.stage_cost, (x, u, qr, self.parameter_symbols(pm))),
                               ("control_rate_cost", self.control_rate_cost, (u,)),
                               ("terminal_cost", self.terminal_cost, (q, qd, qr))):
            if fn is not None:
                if not callable(fn):
                    raise ValueError(f"{what}: expected a function, got {type(fn).__name__}")
                terms.append((what, call_user(what, fn, *args, returns=COST)))
        cost = sum((t for _, t in terms), ca.SX(0))
        if not ca.depends_on(cost, ca.vertcat(x, u)):
            raise ValueError("state_cost/control_cost/stage_cost/control_rate_cost/terminal_cost: the cost does "
                             "not depend on the decision variables")
        self._q_rows: list[int] = []
        if self.path_constraints is not None:
            if not callable(self.path_constraints):
                raise ValueError("path_constraints: expected a callable (q, qd, u, p) -> expression(s) <= 0")
            c = self.stage_constraints(q, qd, u, pm)
            if c.numel() == 0:
                raise ValueError("path_constraints: returned no expression")
            if not ca.depends_on(c, ca.vertcat(x, u)):
                raise ValueError("path_constraints: the constraints depend on neither the state nor the controls")
            self._q_rows = [j for j in range(c.numel()) if ca.depends_on(c[j], q)] if self.order == 2 else []
            terms.append(("path_constraints", c))
        if self.terminal_constraints is not None:
            if not callable(self.terminal_constraints):
                raise ValueError("terminal_constraints: expected a callable (q, qd, q_ref, p) -> expression(s) <= 0")
            c = self.terminal_rows(q, qd, qr, pm)
            if c.numel() == 0:
                raise ValueError("terminal_constraints: returned no expression")
            if not ca.depends_on(c, x):
                raise ValueError("terminal_constraints: the constraints do not depend on the last state")
            terms.append(("terminal_constraints", c))
        check_at_start(self, [x, u, qr, pm], terms)

    # ------------------------------------------------------------------ sizes and features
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
    def has_rate_bounds(self) -> bool:
        return bool(np.any(np.isfinite(self.lbdu)) or np.any(np.isfinite(self.ubdu)))

    @property
    def has_control_rates(self) -> bool:
        """A control-rate cost or bound: u(0), the control applied last, is then an NLP parameter."""
        return self.control_rate_cost is not None or self.has_rate_bounds

    @property
    def has_constraints(self) -> bool:
        """Any bound, path or terminal constraint beyond the dynamics."""
        return (self.has_bounds or self.has_state_bounds or self.has_rate_bounds or self.path_constraints is not None
                or self.terminal_constraints is not None)

    @property
    def is_scaled(self) -> bool:
        return bool(np.any(self.state_scales != 1.0) or np.any(self.control_scales != 1.0))

    @property
    def n_parameters(self) -> int:
        """Size of the NLP parameter vector [x(1); vec(q^N(1..HL)); p_model (; u(0))]."""
        m = self.model
        return m.nx + m.nq * self.horizon + m.n_parameters + (m.nu if self.has_control_rates else 0)

    @property
    def parameter_slices(self) -> dict[str, slice]:
        """Where each part sits in the NLP parameter vector: "x1", "reference" (vec q^N, column
        by column), "model" and "previous_control" (empty without control rates)."""
        m = self.model
        a, b = m.nx, m.nx + m.nq * self.horizon
        c = b + m.n_parameters
        return {"x1": slice(0, a), "reference": slice(a, b), "model": slice(b, c),
                "previous_control": slice(c, self.n_parameters)}

    # ------------------------------------------------------------------ parameters
    def pack(self, x0, q_ref=None, parameters: "np.ndarray | str | Mapping[str, float] | None" = None,
             previous_control=None) -> np.ndarray:
        """The NLP parameter vector for an initial state x(1), a reference q^N (nq × HL, a
        callable of time starting at t = 0, or None: the problem's reference from t = 0), model
        parameters (default: the problem's variant) and — with control rates — u(0), the control
        applied last (default: ``previous_control``)."""
        m = self.model
        x0 = m.check_state(x0, "x0")
        if q_ref is None or callable(q_ref):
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
        parts = [x0, qr.reshape(-1, order="F"), pm]
        if self.has_control_rates:
            parts.append(self.u_previous if previous_control is None
                         else finite_vector("previous_control", previous_control, m.nu))
        elif previous_control is not None:
            raise ValueError("previous_control: this problem has no control-rate term, so no u(0) to pass")
        return np.concatenate(parts)

    def reference_window(self, reference: Callable[[float], Sequence[float]] | None, t0: float) -> np.ndarray:
        """q^N at the horizon points t0 + (ℓ−1)Δt, ℓ = 1..HL, as nq × HL (zeros without a reference)."""
        reference = reference or self.reference
        if reference is None:
            return np.zeros((self.model.nq, self.horizon))
        spec = Returns("numbers", self.model.nq, what=f"q^N(t): {', '.join(self.model.coordinates)}")
        cols = []
        for k in range(self.horizon):
            t = t0 + k * self.dt
            try:
                cols.append(call_user("reference", reference, t, returns=spec))
            except ValueError as exc:
                raise ValueError(f"{exc} (at t = {t:g} s)") from exc.__cause__
        return np.stack(cols, axis=1)

    def start_state(self, t0: float = 0.0, reference: Callable[[float], Sequence[float]] | None = None) -> np.ndarray:
        """Where a replay (or a closed loop) starts at t0: ``initial_state`` where given (its value at
        t0 if callable), else the state on the reference at t0 (the velocity by a forward
        difference, as in 3.27)."""
        if self.initial_state is not None and reference is None:
            x0 = self.initial_state
            if callable(x0):
                x0 = call_user("initial_state", x0, t0, returns=Returns("numbers", self.model.nx))
            return self.model.check_state(x0, "initial_state").copy()
        if (reference or self.reference) is None:
            raise ValueError("initial_state: the problem has neither an initial_state nor a reference to start from")
        r = self.reference_window(reference, t0)
        if self.order == 1:
            return r[:, 0].copy()
        return np.concatenate([r[:, 0], (r[:, 1] - r[:, 0]) / self.dt])

    def unpack_symbols(self, p: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
        """Split the symbolic parameter vector into x(1), q^N (nq × HL) and p_model."""
        s = self.parameter_slices
        qref = ca.reshape(p[s["reference"]], self.model.nq, self.horizon)
        return p[s["x1"]], qref, p[s["model"]]

    def previous_control_symbol(self, p: ca.SX) -> ca.SX:
        """u(0) in the symbolic parameter vector (zeros without control rates: no term reads it)."""
        if not self.has_control_rates:
            return ca.DM.zeros(self.model.nu)
        return p[self.parameter_slices["previous_control"]]

    def parameter_symbols(self, pm) -> ParameterSymbols:
        """The model-parameter symbols by name, as a user's cost or constraint receives them."""
        return ParameterSymbols({k: pm[i] for i, k in enumerate(self.model.parameter_names)})

    # ------------------------------------------------------------------ the user's terms, one point at a time
    def stage_constraints(self, q, qd, u, pm) -> ca.SX:
        """c(q, q̇, u; p) ≤ 0 of one point as a column (empty without path constraints)."""
        if self.path_constraints is None:
            return ca.SX(0, 1)
        return call_user("path_constraints", self.path_constraints, q, qd, u, self.parameter_symbols(pm),
                         returns=INEQUALITIES)

    @property
    def last_point_path_rows(self) -> list[int]:
        """The path-constraint rows that depend on q, which a second-order model also imposes at
        the last position (q(HL), q̇(M+1), u(M)); empty for order 1."""
        return list(self._q_rows)

    def terminal_rows(self, q, qd, q_ref, pm) -> ca.SX:
        """c_T(q, q̇, q^N; p) ≤ 0 at the last point, as a column (empty without terminal constraints)."""
        if self.terminal_constraints is None:
            return ca.SX(0, 1)
        return call_user("terminal_constraints", self.terminal_constraints, q, qd, q_ref, self.parameter_symbols(pm),
                         returns=INEQUALITIES)

    def rollout(self, x1, us: list, pm) -> list:
        """x(1..M+1) by explicit Euler with the controls u(1..M) (eq. 3.27)."""
        xs = [x1]
        for u in us:
            xs.append(self.model.euler_step(xs[-1], u, pm, self.dt))
        return xs

    def positions(self, states: list) -> list:
        """q(1..HL) from the states x(1..M+1) (order 2: the last position by one kinematic step)."""
        m = self.model
        qs = [m.position(x) for x in states]
        if self.order == 2:
            last = states[-1]
            qs.append(last[: m.nq] + self.dt * last[m.nq:])
        return qs
