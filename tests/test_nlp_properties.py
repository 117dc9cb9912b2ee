"""Solvers decide by what an NLP has, never by the formulation's name.

The decisions and reasons of every solver on the built-in formulations are pinned here (the
pairs of ``tests/test_methods.py`` stand on them); throw-away formulations registered for one
test — multiple shooting under another name, multiple shooting without its stage layout, the
folded and the controls-only NLPs under other names — are accepted and refused by exactly the
same rules, so a new formulation needs no solver file edited. And no solver module spells a
formulation's name.
"""
from __future__ import annotations

import ast
import dataclasses
import re
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import workbench as wb
from workbench import costs
from workbench.core.formulations.base import FORMULATIONS, Formulation
from workbench.core.solvers.base import SOLVERS
from workbench.experiments.problems import load_problem

SOLVERS_DIR = Path(wb.__file__).resolve().parent / "core" / "solvers"

UNCONSTRAINED = ("needs an unconstrained NLP, no equality constraints (the embedded formulation; bounds and "
                 "path constraints are handled)")
STAGES = "needs the stage structure of multiple shooting (the constrained formulation)"
RICCATI = "needs the embedded formulation of a horizon problem (its stages)"
PEER = "a peer of the whole horizon problem: offered once, on the constrained formulation"
FOLDED_IPOPT = "G = Σ|g|^β has a vanishing gradient on its zero set (no constraint qualification)"
FOLDED_SQP = "G = Σ|g|^β has a vanishing gradient on its zero set; the linearised QP constraint is void"
RG_NEEDS_G = "needs equality constraints (constrained or single-constraint formulation)"
RG_BOUNDS = ("handles equality constraints only, and bounds on the single reduction (no inequality rows; the "
             "single-constraint formulation folds them into G): use the constrained formulation with ipopt/sqp-osqp, "
             "or the embedded one with a Newton-family solver")


def _pendulum(bounded: bool = False) -> wb.HorizonProblem:
    """A damped pendulum, HL = 5 (as in tests/test_methods.py); ``bounded``: |u| ≤ 1.5."""
    model = wb.Model.from_inverse_dynamics(
        "damped-pendulum", ["q"], {"m": 1.0, "l": 0.5, "g": 9.81, "c": 0.4},
        lambda q, qd, qdd, p: [p["m"] * p["l"] ** 2 * qdd[0] + p["c"] * qd[0]
                               + p["m"] * p["g"] * p["l"] * ca.sin(q[0])])
    return wb.HorizonProblem(model, 5, 0.05, lambda q, qr: costs.quadratic(qr - q, 0.05),
                             lambda u: costs.quadratic(u, 2.0), reference=lambda t: [0.8 * np.sin(2 * t)],
                             control_bounds=(-1.5, 1.5) if bounded else None)


def _expected(solver: str, reason: str) -> str:
    """do-mpc is optional: without it, it refuses every NLP for that reason instead."""
    from workbench.core.solvers.do_mpc import do_mpc_available
    if solver == "do-mpc" and not do_mpc_available():
        return "do-mpc is not installed (pip install 'ocp-workbench[peers]')"
    return reason


# solver → (constrained, single-constraint, embedded) refusal on the horizon pendulum ("" = accepted)
HORIZON = {
    "ipopt": ("", FOLDED_IPOPT, ""),
    "sqp-osqp": ("", FOLDED_SQP, ""),
    "fatrop": ("", STAGES, STAGES),
    "sqp-hpipm": ("", STAGES, STAGES),
    "reduced-gradient": ("", "", RG_NEEDS_G),
    "gradient-newton": (UNCONSTRAINED, UNCONSTRAINED, ""),
    "gradient-descent": (UNCONSTRAINED, UNCONSTRAINED, ""),
    "newton-compiled": (UNCONSTRAINED, UNCONSTRAINED, ""),
    "riccati-newton": (RICCATI, RICCATI, ""),
    "do-mpc": ("", PEER, PEER),
}
# on the static toy problem (embedded does not apply to a static problem)
STATIC = {**{s: (UNCONSTRAINED, UNCONSTRAINED) for s in ("gradient-newton", "gradient-descent", "newton-compiled")},
          "ipopt": ("", FOLDED_IPOPT), "sqp-osqp": ("", FOLDED_SQP), "fatrop": (STAGES, STAGES),
          "sqp-hpipm": (STAGES, STAGES), "reduced-gradient": ("", ""), "riccati-newton": (RICCATI, RICCATI),
          "do-mpc": (PEER, PEER)}


