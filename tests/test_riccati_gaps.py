"""The gap-tolerant (multiple-shooting) phase of riccati-newton: cold starts of an unstable
system converge where single shooting does not, to the optimum constrained/IPOPT finds; the
default "auto" changes nothing where single shooting succeeds; what it does not cover is refused.

In CasADi's virtual machine (jit=False): the same Functions the solver compiles.
"""
from __future__ import annotations

import dataclasses
from functools import lru_cache

import numpy as np
import pytest

import workbench as wb
from workbench import build_nlp, solve
from workbench.core.solvers import riccati_gaps
from workbench_problems import furuta
from workbench_problems.examples import cartpole

VM = {"jit": False, "max_iter": 100}


def _fallen_cartpole(seed: int, horizon: int = 100, bounded: bool = False):
    """The upright cart-pole over 1 s (Δt = 10 ms) from a perturbed upright state, as
    benchmarks/cold_start.py draws it: zero force lets the pole fall. ``bounded``: |F| ≤ F_MAX."""
    prob = cartpole.build(horizon=horizon, dt=0.01) if bounded else cartpole.build(None, horizon=horizon, dt=0.01)
    rng = np.random.default_rng(seed)
    x1 = prob.start_state(0.0)
    x1[:2] += rng.normal(0.0, 0.1, 2)
    x1[2:] += rng.normal(0.0, 0.3, 2)
    return prob, prob.pack(x1, prob.reference_window(None, 0.0))


@pytest.fixture(scope="module")
def cold():
    prob, p = _fallen_cartpole(0)
    emb, ms = build_nlp(prob, "embedded"), build_nlp(prob, "constrained")
    w0 = np.zeros(emb.n_w)
    ref = solve(ms, "ipopt", w0=ms.guess_from_controls(w0.reshape(1, -1), p), p=p)
    assert ref.success
    return emb, p, w0, ref


def test_the_gap_tolerant_phase_converges_where_single_shooting_does_not(cold):
    emb, p, w0, ref = cold
    single = solve(emb, "riccati-newton", w0=w0, p=p, shooting="single", **VM)
    multiple = solve(emb, "riccati-newton", w0=w0, p=p, shooting="multiple", **VM)
    assert not single.success and single.status == "max_iter"
    assert multiple.success, multiple.message
    assert abs(multiple.cost - ref.cost) <= 1e-8 * abs(ref.cost)
    assert np.max(np.abs(multiple.u - ref.u)) <= 1e-5 * max(1.0, np.max(np.abs(ref.u)))
    info = multiple.extra["shooting"]
    assert info["mode"] == "multiple" and not info["restarted"] and info["gap_phase_status"] == "closed"
    assert info["gap_phase_gap"] <= 1e-9 and 0 < info["gap_phase_iterations"] < multiple.iterations <= 30


def test_auto_restarts_with_gaps_and_counts_both_attempts(cold):
    emb, p, w0, ref = cold
    auto = solve(emb, "riccati-newton", w0=w0, p=p, **VM)  # the default: shooting="auto"
    assert auto.success and abs(auto.cost - ref.cost) <= 1e-8 * abs(ref.cost)
    info = auto.extra["shooting"]
    assert info["restarted"] and auto.iterations >= VM["max_iter"] + info["gap_phase_iterations"]


def test_auto_is_single_shooting_where_that_succeeds():
    prob = furuta.build(effort=furuta.TRADEOFF["C_F"], horizon=12)
    nlp = build_nlp(prob, "embedded")
    p = prob.pack(prob.start_state(0.3), prob.reference_window(None, 0.3))
    auto = solve(nlp, "riccati-newton", p=p, jit=False)
    single = solve(nlp, "riccati-newton", p=p, jit=False, shooting="single")
    assert auto.success and auto.extra["shooting"] == {"mode": "single", "restarted": False}
    np.testing.assert_array_equal(auto.w, single.w)
    assert auto.iterations == single.iterations


def test_an_unfinished_phase_is_not_a_success(cold):
    emb, p, w0, _ = cold
    r = solve(emb, "riccati-newton", w0=w0, p=p, jit=False, max_iter=2, shooting="multiple")
    assert not r.success and r.status == "max_iter"
    assert "gap-tolerant multiple-shooting phase: max_iter" in r.message
    # the reported point is the roll-out of the returned controls: cost and violation of U itself
    assert r.max_violation == 0.0 and np.isfinite(r.cost)


