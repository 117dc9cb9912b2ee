"""The real-time iteration (rti) of the compiled Newton solvers, and cold starts of riccati-newton.

Behaviour, not timings: an RTI call takes exactly its Newton steps, says it stopped by design
(status "rti", no success), reports its stationarity and violation, and is a plain converged
solve where its warm start is already optimal; the regularised Riccati step reaches IPOPT's
optimum from a cold start of an unstable system where the unregularised one does not. Runs in
CasADi's virtual machine (jit=False): the same Functions the solvers compile.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from workbench.core.formulations import build_nlp
from workbench.core.solvers import solve
from workbench_problems import furuta
from workbench_problems.examples import cartpole


def nlp_cost(nlp, w, p) -> float:
    return float(ca.Function("J", [nlp.w, nlp.p], [nlp.f])(w, p))


@pytest.fixture(scope="module")
def tradeoff():
    """Furuta's tradeoff scenario at HL 12, an instance off the reference and its optimum."""
    prob = furuta.build(effort=furuta.TRADEOFF["C_F"], horizon=12)
    x1 = prob.start_state(furuta.TRADEOFF["t0"])
    x1[:2] += 2e-3
    p = prob.pack(x1, prob.reference_window(None, furuta.TRADEOFF["t0"]))
    nlp = build_nlp(prob, "embedded")
    best = solve(build_nlp(prob, "constrained"), "ipopt", p=p)
    assert best.success
    return nlp, p, best


@pytest.mark.parametrize("solver", ["riccati-newton", "newton-compiled"])
def test_rti_takes_its_steps_and_says_it_stopped_by_design(tradeoff, solver):
    nlp, p, best = tradeoff
    w0 = np.zeros(nlp.n_w)
    one = solve(nlp, solver, w0=w0, p=p, jit=False, rti=True)
    full = solve(nlp, solver, w0=w0, p=p, jit=False)
    assert full.success and full.iterations >= 2  # the converged solve needs more than one step
    assert one.status == "rti" and not one.success and one.iterations == 1
    assert "stopped by design" in one.message and "stationarity" in one.message
    gn = one.extra["stationarity"]
    assert np.isfinite(gn) and gn > 1e-9  # reported at the returned point, not the tolerance
    assert one.max_violation == 0.0  # reported: the embedded roll-out has no defects
    assert full.cost <= one.cost < nlp_cost(nlp, w0, p)  # one step improves, the solve finishes
    two = solve(nlp, solver, w0=w0, p=p, jit=False, rti=True, rti_steps=2)
    assert two.iterations <= 2 and two.cost <= one.cost
    assert abs(full.cost - best.cost) <= 1e-6 * abs(best.cost)


@pytest.mark.parametrize("solver", ["riccati-newton", "newton-compiled"])
def test_rti_from_the_optimum_is_a_converged_solve(tradeoff, solver):
    nlp, p, _ = tradeoff
    full = solve(nlp, solver, p=p, jit=False)
    again = solve(nlp, solver, w0=full.w, p=p, jit=False, rti=True)
    assert again.success and again.status == "converged"
    assert again.cost == pytest.approx(full.cost, rel=1e-12)


def test_rti_refuses_the_augmented_lagrangian_and_bad_step_counts(tradeoff):
    prob = furuta.build(effort=furuta.TRADEOFF["C_F"], horizon=8)
    constrained = type(prob)(prob.model, 8, prob.dt, prob.state_cost, prob.control_cost, variant="heavy",
                             reference=prob.reference, path_constraints=lambda q, qd, u, pm: [qd[0] - 1.0])
    nlp = build_nlp(constrained, "embedded")
    p = constrained.pack(constrained.start_state(0.3), constrained.reference_window(None, 0.3))
    with pytest.raises(ValueError, match="rti"):
        solve(nlp, "riccati-newton", p=p, jit=False, rti=True)
    with pytest.raises(ValueError, match="rti_steps"):
        solve(tradeoff[0], "newton-compiled", p=tradeoff[1], jit=False, rti=True, rti_steps=0)


def test_regularised_step_reaches_the_ipopt_optimum_from_a_cold_start_where_the_plain_one_does_not():
    """The upright cart-pole (unstable) over 2 s, from zero force: the exact Newton model is
    indefinite along the falling roll-out; the regularised one (DDP model, Levenberg–Marquardt
    shift, closed-loop trials) converges to the optimum constrained/IPOPT finds. Single shooting
    alone: the default's gap-tolerant restart would rescue the plain one too."""
    prob = cartpole.build(None, horizon=100, dt=0.02)
    rng = np.random.default_rng(1)
    x1 = prob.start_state(0.0)
    x1[:2] += rng.normal(0.0, 0.1, 2)
    x1[2:] += rng.normal(0.0, 0.3, 2)
    p = prob.pack(x1, prob.reference_window(None, 0.0))
    emb, ms = build_nlp(prob, "embedded"), build_nlp(prob, "constrained")
    w0 = np.zeros(emb.n_w)
    reg = solve(emb, "riccati-newton", w0=w0, p=p, jit=False, max_iter=100, shooting="single")
    plain = solve(emb, "riccati-newton", w0=w0, p=p, jit=False, max_iter=100, regularize=False, shooting="single")
    ref = solve(ms, "ipopt", w0=ms.guess_from_controls(w0.reshape(1, -1), p), p=p)
    assert ref.success and reg.success, reg.message
    assert not plain.success
    assert abs(reg.cost - ref.cost) <= 1e-6 * abs(ref.cost)
    assert np.max(np.abs(reg.u - ref.u)) <= 1e-4 * max(1.0, np.max(np.abs(ref.u)))
