"""The test that binds the methods (after rockit's ``tests/test_methods.py``).

Every registered formulation × solver pair that ``applies_to`` accepts solves the same shared
problems from the same start, and is held to constrained/IPOPT's optimum J*, u*:

* a method that reports success reached it: |J − J*| ≤ TOL_COST·|J*| and
  max|u − u*| ≤ TOL_U·max|u*| (x for a static problem), its violation within the problem's
  feasibility tolerance — no silent wrong answers;
* every pair converges except those a case lists in ``fails`` (with the reason), and those must
  report failure (the list can only shrink: a pair that starts converging fails here until it
  is taken off).

The cases: the toy problem (2.4) and Furuta's default scenario with the methods' options as
those problems configure them, and a damped pendulum with a control penalty (HL = 5), once free
and once with an active control bound; then the constraint data on the same pendulum (HL = 6):
an active state bound, an active path constraint and a terminal cost; and the general problem
data: an initial state, a stage cost on (x, u), a control-rate cost with an active rate bound
from a previous control, an active terminal constraint. A subset runs compiled as well as in the
virtual machine and must give the same optimum. Then the meta-tests: every formulation and solver
converges on some case (every other plug-in kind is run by tests/test_plugins_run.py), and every field of
every options class is documented.
"""
from __future__ import annotations

import dataclasses
import importlib
import pkgutil
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, Callable

import casadi as ca
import numpy as np
import pytest

import workbench as wb
from workbench import costs
from workbench.experiments.problems import load_problem

TOL_COST = 1e-6  # relative to |J*|
TOL_U = 1e-5  # relative to max|u*| (max|x*| for a static problem)


@dataclass(frozen=True)
class Case:
    """A shared problem: ``build()`` → problem, the instance at ``t0``; ``options`` per
    (formulation, solver); ``fails``: the pairs that must report failure, with the reason."""

    build: Callable[[], Any]
    t0: float = 0.0
    options: dict = field(default_factory=dict)
    fails: dict = field(default_factory=dict)


def _pendulum(bounded: bool = False) -> wb.HorizonProblem:
    """m l² q̈ + c q̇ + m g l sin q = u, HL = 5, Δt = 0.05 s, tracking 0.8 sin 2t with a control
    penalty (so J* > 0 and u* is a trade); ``bounded``: |u| ≤ 1.5 N·m, active at the optimum."""
    model = wb.Model.from_inverse_dynamics(
        "damped-pendulum", ["q"], {"m": 1.0, "l": 0.5, "g": 9.81, "c": 0.4},
        lambda q, qd, qdd, p: [p["m"] * p["l"] ** 2 * qdd[0] + p["c"] * qd[0]
                               + p["m"] * p["g"] * p["l"] * ca.sin(q[0])])
    return wb.HorizonProblem(model, 5, 0.05, lambda q, qr: costs.quadratic(qr - q, 0.05),
                             lambda u: costs.quadratic(u, 2.0), reference=lambda t: [0.8 * np.sin(2 * t)],
                             control_bounds=(-1.5, 1.5) if bounded else None,
                             name="damped-pendulum-bounded" if bounded else "damped-pendulum")


def _pendulum_constraints(mixed: bool) -> wb.HorizonProblem:
    """The pendulum at HL = 6 with a state bound, a path constraint and a terminal cost
    2 (q(HL) − q^N(HL))². ``mixed``: |q̇| ≤ 0.85 rad/s (active at x(2)) and u − 1 − 2q ≤ 0 on the
    pair (x(i+1), u(i)) (active at the second pair; not stage-wise for fatrop/HPIPM); else
    |q̇| ≤ 0.75 (active at x(2)) and the state-only q² + 0.2 q̇ − 0.55 ≤ 0 (active at x(4))."""
    base, v = _pendulum(), 0.85 if mixed else 0.75
    path = (lambda q, qd, u, p: u[0] - 1.0 - 2.0 * q[0]) if mixed else (
        lambda q, qd, u, p: q[0] ** 2 + 0.2 * qd[0] - 0.55)
    return wb.HorizonProblem(base.model, 6, 0.05, base.state_cost, base.control_cost, reference=base.reference,
                             state_bounds=([-np.inf, -v], [np.inf, v]), path_constraints=path,
                             terminal_cost=lambda q, qd, qr: 2.0 * (q[0] - qr[0]) ** 2,
                             name="pendulum-path-mixed" if mixed else "pendulum-path-state")