def test_what_the_phase_does_not_cover_is_refused(cold):
    emb, p, w0, _ = cold
    with pytest.raises(ValueError, match="option shooting: expected one of"):
        solve(emb, "riccati-newton", p=p, jit=False, shooting="double")
    with pytest.raises(ValueError, match="real-time iteration"):
        solve(emb, "riccati-newton", p=p, jit=False, shooting="multiple", rti=True)
    base = cartpole.build(None, horizon=20, dt=0.01)
    rows = dataclasses.replace(base, path_constraints=lambda q, qd, u, pm: [qd[0] - 1.0])  # rows h
    nlp = build_nlp(rows, "embedded")
    pr = rows.pack(rows.start_state(0.0), rows.reference_window(None, 0.0))
    with pytest.raises(ValueError, match="without path constraints or state bounds"):
        solve(nlp, "riccati-newton", p=pr, jit=False, shooting="multiple")
    assert not riccati_gaps.applies(nlp)[0]
    auto = solve(nlp, "riccati-newton", p=pr, jit=False)  # "auto" is single shooting there
    assert "shooting" not in auto.extra


def test_with_a_control_box_the_barrier_phase_converges_where_single_shooting_does_not():
    """The cart-pole with |F| ≤ 2 N at HL 100 from zero force (seed 0: single shooting fails):
    the phase's barrier problems end at IPOPT's optimum with the bound active, run first
    ("multiple") or after the failed single-shooting solve ("auto")."""
    prob, p = _fallen_cartpole(0, bounded=True)
    emb, ms = build_nlp(prob, "embedded"), build_nlp(prob, "constrained")
    w0 = np.zeros(emb.n_w)
    ref = solve(ms, "ipopt", w0=ms.guess_from_controls(w0.reshape(1, -1), p), p=p)
    single = solve(emb, "riccati-newton", w0=w0, p=p, shooting="single", **VM)
    auto = solve(emb, "riccati-newton", w0=w0, p=p, **VM)
    multiple = solve(emb, "riccati-newton", w0=w0, p=p, shooting="multiple", **VM)
    assert ref.success and not single.success
    assert multiple.success and auto.success and auto.extra["shooting"]["restarted"], multiple.message
    assert abs(multiple.cost - ref.cost) <= 1e-8 * abs(ref.cost) and abs(auto.cost - ref.cost) <= 1e-8 * abs(ref.cost)
    assert np.max(np.abs(multiple.u)) == pytest.approx(cartpole.F_MAX, abs=1e-9)  # the bound is active


def test_the_filter_refuses_a_dominated_trial_and_asks_for_decrease_when_nearly_feasible():
    """The line search's rule (riccati_gaps module docstring): a trial must improve J or θ on
    every filter entry; once θ ≤ THETA_SWITCH and the step descends J, J must also fall by Armijo."""
    accept = riccati_gaps._acceptable
    filt = [(10.0, 1.0), (12.0, 0.5)]
    assert accept(9.0, 2.0, filt, 9.5, 0.7, -1.0)  # lower cost than every entry
    assert accept(20.0, 0.1, filt, 9.5, 0.7, -1.0)  # smaller gap than every entry
    assert accept(11.0, 0.8, filt, 9.5, 0.7, -1.0)  # better than (10, 1.0) in θ, than (12, 0.5) in J
    assert not accept(10.5, 1.2, filt, 9.5, 0.7, -1.0)  # worse than (10, 1.0) in both
    assert not accept(13.0, 0.6, filt, 9.5, 0.7, -1.0)  # worse than (12, 0.5) in both
    feasible = [(5.0, 0.0)]
    assert not accept(4.99995, 0.0, feasible, 5.0, 0.0, -1.0)  # lower, but not by Armijo's 1e-4 of the slope
    assert accept(4.9, 0.0, feasible, 5.0, 0.0, -1.0)
    assert not accept(5.1, 0.0, feasible, 5.0, 0.0, -1.0)
    # nearly feasible, a step that raises J to close the gaps (∇Jᵀδ > 0): the filter alone judges it
    assert accept(5.001, 1e-12, [(5.0, 5e-8)], 5.0, 5e-8, 1e-6)
    assert not accept(5.001, 6e-8, [(5.0, 5e-8)], 5.0, 5e-8, 1e-6)