def _why(formulation: str, solver: str, problem) -> str:
    return SOLVERS.get(solver).applies_to(wb.build_nlp(problem, formulation))[1]


def test_every_solver_decides_the_builtin_formulations_as_pinned():
    assert set(HORIZON) == set(STATIC) == set(SOLVERS.names())
    pendulum, toy = _pendulum(), load_problem("toy").scenario().build()
    for solver, reasons in HORIZON.items():
        for formulation, reason in zip(("constrained", "single-constraint", "embedded"), reasons):
            assert _why(formulation, solver, pendulum) == _expected(solver, reason), (formulation, solver)
    for solver, reasons in STATIC.items():
        for formulation, reason in zip(("constrained", "single-constraint"), reasons):
            assert _why(formulation, solver, toy) == _expected(solver, reason), (formulation, solver)
    # a bound on w: the reduced gradient refuses it, the others decide as without
    assert _why("constrained", "reduced-gradient", _pendulum(bounded=True)) == RG_BOUNDS
    assert _why("constrained", "ipopt", _pendulum(bounded=True)) == ""


def test_the_builtin_formulations_state_their_properties():
    pendulum = _pendulum()
    c, s, e = (wb.build_nlp(pendulum, f) for f in ("constrained", "single-constraint", "embedded"))
    assert (c.dynamics_defects, c.folded_constraint, c.controls_only) == (True, False, False)
    assert c.stages is not None and c.n_g == pendulum.model.nx * pendulum.n_controls
    assert (s.dynamics_defects, s.folded_constraint, s.controls_only, s.stages, s.n_g) == (False, True, False, None, 1)
    assert (e.dynamics_defects, e.folded_constraint, e.controls_only, e.stages, e.n_g) == (False, False, True, None, 0)
    toy = load_problem("toy").scenario().build()
    sc, ss = wb.build_nlp(toy, "constrained"), wb.build_nlp(toy, "single-constraint")
    assert not (sc.dynamics_defects or sc.folded_constraint or sc.controls_only or sc.is_horizon) and sc.n_g > 1
    assert ss.folded_constraint and ss.n_g == 1 and not ss.is_horizon


def test_inconsistent_claims_are_refused_when_the_nlp_is_made():
    pendulum, toy = _pendulum(), load_problem("toy").scenario().build()
    c = wb.build_nlp(pendulum, "constrained")
    with pytest.raises(ValueError, match=f"folded_constraint needs exactly one equality row, g has {c.n_g}"):
        dataclasses.replace(c, dynamics_defects=False, stages=None, folded_constraint=True)
    with pytest.raises(ValueError, match="dynamics_defects and controls_only exclude each other"):
        dataclasses.replace(c, controls_only=True)
    with pytest.raises(ValueError, match="a stage layout describes dynamics defects"):
        dataclasses.replace(c, dynamics_defects=False)
    with pytest.raises(ValueError, match="controls_only needs a horizon problem and no equality rows"):
        dataclasses.replace(wb.build_nlp(toy, "constrained"), controls_only=True)
    with pytest.raises(ValueError, match="dynamics_defects needs a horizon problem with equality rows"):
        dataclasses.replace(wb.build_nlp(pendulum, "embedded"), controls_only=False, dynamics_defects=True)


def _variant(name: str, of: str, **changes):
    """A throw-away formulation: ``of``'s NLP under ``name``, with ``changes`` to its fields."""
    class Variant(Formulation):
        options = FORMULATIONS.get(of).options

        @classmethod
        def applies_to(cls, problem):
            return FORMULATIONS.get(of).applies_to(problem)

        @classmethod
        def build(cls, problem, **options):
            return dataclasses.replace(FORMULATIONS.get(of).build(problem, **options), formulation=cls.name, **changes)

    FORMULATIONS.register(name)(Variant)
    return Variant


