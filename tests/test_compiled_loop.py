"""workbench.loop.compiled: the whole control cycle as one Function gives the Python loop's run.

Runs in CasADi's virtual machine (jit=False): the same Function the compiled loop compiles,
without a minute of gcc in the test suite.
"""
from __future__ import annotations

import warnings

import numpy as np
import pytest

import workbench as wb
from workbench.experiments.catalog import find_experiment
from workbench.loop.compiled import simulate_compiled, why_not_compiled
from workbench.loop.simulate import simulate


def _run(name: str, adaptive: bool = True, **options):
    args = find_experiment(name).options.create(options)
    if name.startswith("scara"):
        from workbench.problems.scara import make_run
    else:
        from workbench.problems.furuta_closed_loop import _make_run
        make_run = _make_run(False)
    return make_run(args, adaptive)


def _assert_same_run(a, b, rtol=1e-7):
    assert a.status == b.status == "completed" and a.steps == b.steps
    shared = [n for n in b.signals if n in a.signals and n not in ("solve_time", "solve_iterations")]
    assert {"q", "qd", "q_optimized", "force", "force_applied", "qdd_deformed", "adaptation"} <= set(shared)
    for n in shared:
        x, y = np.asarray(a[n], float), np.asarray(b[n], float)
        scale = max(1.0, float(np.max(np.abs(x))))
        assert np.max(np.abs(x - y)) <= rtol * scale, n
    # the sliding q^N window differs in the last bit of its times: a step may need one more iteration
    di = np.abs(np.asarray(a["solve_iterations"]) - np.asarray(b["solve_iterations"]))
    assert di.max() <= 1 and np.mean(di) <= 0.1


VM = {"jit": False}


def test_scara_compiled_cycle_equals_the_python_loop():
    """Smoother (3.32) + abstract rotation (Alg. 1) + CTC on SCARA set 1 (heavy-model RHC)."""
    run = _run("scara-heavy-rhc", solver="newton-compiled", solver_options=VM, steps=40)
    a = simulate(run.plant, run.controller, run.steps, run.x0, progress=False)
    b = simulate_compiled(run.plant, run.controller, run.steps, run.x0, jit=False)
    _assert_same_run(a, b)
    assert b.config["loop"] == "compiled" and np.all(b["solve_failed"] == 0)
    assert np.all(b["solve_converged"] == 1)


@pytest.mark.parametrize("adaptive", [True, False])
def test_furuta_compiled_cycle_equals_the_python_loop(adaptive):
    """No smoother; Dineva's FPI (3.20) or plain CTC."""
    run = _run("furuta-adaptive-rhc", adaptive, solver="newton-compiled", solver_options=VM, steps=150)
    a = simulate(run.plant, run.controller, run.steps, run.x0, progress=False)
    b = simulate_compiled(run.plant, run.controller, run.steps, run.x0, jit=False)
    _assert_same_run(a, b)


def test_classic_rhc_compiled_equals_the_python_loop():
    """Classic mode (x(1) measured) exerting the optimized force u(1) directly: no tracker. With
    C_F = 1000 (without it this classic RHC on the heavy model diverges within 30 steps, in
    both loops alike)."""
    run = _run("furuta-adaptive-rhc", solver="newton-compiled", solver_options=VM, steps=100, mode="classic",
               apply="optimized-force", penalty=1000.0)
    a = simulate(run.plant, run.controller, run.steps, run.x0, progress=False)
    b = simulate_compiled(run.plant, run.controller, run.steps, run.x0, jit=False)
    assert "force" not in b.signals and "adaptation" not in b.signals
    np.testing.assert_allclose(b["force_command"], b["force_optimized"])
    assert a.status == b.status == "completed"
    for n in ("q", "qd", "q_optimized", "force_optimized", "force_applied"):
        x, y = np.asarray(a[n]), np.asarray(b[n])
        assert np.max(np.abs(x - y)) <= 1e-7 * max(1.0, float(np.max(np.abs(x)))), n
    np.testing.assert_allclose(b["q_optimized"], b["q"])  # classic: the horizon starts at the measured state


def test_compiled_loop_refuses_what_it_does_not_cover():
    run = _run("scara-heavy-rhc", steps=5)  # default solver: gradient-newton
    reason = why_not_compiled(run.controller)
    assert "newton-compiled" in reason
    with pytest.raises(ValueError, match="newton-compiled"):
        simulate_compiled(run.plant, run.controller, 5, run.x0, jit=False)
    run = _run("scara-heavy-rhc", solver="newton-compiled", solver_options=VM, steps=5)
    assert why_not_compiled(run.controller) is None
    assert "sensor" in why_not_compiled(run.controller, sensor=lambda k, q: q)
    from workbench.blocks.control import ContinuousFPI
    kept = run.controller.tracker.deformation
    run.controller.tracker.deformation = ContinuousFPI(A=1.0, w=1.0, tau=1e-4)
    assert "ContinuousFPI has no symbolic form" in why_not_compiled(run.controller)
    run.controller.tracker.deformation = kept
    with pytest.raises(ValueError, match="steps"):
        simulate_compiled(run.plant, run.controller, 0, run.x0, jit=False)
    with pytest.raises(ValueError, match="loop compiled: the compiled cycle needs the embedded formulation with a whole-solve"):
        wb.run_experiment("scara-heavy-rhc", steps=5, loop="compiled", progress=False, figures=False)


def test_compiled_loop_stops_on_a_non_finite_reference_and_keeps_the_log():
    run = _run("furuta-adaptive-rhc", solver="newton-compiled", solver_options=VM, steps=60)
    rhc = run.controller.rhc
    good = rhc.reference

    def broken(t):  # q^N becomes NaN from t = 0.03 s on: the solve fails, the row is not finite
        return np.full(2, np.nan) if t >= 0.03 else good(t)
    rhc.reference = broken
    run.controller.nominal = broken
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        log = simulate_compiled(run.plant, run.controller, 60, run.x0, jit=False)
    assert log.status == "stopped" and log.stop["reason"] == "non-finite or diverged value"
    assert 0 < log.steps < 60 and np.all(np.isfinite(log["q"])) and np.all(np.isfinite(log["force_applied"]))


def test_riccati_newton_runs_in_the_compiled_cycle():
    """The compiled cycle takes any solver with a whole-solve Function: riccati-newton's gives
    the Python loop's run, and the SCARA set-1 solves converge as with newton-compiled."""
    run = _run("scara-heavy-rhc", solver="riccati-newton", solver_options=VM, steps=30)
    assert why_not_compiled(run.controller) is None
    a = simulate(run.plant, run.controller, run.steps, run.x0, progress=False)
    b = simulate_compiled(run.plant, run.controller, run.steps, run.x0, jit=False)
    _assert_same_run(a, b)
    assert np.all(b["solve_converged"] == 1)
    dense = _run("scara-heavy-rhc", solver="newton-compiled", solver_options=VM, steps=30)
    c = simulate_compiled(dense.plant, dense.controller, dense.steps, dense.x0, jit=False)
    assert np.max(np.abs(np.asarray(b["q"]) - np.asarray(c["q"]))) <= 1e-9