@lru_cache(maxsize=None)
def _covered(problem: str, scenario: str):
    """(problem, its embedded NLP, the instance at t0) where the phase covers the scenario, else None."""
    scen = wb.load_problem(problem).scenario(scenario)
    prob = scen.build()
    if not isinstance(prob, wb.HorizonProblem) or not wb.FORMULATIONS.get("embedded").applies_to(prob)[0]:
        return None  # a static NLP: no stages
    nlp = build_nlp(prob, "embedded")
    if not riccati_gaps.applies(nlp)[0]:
        return None  # rows h: "auto" is single shooting there (test_what_the_phase_does_not_cover_is_refused)
    return prob, nlp, prob.pack(prob.start_state(scen.t0), prob.reference_window(None, scen.t0))


COVERED = [(p.name, s) for p in wb.list_problems() for s in p.scenarios if _covered(p.name, s) is not None]


def test_the_phase_covers_built_in_problems_of_every_kind():
    names = {p for p, _ in COVERED}
    assert {"cartpole", "furuta", "scara", "two-tanks", "quadrotor", "arm7-ik"} <= names and len(COVERED) >= 15


@pytest.mark.parametrize("problem, scenario", COVERED, ids=[f"{p}-{s}" for p, s in COVERED])
def test_every_built_in_problem_the_phase_covers_reaches_the_single_shooting_optimum(problem, scenario):
    """Every built-in horizon problem without rows h (a control box included), from its default guess:
    where single shooting converges, the gap-tolerant phase then the single-shooting solve
    converge to the same cost; a reported success is a roll-out (no violation)."""
    prob, nlp, p = _covered(problem, scenario)
    w0 = nlp.default_guess(p)
    single = solve(nlp, "riccati-newton", w0=w0, p=p, shooting="single", **VM)
    multiple = solve(nlp, "riccati-newton", w0=w0, p=p, shooting="multiple", **VM)
    if multiple.success:
        assert multiple.max_violation == 0.0 and multiple.extra["shooting"]["gap_phase_status"] == "closed"
    else:  # a failure says where it ended (SCARA's Δu-limit scenarios: both fail within 100 steps)
        assert multiple.status in ("max_iter", "stalled") and "gap-tolerant multiple-shooting phase" in multiple.message
    if single.success:
        assert multiple.success, multiple.message
        assert abs(multiple.cost - single.cost) <= 1e-8 * max(1.0, abs(single.cost))


def test_the_compiled_phase_gives_the_virtual_machines_point(cold):
    """jit=True: the phase's Functions compiled (the compile log says so) and the same optimum."""
    emb, p, w0, ref = cold
    before = len(wb.compile_log())
    vm = solve(emb, "riccati-newton", w0=w0, p=p, shooting="multiple", **VM)
    cc = solve(emb, "riccati-newton", w0=w0, p=p, shooting="multiple", jit=True, max_iter=100)
    made = wb.compile_log()[before:]
    names = [e["name"] for e in made if e["mode"] in ("compiled", "cached", "memory")]
    assert {"gap_rollout", "gap_merit", "gap_direction"} <= set(names), names
    assert cc.success and cc.extra["shooting"]["gap_phase_status"] == "closed"
    assert abs(cc.cost - vm.cost) <= 1e-10 * abs(vm.cost) and abs(cc.cost - ref.cost) <= 1e-8 * abs(ref.cost)


def test_boxed_single_shooting_takes_clamped_closed_loop_trials_where_the_projected_arc_runs_away():
    """The cart-pole with |F| ≤ 2 N at HL 200 from zero force (seed 7): along the open-loop
    projected arc the roll-out runs away and single shooting stalled; the trials that feed the
    new roll-out's deviation back through the Riccati gains, clamped to the box (box-DDP's
    forward pass), reach IPOPT's optimum by single shooting alone."""
    prob, p = _fallen_cartpole(7, horizon=200, bounded=True)
    emb, ms = build_nlp(prob, "embedded"), build_nlp(prob, "constrained")
    w0 = np.zeros(emb.n_w)
    ref = solve(ms, "ipopt", w0=ms.guess_from_controls(w0.reshape(1, -1), p), p=p)
    single = solve(emb, "riccati-newton", w0=w0, p=p, shooting="single", **VM)
    assert ref.success and single.success, single.message
    assert abs(single.cost - ref.cost) <= 1e-8 * abs(ref.cost)
    assert np.all(np.abs(single.u) <= cartpole.F_MAX + 1e-12)