def _pendulum_ocp() -> wb.HorizonProblem:
    """The pendulum at HL = 6 as a general OCP: x0 = (0.3, 0), L(x, u) = 20 (q − q^N)² + 0.1 q̇² +
    0.02 u², R(Δu) = 0.5 Δu² with |Δu| ≤ 0.6 from u(0) = 1 (active at the first control), the
    terminal constraint q(HL) ≤ 0.33 (active); no state cost."""
    base = _pendulum()
    return wb.HorizonProblem(base.model, 6, 0.05, reference=base.reference, initial_state=[0.3, 0.0],
                             stage_cost=lambda x, u, qr, p: 20 * (x[0] - qr[0]) ** 2 + 0.1 * x[1] ** 2 + 0.02 * u[0] ** 2,
                             control_rate_cost=lambda du: 0.5 * du[0] ** 2, control_rate_bounds=(-0.6, 0.6),
                             previous_control=[1.0], terminal_constraints=lambda q, qd, qr, p: q[0] - 0.33,
                             name="pendulum-ocp")


def _first_order_regulation() -> wb.HorizonProblem:
    """A first-order model (ẋ = v, v̇ = −0.3 v + u) regulated from x0 = (1, 0) by a stage cost
    alone, ‖x‖² + 0.1 u², |u| ≤ 0.5 (active), HL = 8 — no reference, no terminal cost."""
    m = wb.Model.from_state_space("double-integrator", ["x", "v"], ["u"], {"c": 0.3},
                                  lambda x, u, p: [x[1], -p["c"] * x[1] + u[0]])
    return wb.HorizonProblem(m, 8, 0.1, initial_state=[1.0, 0.0], control_bounds=(-0.5, 0.5),
                             stage_cost=lambda x, u, qr, p: ca.sumsqr(x) + 0.1 * ca.sumsqr(u), name="first-order")


def _own_options(problem: str) -> dict:
    """The solver options a problem's methods list gives each pair (its first entry per pair)."""
    out: dict = {}
    for m in load_problem(problem).methods or ():
        out.setdefault((m.formulation, m.solver), dict(m.solver_options))
    return out


_RG_PENDULUM = dict(a1=1.0, a2=1e-3, eps=1e-12, gtol=1e-7, adaptive_step=True, a2_min=1e-6, a2_max=1.0,
                    max_iter=300)
_PENDULUM_OPTIONS = {("constrained", "reduced-gradient"): _RG_PENDULUM,
                     ("single-constraint", "reduced-gradient"): {**_RG_PENDULUM, "eps": 1e-20, "max_iter": 60},
                     ("embedded", "gradient-descent"): {"alpha_max": 0.5, "gtol": 1e-7}}
_FURUTA = load_problem("furuta").scenario()
_OSQP, _GD, _RG1 = ("constrained", "sqp-osqp"), ("embedded", "gradient-descent"), ("single-constraint", "reduced-gradient")
_OSQP_WHY = ("OSQP (first-order ADMM) does not solve the first QP to eps = 1e-10 within 4000 iterations; at 1e-6 "
             "the SQP stalls above its 1e-8 tolerance")
_GD_WHY = "the augmented-Lagrangian outer loop's inner gradient descent runs out of its 1000 steps"
_RG1_WHY = "the Newton–Raphson projection onto G = 0 with the folded inequalities does not reach eps"

