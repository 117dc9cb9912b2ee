"""Models written once in CasADi symbols, with named parameter variants.

A second-order mechanical model is given as its inverse dynamics
``u = H(q)·q̈ + h(q, q̇; p)`` (the form robot models come in). The workbench derives,
by CasADi automatic differentiation,

* the mass matrix ``H = ∂u/∂q̈`` and the bias ``h = u(q̈ = 0)``,
* the forward dynamics ``q̈ = H⁻¹(u − h)``, or ``q̈ = H⁻¹(B u − h)`` for a model with an input
  matrix B (nq × nu, e.g. an underactuated cart-pole: one force, two coordinates),

so the same equations serve the optimizer (a heavy variant), the plant (the exact variant),
the adaptive controller (an approximate variant) and an estimator.

A first-order model ``ẋ = f(x, u; p)`` is accepted too (:meth:`Model.from_state_space`).
Internally every model is a state-space model in ``x = [q; q̇]`` (order 2) or ``x`` (order 1),
which is what the explicit-Euler roll-out (thesis eq. 3.26/3.27) needs.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import casadi as ca
import numpy as np

from workbench.core.boundary.validation import ParameterSymbols, Returns, call_user, check_names, finite_vector
from workbench.core.linalg import structured_solve

__all__ = ["Parameter", "Model"]


@dataclass(frozen=True)
class Parameter:
    """A named model parameter with its nominal ("exact") value and a description with unit."""

    name: str
    value: float
    description: str = ""


ParamSpec = Mapping[str, "float | tuple[float, str] | Parameter"]


def _number(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"parameters: {name!r}: expected a number (or (number, description)), got {value!r}")
    return float(value)


def _as_parameters(spec: ParamSpec) -> dict[str, Parameter]:
    if not isinstance(spec, Mapping):
        raise ValueError(f"parameters: expected a mapping name → value (or (value, description)), e.g. "
                         f"{{'m': (1.0, 'mass [kg]')}}, got a {type(spec).__name__}")
    out: dict[str, Parameter] = {}
    for name, item in spec.items():
        if not isinstance(name, str) or not name.isidentifier():
            raise ValueError(f"parameters: names must be identifiers such as 'm' or 'L1', got {name!r}")
        if isinstance(item, Parameter):
            par = Parameter(name, _number(name, item.value), item.description)
        elif isinstance(item, tuple):
            if len(item) != 2:
                raise ValueError(f"parameters: {name!r}: expected (value, description), got {item!r}")
            par = Parameter(name, _number(name, item[0]), str(item[1]))
        else:
            par = Parameter(name, _number(name, item))
        if not math.isfinite(par.value):
            raise ValueError(f"parameters: {name!r}: value must be finite, got {par.value}")
        out[name] = par
    return out


@dataclass
class Model:
    """A dynamical model defined once symbolically.

    Use :meth:`from_inverse_dynamics` (order 2) or :meth:`from_state_space` (order 1)
    rather than the constructor.

    Attributes
    ----------
    name: model name.
    coordinates: names of the generalized coordinates q (order 2) or states x (order 1).
    controls: names of the generalized forces / inputs u.
    parameters: the nominal ("exact") parameter values with descriptions and units.
    variants: named parameter sets; each maps a subset of parameter names to values, the
        rest keep the exact value. ``"exact"`` always exists.
    order: 2 for mechanical models, 1 for ``ẋ = f(x, u)``.
    """

    name: str
    coordinates: tuple[str, ...]
    controls: tuple[str, ...]
    parameters: dict[str, Parameter]
    order: int
    _xdot: ca.Function  # (x, u, p) -> ẋ
    variants: dict[str, dict[str, float]] = field(default_factory=dict)
    _inverse: ca.Function | None = None  # (q, q̇, q̈, p) -> u
    _mass: ca.Function | None = None  # (q, q̇, p) -> H
    _bias: ca.Function | None = None  # (q, q̇, p) -> h
    _qdd: ca.Function | None = None  # (q, q̇, u, p) -> q̈
    _input_matrix: ca.Function | None = None  # (q, p) -> B (nq × nu); None: B = I (u = Q)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_inverse_dynamics(
        cls,
        name: str,
        coordinates: Sequence[str],
        parameters: ParamSpec,
        inverse_dynamics: Callable[[ca.SX, ca.SX, ca.SX, dict[str, ca.SX]], ca.SX | Sequence],
        controls: Sequence[str] | None = None,
        variants: Mapping[str, Mapping[str, float]] | None = None,
        input_matrix: "Callable[[ca.SX, dict[str, ca.SX]], object] | Sequence | np.ndarray | None" = None,
    ) -> "Model":
        """Second-order model from its inverse dynamics ``Q = H(q)q̈ + h(q, q̇; p)``.

        ``inverse_dynamics(q, qd, qdd, p)`` receives CasADi column symbols and a dict of
        parameter symbols by name and returns the generalized forces Q (one per coordinate).
        H = ∂Q/∂q̈ and h = Q(q̈ = 0) are derived by AD; the result must be affine in q̈
        (it is for every Lagrangian model), which is checked.

        ``input_matrix`` B (nq × nu: numbers, or a callable ``B(q, p)`` of the coordinates and
        the parameter dict) maps the controls to generalized forces, Q = B u, so the forward
        dynamics are q̈ = H⁻¹(B u − h); it admits underactuated models (nu < nq). Without it
        (default) the model is fully actuated with Q = u (one control per coordinate) and B is
        never formed, so no expression differs from a model built without the argument.
        """
        coords = check_names("coordinates", coordinates)
        ctrls = check_names("controls", controls if controls is not None else [f"F{i+1}" for i in range(len(coords))])
        if input_matrix is None and len(ctrls) != len(coords):
            raise ValueError(
                f"controls: a fully actuated inverse-dynamics model needs one control per coordinate "
                f"({len(coords)}), got {len(ctrls)}; pass input_matrix=B (nq × nu) for an underactuated one"
            )
        pars = _as_parameters(parameters)
        n, nu = len(coords), len(ctrls)
        q, qd, qdd = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("qdd", n)
        p = ca.SX.sym("p", len(pars))
        pdict = ParameterSymbols({k: p[i] for i, k in enumerate(pars)})
        u = call_user("inverse_dynamics", inverse_dynamics, q, qd, qdd, pdict,
                      returns=Returns("column", n, what=f"generalized forces (one per coordinate {', '.join(coords)})"))
        H = ca.jacobian(u, qdd)
        if ca.depends_on(H, qdd):
            raise ValueError("inverse_dynamics: the forces must be affine in the accelerations q̈")
        h = ca.substitute(u, qdd, ca.DM.zeros(n))
        uin = ca.SX.sym("u", nu)
        fn = _ident(name)
        B_fun = None
        if input_matrix is None:
            force = uin
        else:
            B = _input_matrix(input_matrix, q, pdict, n, nu)
            if ca.depends_on(B, qd):  # pragma: no cover - q and p only are passed
                raise ValueError("input_matrix: B may depend on q and the parameters only")
            force = ca.mtimes(B, uin)
            B_fun = ca.Function(f"{fn}_B", [q, p], [B], ["q", "p"], ["B"])
        qdd_fwd = structured_solve(H, force - h)  # H's diagonal blocks by their adjugates (workbench.core.linalg)
        x = ca.vertcat(q, qd)
        model = cls(
            name=name,
            coordinates=coords,
            controls=ctrls,
            parameters=pars,
            order=2,
            _xdot=ca.Function(f"{fn}_xdot", [x, uin, p], [ca.vertcat(qd, qdd_fwd)], ["x", "u", "p"], ["xdot"]),
            _inverse=ca.Function(f"{fn}_inverse", [q, qd, qdd, p], [u], ["q", "qd", "qdd", "p"], ["u"]),
            _mass=ca.Function(f"{fn}_H", [q, qd, p], [H], ["q", "qd", "p"], ["H"]),
            _bias=ca.Function(f"{fn}_h", [q, qd, p], [h], ["q", "qd", "p"], ["h"]),
            _qdd=ca.Function(f"{fn}_qdd", [q, qd, uin, p], [qdd_fwd], ["q", "qd", "u", "p"], ["qdd"]),
            _input_matrix=B_fun,
        )
        model._set_variants(variants or {})
        return model

    @classmethod
    def from_state_space(
        cls,
        name: str,
        states: Sequence[str],
        controls: Sequence[str],
        parameters: ParamSpec,
        rhs: Callable[[ca.SX, ca.SX, dict[str, ca.SX]], ca.SX | Sequence],
        variants: Mapping[str, Mapping[str, float]] | None = None,
    ) -> "Model":
        """First-order model ``ẋ = f(x, u; p)``; ``rhs(x, u, p)`` returns ẋ."""
        sts = check_names("states", states)
        ctrls = check_names("controls", controls)
        pars = _as_parameters(parameters)
        x, u = ca.SX.sym("x", len(sts)), ca.SX.sym("u", len(ctrls))
        p = ca.SX.sym("p", len(pars))
        pdict = ParameterSymbols({k: p[i] for i, k in enumerate(pars)})
        xdot = call_user("rhs", rhs, x, u, pdict,
                         returns=Returns("column", len(sts), what=f"state derivatives (one per state {', '.join(sts)})"))
        model = cls(
            name=name, coordinates=sts, controls=ctrls, parameters=pars, order=1,
            _xdot=ca.Function(f"{_ident(name)}_xdot", [x, u, p], [xdot], ["x", "u", "p"], ["xdot"]),
        )
        model._set_variants(variants or {})
        return model

    def _set_variants(self, variants: Mapping[str, Mapping[str, float]]) -> None:
        if not isinstance(variants, Mapping):
            raise ValueError(f"variants: expected a mapping name → {{parameter: value}}, got {type(variants).__name__}")
        self.variants = {"exact": {}}
        for vname, values in variants.items():
            self.add_variant(vname, values)

    def _validated_overrides(self, values: Mapping[str, float], where: str) -> dict[str, float]:
        if not isinstance(values, Mapping):
            raise ValueError(f"{where}: expected a mapping parameter → value, got {values!r}")
        out = {}
        for k, v in values.items():
            if k not in self.parameters:
                raise ValueError(f"{where}: unknown parameter {k!r}; known: {sorted(self.parameters)}")
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
                raise ValueError(f"{where}: parameter {k!r}: expected a number, got {v!r}")
            v = float(v)
            if not math.isfinite(v):
                raise ValueError(f"{where}: parameter {k!r} must be finite, got {v}")
            out[k] = v
        return out

    def add_variant(self, name: str, values: Mapping[str, float]) -> None:
        """Register another named parameter set (unknown names or NaN raise ValueError; "exact"
        is the nominal set itself and cannot be redefined)."""
        if not isinstance(name, str) or not name.strip():
            raise ValueError(f"variants: a variant needs a non-empty name, got {name!r}")
        if name == "exact":
            raise ValueError("variants: 'exact' is the nominal parameter set (the values given in parameters); give "
                             "other values another name, or change the parameters themselves")
        self.variants[name] = self._validated_overrides(values, f"variant {name!r}")

    def scaled_variant(self, name: str, factor: float, names: Sequence[str]) -> None:
        """Register a variant whose listed parameters are the exact ones times ``factor``
        (e.g. Furuta's "heavy" ×2 and "tracking" ×0.5 of Table 3.2)."""
        unknown = [k for k in names if k not in self.parameters]
        if unknown:
            raise ValueError(f"scaled_variant: {unknown} are not parameters of model {self.name!r}; known: "
                             f"{', '.join(self.parameters)}")
        try:
            factor = float(factor)
        except (TypeError, ValueError):
            raise ValueError(f"scaled_variant: factor must be a number, got {factor!r}") from None
        self.add_variant(name, {k: factor * self.parameters[k].value for k in names})

    # ------------------------------------------------------------------ sizes
    @property
    def nq(self) -> int:
        """Number of coordinates (states for an order-1 model)."""
        return len(self.coordinates)

    @property
    def nx(self) -> int:
        return self.nq * self.order

    @property
    def nu(self) -> int:
        return len(self.controls)

    @property
    def input_matrix(self) -> ca.Function | None:
        """B(q; p) of Q = B u as a Function (q, p) -> B (nq × nu), or None for Q = u."""
        return self._input_matrix

    @property
    def fully_actuated(self) -> bool:
        """True for a first-order model, a model without input matrix (Q = u), or a square B
        that is invertible at q = 0 with the nominal parameters."""
        if self.order != 2 or self._input_matrix is None:
            return True
        if self.nu != self.nq:
            return False
        B = np.asarray(self._input_matrix(np.zeros(self.nq), self.parameter_values()))
        return bool(np.linalg.matrix_rank(B) == self.nq)

    def require_full_actuation(self, what: str) -> None:
        """ValueError naming ``what`` unless every coordinate has its own control."""
        if not self.fully_actuated:
            raise ValueError(
                f"model: {what} needs a fully actuated model (one independent control per coordinate), but "
                f"{self.name!r} has nu = {self.nu} control(s) for nq = {self.nq} coordinates (input matrix B is "
                f"{self.nq}×{self.nu}); its derivation sets the generalized force Q = H q̈ + h freely")

    @property
    def n_parameters(self) -> int:
        return len(self.parameters)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(self.parameters)

    # ------------------------------------------------------------------ parameters
    def parameter_values(self, variant: "str | Mapping[str, float]" = "exact", **overrides: float) -> np.ndarray:
        """Parameter vector (in :attr:`parameter_names` order) of a named variant or a mapping
        of values, with optional overrides. Unknown names and non-finite values raise."""
        if not isinstance(variant, (str, Mapping)):
            raise ValueError(f"variant: expected a variant name ({', '.join(sorted(self.variants))}) or a mapping "
                             f"parameter → value, got {variant!r}")
        if isinstance(variant, str):
            if variant not in self.variants:
                raise ValueError(f"variant: unknown variant {variant!r} of model {self.name!r}; known: {sorted(self.variants)}")
            values = dict(self.variants[variant])
        else:
            values = self._validated_overrides(variant, "parameters")
        values.update(self._validated_overrides(overrides, "parameters"))
        return np.array([values.get(k, par.value) for k, par in self.parameters.items()], dtype=float)

    def parameter_dict(self, variant: "str | Mapping[str, float]" = "exact") -> dict[str, float]:
        return dict(zip(self.parameters, self.parameter_values(variant)))

    # ------------------------------------------------------------------ symbolic functions
    @property
    def xdot(self) -> ca.Function:
        """ẋ = f(x, u; p) as a CasADi Function (x, u, p) -> ẋ."""
        return self._xdot

    def _need_order2(self, what: str) -> None:
        if self.order != 2:
            raise ValueError(f"{what}: model {self.name!r} is first order; it has no inverse dynamics")

    @property
    def forward_dynamics(self) -> ca.Function:
        """q̈ = H⁻¹(q)(u − h(q, q̇)) — or H⁻¹(B u − h) with an input matrix — as a Function
        (q, qd, u, p) -> qdd (u has nu entries)."""
        self._need_order2("forward_dynamics")
        return self._qdd

    @property
    def inverse_dynamics(self) -> ca.Function:
        """Q = H(q)q̈ + h(q, q̇), the generalized forces (= u without input matrix), as a Function
        (q, qd, qdd, p) -> u."""
        self._need_order2("inverse_dynamics")
        return self._inverse

    @property
    def mass_matrix(self) -> ca.Function:
        """H(q) = ∂u/∂q̈, derived by AD: Function (q, qd, p) -> H."""
        self._need_order2("mass_matrix")
        return self._mass

    @property
    def bias(self) -> ca.Function:
        """h(q, q̇) = u(q̈ = 0), derived by AD: Function (q, qd, p) -> h."""
        self._need_order2("bias")
        return self._bias

    def euler_step(self, x, u, p, dt):
        """One explicit Euler step x⁺ = x + dt·f(x, u; p) (thesis 3.26/3.27); symbolic or numeric."""
        return x + dt * self._xdot(x, u, p)

    def position(self, x):
        """The coordinates q of a state x (the whole state for an order-1 model)."""
        return x[: self.nq]

    def check_state(self, x: "np.ndarray | Sequence[float]", what: str = "x") -> np.ndarray:
        """A finite state vector of length nx, or ValueError naming ``what``."""
        return finite_vector(what, x, self.nx, f"values ({self._state_names()})")

    def _state_names(self) -> str:
        if self.order == 2:
            return ", ".join(list(self.coordinates) + [f"d{c}" for c in self.coordinates])
        return ", ".join(self.coordinates)

    def describe(self) -> str:
        lines = [f"model {self.name} (order {self.order}): coordinates {list(self.coordinates)}, controls {list(self.controls)}"]
        for k, par in self.parameters.items():
            lines.append(f"  {k:10s} = {par.value:<12.6g} {par.description}")
        lines.append(f"  variants: {', '.join(self.variants)}")
        return "\n".join(lines)


def _ident(name: str) -> str:
    """A CasADi-valid Function name prefix from a free-form model name."""
    import re
    out = re.sub(r"[^0-9A-Za-z]+", "_", name).strip("_") or "model"
    return out if out[0].isalpha() else f"m_{out}"


def _input_matrix(spec, q: ca.SX, pdict: dict, n: int, nu: int) -> ca.SX:
    """B as an SX (nq × nu) from numbers or a callable B(q, p); shape and finiteness checked."""
    if callable(spec):
        B = call_user("input_matrix", spec, q, pdict, returns=Returns("matrix", shape=(n, nu), what=f"{n}×{nu}: "
                                                                                                 "coordinates × controls"))
        B = ca.SX(B) if not isinstance(B, ca.SX) else B
    else:
        try:
            arr = np.asarray(spec, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"input_matrix: expected a finite {n}×{nu} matrix of numbers or a function B(q, p), got "
                             f"{spec!r}") from None
        if arr.ndim == 1 and nu == 1:
            arr = arr.reshape(-1, 1)
        if arr.ndim != 2 or not np.all(np.isfinite(arr)):
            raise ValueError(f"input_matrix: expected a finite {n}×{nu} matrix, got {np.asarray(spec).tolist()}")
        B = ca.SX(ca.DM(arr))
    if B.shape != (n, nu):
        raise ValueError(f"input_matrix: expected shape {n}×{nu} (coordinates × controls), got {B.shape[0]}×{B.shape[1]}")
    return B