# throw-away formulation → (the built-in one it copies, field changes, solvers it must refuse
# beyond those the copied one refuses, with the reason)
VARIANTS = {
    "shooting-twin": ("constrained", {}, {}),
    "shooting-unstaged": ("constrained", {"stages": None}, {"fatrop": STAGES, "sqp-hpipm": STAGES}),
    "folded-twin": ("single-constraint", {}, {}),
    "controls-twin": ("embedded", {}, {}),
}


@pytest.mark.parametrize("name", VARIANTS)
def test_a_new_formulation_is_decided_by_its_properties(name):
    of, changes, refused = VARIANTS[name]
    with FORMULATIONS.scope():
        _variant(name, of, **changes)
        assert name in FORMULATIONS.names()
        for problem in (_pendulum(), _pendulum(bounded=True), load_problem("toy").scenario().build()):
            if not FORMULATIONS.get(of).applies_to(problem)[0]:
                with pytest.raises(ValueError, match=f"formulation {name!r} does not apply"):
                    wb.build_nlp(problem, name)
                continue
            nlp, original = wb.build_nlp(problem, name), wb.build_nlp(problem, of)
            assert nlp.formulation == name
            for solver in SOLVERS.names():
                expected = original_why = SOLVERS.get(solver).applies_to(original)[1]
                if solver in refused and not original_why:
                    expected = refused[solver]
                assert SOLVERS.get(solver).applies_to(nlp)[1] == expected, (name, solver)
    assert name not in FORMULATIONS.names()  # unregistered on leaving the scope


@pytest.mark.parametrize("name, solver", [("shooting-twin", "ipopt"), ("shooting-unstaged", "sqp-osqp"),
                                          ("folded-twin", "reduced-gradient"), ("controls-twin", "riccati-newton")])
def test_a_new_formulation_solves_as_the_one_it_copies(name, solver):
    """Same NLP under another name: the same solution (the folded twin takes the single
    reduction, not the sequential one; the controls-only twin riccati-newton's stages)."""
    of, changes, _ = VARIANTS[name]
    problem = _pendulum()
    p = problem.pack(problem.start_state(0.4), problem.reference_window(None, 0.4))
    options = {"jit": False} if "jit" in SOLVERS.get(solver).options else {}
    if solver == "reduced-gradient":
        options.update(a1=1.0, a2=1e-3, eps=1e-12, gtol=1e-7, adaptive_step=True, a2_min=1e-6, a2_max=1.0, max_iter=20)
    with FORMULATIONS.scope():
        _variant(name, of, **changes)
        new = wb.solve(wb.build_nlp(problem, name), solver, p=p, **options)
    ref = wb.solve(wb.build_nlp(problem, of), solver, p=p, **options)
    assert new.formulation == name and ref.formulation == of
    assert np.array_equal(new.w, ref.w) and new.cost == ref.cost and new.iterations == ref.iterations
    assert new.status == ref.status and new.success == ref.success
    if solver == "reduced-gradient":  # decided by folded_constraint, not by the name
        assert new.extra["mode"] == ref.extra["mode"] == "single"
    if solver != "reduced-gradient":
        assert new.success and new.max_violation <= problem.feasibility_tol


def test_no_solver_module_names_a_formulation():
    """Neither a string constant nor quoted text in a docstring or comment of
    workbench/core/solvers/ is a formulation's name."""
    names = set(FORMULATIONS.names())
    assert {"constrained", "single-constraint", "embedded"} <= names
    quoted = re.compile("|".join(rf"[\"'`]{re.escape(n)}[\"'`]" for n in sorted(names)))
    found = []
    for path in sorted(SOLVERS_DIR.glob("*.py")):
        source = path.read_text(encoding="utf-8")
        found += [f"{path.name}: {node.value!r}" for node in ast.walk(ast.parse(source))
                  if isinstance(node, ast.Constant) and node.value in names]
        found += [f"{path.name}:{source.count(chr(10), 0, m.start()) + 1}: {m.group()}" for m in quoted.finditer(source)]
    assert not found, "formulation names in solver modules:\n" + "\n".join(found)
    assert quoted.search('if nlp.formulation == "single-constraint":')  # the check sees what it looks for