CASES = {
    "toy": Case(lambda: load_problem("toy").scenario().build(), options=_own_options("toy")),
    "furuta": Case(_FURUTA.build, t0=_FURUTA.t0, options=_own_options("furuta"), fails={
        ("constrained", "reduced-gradient"): "300 reduced-gradient steps (the problem's budget) stop 1e-4 short",
        ("single-constraint", "reduced-gradient"): "likewise, and G = Σg² reaches |g| only ≈ sqrt(eps)",
        ("embedded", "gradient-descent"): "the thesis' α_max = 1e-8 needs far more than 1000 steps"}),
    "pendulum": Case(_pendulum, t0=0.4, options=_PENDULUM_OPTIONS, fails={
        ("single-constraint", "reduced-gradient"): "G = Σg² stalls in the infeasibility noise (the documented "
                                                   "trap); capped at 60 steps here"}),
    "pendulum-bounded": Case(lambda: _pendulum(bounded=True), t0=0.4, options=_PENDULUM_OPTIONS, fails={
        ("single-constraint", "reduced-gradient"): "as on the pendulum; the control box is projected"}),
    "pendulum-path-state": Case(lambda: _pendulum_constraints(mixed=False), t0=0.4, options=_PENDULUM_OPTIONS,
                                fails={_OSQP: _OSQP_WHY, _GD: _GD_WHY, _RG1: _RG1_WHY}),
    "pendulum-path-mixed": Case(lambda: _pendulum_constraints(mixed=True), t0=0.4, options=_PENDULUM_OPTIONS,
                                fails={_GD: _GD_WHY, _RG1: _RG1_WHY}),
    "first-order": Case(_first_order_regulation, options=_PENDULUM_OPTIONS,
                        fails={_RG1: "60 steps stop 1e-5 short of the optimum"}),
    "pendulum-ocp": Case(_pendulum_ocp, t0=0.4, options=_PENDULUM_OPTIONS,
                         fails={_OSQP: _OSQP_WHY, _GD: _GD_WHY, _RG1: "60 steps from a start off the rate box"}),
}


@lru_cache(maxsize=None)
def _problem(case: str):
    return CASES[case].build()


def _instance(case: str) -> np.ndarray:
    prob, t0 = _problem(case), CASES[case].t0
    if isinstance(prob, wb.HorizonProblem):
        return prob.pack(prob.start_state(t0), prob.reference_window(None, t0))
    return prob.parameter_values()


@lru_cache(maxsize=None)
def _applicability(case: str) -> dict[tuple[str, str], str]:
    """(formulation, solver) → "" where both ``applies_to`` accept, else the refusal."""
    prob, out = _problem(case), {}
    for f in wb.FORMULATIONS.names():
        ok, why = wb.FORMULATIONS.get(f).applies_to(prob)
        nlp = wb.build_nlp(prob, f) if ok else None
        for s in wb.SOLVERS.names():
            out[(f, s)] = why if not ok else wb.SOLVERS.get(s).applies_to(nlp)[1]
    return out


def _is_peer(solver: str) -> bool:
    """A peer (do-mpc) solves its own discretisation of the horizon problem, not this NLP."""
    return bool(getattr(wb.SOLVERS.get(solver), "peer", False))


def _pairs(peers: bool = False) -> list[tuple[str, str, str]]:
    return [(c, f, s) for c in CASES for (f, s), why in _applicability(c).items()
            if not why and _is_peer(s) == peers]


@lru_cache(maxsize=None)
def _result(case: str, formulation: str, solver: str):
    options = dict(CASES[case].options.get((formulation, solver), {}))
    if "jit" in wb.SOLVERS.get(solver).options:
        options["jit"] = False  # compile time would dominate these small solves
    return wb.solve(wb.build_nlp(_problem(case), formulation), solver, p=_instance(case), **options)


def _distance(case: str, res) -> tuple[float, float]:
    """(relative cost gap, relative max deviation of u, or of x for a static problem) from J*, u*."""
    ref = _result(case, "constrained", "ipopt")
    a, b = (res.u, ref.u) if ref.u is not None else (res.x, ref.x)
    if not res.finite or a is None or np.shape(a) != np.shape(b):
        return float("inf"), float("inf")
    return abs(res.cost - ref.cost) / abs(ref.cost), float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def _reaches(case: str, res) -> bool:
    gap, du = _distance(case, res)
    return gap <= TOL_COST and du <= TOL_U


@pytest.mark.parametrize("case, formulation, solver", _pairs(), ids=lambda v: v)
def test_method_reaches_the_optimum_or_reports_failure(case, formulation, solver):
    ref = _result(case, "constrained", "ipopt")
    assert ref.success, f"{case}: the reference constrained/ipopt failed: {ref.message}"
    res = _result(case, formulation, solver)
    gap, du = _distance(case, res)
    where = f"{case}: {formulation}/{solver} ({res.status}: {res.message}; gap {gap:.2g}, Δu {du:.2g})"
    assert not res.success or (gap <= TOL_COST and du <= TOL_U), f"reports success away from the optimum: {where}"
    assert not res.success or res.max_violation <= _problem(case).feasibility_tol, where
    if (formulation, solver) in CASES[case].fails:
        assert not res.success, f"now converges — take it off the case's fails: {where}"
    else:
        assert res.success, f"did not converge: {where}"


@pytest.mark.parametrize("case, formulation, solver", _pairs(peers=True) or [pytest.param(
    "-", "-", "-", marks=pytest.mark.skip(reason="no peer installed (pip install 'ocp-workbench[peers]')"))],
    ids=lambda v: v)
def test_a_peer_never_beats_the_optimum_of_the_problem(case, formulation, solver):
    """A peer's controls are costed on the workbench's own roll-out and J: whatever its own
    discretisation, a feasible answer cannot be cheaper than J* (and success means feasible)."""
    ref, res = _result(case, "constrained", "ipopt"), _result(case, formulation, solver)
    assert res.finite, res.message
    if res.success:
        assert res.max_violation <= _problem(case).feasibility_tol
        assert res.cost >= ref.cost * (1 - 1e-8), f"{case}: {solver} cost {res.cost} below J* {ref.cost}"


def test_the_shared_optima_are_not_trivial():
    """J* > 0 with a real trade between tracking and effort, and the bound active where set."""
    for case in CASES:
        ref = _result(case, "constrained", "ipopt")
        assert ref.success and ref.cost > 1e-6, case
    free, bounded = _result("pendulum", "constrained", "ipopt"), _result("pendulum-bounded", "constrained", "ipopt")
    assert np.max(np.abs(free.u)) > 2.0 and np.max(np.abs(bounded.u)) == pytest.approx(1.5, abs=1e-6)
    assert bounded.cost > free.cost * 1.1
    assert np.max(np.abs(_result("furuta", "constrained", "ipopt").u)) > 1e-2


def test_every_formulation_and_solver_converges_on_some_case():
    reached = {(f, s) for c, f, s in _pairs() if _result(c, f, s).success and _reaches(c, _result(c, f, s))}
    assert not set(wb.FORMULATIONS.names()) - {f for f, _ in reached}
    assert not {s for s in wb.SOLVERS.names() if not _is_peer(s)} - {s for _, s in reached}


def test_refused_pairs_say_why():
    for case in CASES:
        assert all(isinstance(why, str) for why in _applicability(case).values())
        refused = {pair: why for pair, why in _applicability(case).items() if why}
        assert all(len(why) > 10 for why in refused.values()), refused
        assert not set(CASES[case].fails) & set(refused), f"{case}: a listed failure does not apply"
        assert not set(CASES[case].options) - set(_applicability(case)), f"{case}: options for unknown pairs"


# ---------------------------------------------------------------------------------------------- meta-tests
@lru_cache(maxsize=None)
def _import_everything() -> None:
    for info in pkgutil.walk_packages(wb.__path__, "workbench."):
        importlib.import_module(info.name)
    from workbench.experiments.problems import load_builtins
    load_builtins()


def _subclasses(cls: type) -> set[type]:
    out = set(cls.__subclasses__())
    for sub in list(out):
        out |= _subclasses(sub)
    return out


def test_every_options_field_has_a_doc():
    from workbench.experiments.problems import all_experiments
    from workbench.experiments.identification.from_log import IdentifyOptions
    from workbench.experiments.options import Options
    from workbench.experiments.grid.study import all_studies

    _import_everything()
    classes = {c for c in _subclasses(Options) if dataclasses.is_dataclass(c)}
    listed = {e.options for e in all_experiments().values()} | {s.options for s in all_studies().values()}
    assert listed | {IdentifyOptions} <= classes
    undocumented = [f"{c.__module__}.{c.__name__}.{info.name}" for c in classes for info in c.fields()
                    if not info.doc.strip()]
    assert not undocumented, f"options fields without a doc: {sorted(undocumented)}"


#: pairs also run compiled (the solver's ``jit`` on): the constraint data through generated C
COMPILED = [("pendulum-path-state", "embedded", "newton-compiled"), ("pendulum-path-state", "embedded", "riccati-newton"),
            ("pendulum-path-state", "constrained", "fatrop"), ("pendulum-ocp", "embedded", "newton-compiled"),
            ("pendulum-ocp", "embedded", "riccati-newton"), ("pendulum-ocp", "constrained", "ipopt"),
            ("first-order", "embedded", "newton-compiled"), ("first-order", "embedded", "riccati-newton")]


@pytest.mark.parametrize("case, formulation, solver", COMPILED, ids=lambda v: v)
def test_compiled_methods_reach_the_same_optimum(case, formulation, solver):
    """The same pair with its ``jit`` on: compiled Functions built (or loaded from the cache) and the
    same optimum as IPOPT's, the same point as the virtual machine's within the tolerances."""
    assert wb.jit_available(), "no C compiler: the compiled subset cannot run"
    options = {**CASES[case].options.get((formulation, solver), {}), "jit": True}
    before = len(wb.compile_log())
    res = wb.solve(wb.build_nlp(_problem(case), formulation), solver, p=_instance(case), **options)
    made = wb.compile_log()[before:]
    assert made and all(e["mode"] in ("compiled", "cached", "memory") for e in made), made
    gap, du = _distance(case, res)
    assert res.success and gap <= TOL_COST and du <= TOL_U, f"{case}: {formulation}/{solver} compiled: {res.message}"
    assert res.max_violation <= _problem(case).feasibility_tol
    vm = _result(case, formulation, solver)
    assert np.max(np.abs(res.u - vm.u)) <= TOL_U * np.max(np.abs(vm.u))


def test_the_constraint_data_is_active_at_the_optimum():
    """Each constraint of the constraint cases binds at IPOPT's optimum (else the case tests nothing)."""
    state = _result("pendulum-path-state", "constrained", "ipopt")
    assert np.max(np.abs(state.qd[0, 1:])) == pytest.approx(0.75, abs=1e-7)
    path = state.q[0, 1:5] ** 2 + 0.2 * state.qd[0, 1:5] - 0.55  # the pairs (x(i+1), u(i)), i = 1..4
    assert np.max(path) == pytest.approx(0.0, abs=1e-7)
    mixed = _result("pendulum-path-mixed", "constrained", "ipopt")
    assert np.max(np.abs(mixed.qd[0, 1:])) == pytest.approx(0.85, abs=1e-7)
    assert np.max(mixed.u[0] - 1.0 - 2.0 * mixed.q[0, 1:-1]) == pytest.approx(0.0, abs=1e-7)
    ocp = _result("pendulum-ocp", "constrained", "ipopt")
    assert ocp.q[0, -1] == pytest.approx(0.33, abs=1e-7) and ocp.q[0, 0] == pytest.approx(0.3)
    assert np.max(np.abs(np.diff(np.r_[1.0, ocp.u[0]]))) == pytest.approx(0.6, abs=1e-7)
