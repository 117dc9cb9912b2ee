"""The compiled stepper (the whole control cycle as one Function, workbench.loop.compiled) gives
the Python stepper's run through the same driver.

Runs in CasADi's virtual machine (jit=False): the same Function the compiled stepper compiles,
without a minute of gcc in the test suite.
"""
from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest

import workbench as wb
from workbench.experiments.problems import find_experiment
from workbench.loop.compiled import why_not_compiled
from workbench.loop.signals import SIGNALS
from workbench.loop.simulate import NotApplicable, simulate
from workbench.loop.steppers import CompiledStepper


def _run(name: str, adaptive: bool = True, **options):
    experiment = find_experiment(name)
    return experiment.build_run(experiment.options.create(options), adaptive)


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


def compiled(run, steps=None, **kw):
    return simulate(run.plant, run.controller, run.steps if steps is None else steps, run.x0,
                    stepper=CompiledStepper(jit=False),
                    progress=False, **kw)


def test_scara_compiled_cycle_equals_the_python_loop():
    """Smoother (3.32) + abstract rotation (Alg. 1) + CTC on SCARA set 1 (heavy-model RHC)."""
    run = _run("scara-heavy-rhc", solver="newton-compiled", solver_options=VM, steps=40)
    a = simulate(run.plant, run.controller, run.steps, run.x0, progress=False)
    b = compiled(run)
    _assert_same_run(a, b)
    assert a.config["loop"] == "python" and b.config["loop"] == "compiled" and np.all(b["solve_failed"] == 0)
    assert set(a.signals) | set(b.signals) <= set(SIGNALS)  # one table describes what both steppers log
    assert np.all(b["solve_converged"] == 1)


@pytest.mark.parametrize("adaptive", [True, False])
def test_furuta_compiled_cycle_equals_the_python_loop(adaptive):
    """No smoother; Dineva's FPI (3.20) or plain CTC."""
    run = _run("furuta-adaptive-rhc", adaptive, solver="newton-compiled", solver_options=VM, steps=150)
    a = simulate(run.plant, run.controller, run.steps, run.x0, progress=False)
    b = compiled(run)
    _assert_same_run(a, b)


def test_classic_rhc_compiled_equals_the_python_loop():
    """Classic mode (x(1) measured) exerting the optimized force u(1) directly: no tracker. With
    C_F = 1000 (without it this classic RHC on the heavy model diverges within 30 steps, in
    both loops alike)."""
    run = _run("furuta-adaptive-rhc", solver="newton-compiled", solver_options=VM, steps=100, mode="classic",
               apply="optimized-force", penalty=1000.0)
    a = simulate(run.plant, run.controller, run.steps, run.x0, progress=False)
    b = compiled(run)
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
    with pytest.raises(NotApplicable, match="'compiled' does not apply: the compiled cycle needs the embedded formulation"):
        compiled(run, 5)
    log = simulate(run.plant, run.controller, 3, run.x0, stepper="auto", progress=False)  # falls back, says why
    assert log.config["loop"] == "python" and "newton-compiled" in log.config["loop_fallback"]
    run = _run("scara-heavy-rhc", solver="newton-compiled", solver_options=VM, steps=5)
    assert why_not_compiled(run.controller) is None
    assert "sensor" in why_not_compiled(run.controller, sensor=lambda k, q: q)
    from workbench.blocks.control import ContinuousFPI
    kept = run.controller.tracker.deformation
    run.controller.tracker.deformation = ContinuousFPI(A=1.0, w=1.0, tau=1e-4)
    assert "ContinuousFPI has no symbolic form" in why_not_compiled(run.controller)
    run.controller.tracker.deformation = kept
    problem = run.controller.rhc.problem
    run.controller.rhc.problem = dataclasses.replace(problem, control_rate_cost=lambda du: ca.sumsqr(du))
    assert "control rates need the previous control" in why_not_compiled(run.controller)
    run.controller.rhc.problem = problem
    kept = run.controller.rhc.solver_options
    run.controller.rhc.solver_options = {**kept, "shooting": "multiple"}
    assert "the compiled cycle runs the single-shooting solve" in why_not_compiled(run.controller)
    run.controller.rhc.solver_options = kept
    with pytest.raises(ValueError, match="steps"):
        compiled(run, 0)
    with pytest.raises(ValueError, match="stepper: expected 'auto' or one of"):
        simulate(run.plant, run.controller, 5, run.x0, stepper="numba", progress=False)
    with pytest.raises(ValueError, match="loop compiled: the compiled cycle needs the embedded formulation with a whole-solve"):
        wb.run_experiment("scara-heavy-rhc", steps=5, loop="compiled", progress=False, figures=False)


def test_both_steppers_stop_by_the_same_rules_and_keep_the_log():
    """q^N becomes NaN from t = 0.03 s on (HL = 6, Δt = 1e-3). Compiled: from step 25 the window's
    last point is NaN, every solve fails and is replaced by its warm start (the fallback inside
    the Function) until q^N(t_k) itself, a logged signal, is NaN at step 30. Python: packing the
    NaN window raises in the controller at step 25. Both logs keep every step before."""
    logs = {}
    for stepper in ("compiled", "python"):
        run = _run("furuta-adaptive-rhc", solver="newton-compiled", solver_options=VM, steps=60)
        rhc = run.controller.rhc
        good = rhc.reference

        def broken(t, good=good):
            return np.full(2, np.nan) if t >= 0.03 else good(t)
        rhc.reference = broken
        run.controller.nominal = broken
        with pytest.warns(RuntimeWarning, match="simulation stopped"):
            logs[stepper] = (compiled(run, 60) if stepper == "compiled" else
                             simulate(run.plant, run.controller, 60, run.x0, progress=False))
    c, p = logs["compiled"], logs["python"]
    assert c.status == "stopped" and c.stop == {"step": 30, "time": 0.03, "signal": "q_nominal",
                                                 "reason": "non-finite value"}
    np.testing.assert_array_equal(c["solve_failed"], [0.0] * 25 + [1.0] * 5)
    assert p.stop["step"] == 25 and p.stop["signal"] == "controller" and "must be finite" in p.stop["reason"]
    for log in (c, p):
        assert np.all(np.isfinite(log["q"])) and np.all(np.isfinite(log["force_applied"]))
    np.testing.assert_allclose(c["q"][:25], p["q"], rtol=0, atol=1e-9)


def test_riccati_newton_runs_in_the_compiled_cycle():
    """The compiled cycle takes any solver with a whole-solve Function: riccati-newton's gives
    the Python loop's run, and the SCARA set-1 solves converge as with newton-compiled."""
    run = _run("scara-heavy-rhc", solver="riccati-newton", solver_options=VM, steps=30)
    assert why_not_compiled(run.controller) is None
    a = simulate(run.plant, run.controller, run.steps, run.x0, progress=False)
    b = compiled(run)
    _assert_same_run(a, b)
    assert np.all(b["solve_converged"] == 1)
    dense = _run("scara-heavy-rhc", solver="newton-compiled", solver_options=VM, steps=30)
    c = compiled(dense)
    assert np.max(np.abs(np.asarray(b["q"]) - np.asarray(c["q"]))) <= 1e-9


def test_warm_start_shift_and_fallback_are_the_same_numerically_and_symbolically():
    """The one shift/fallback: NumPy and CasADi (matrix and vec U forms) give the same numbers."""
    import casadi as ca
    from workbench.loop.warmstart import fall_back, shift
    U = np.arange(8.0).reshape(2, 4)
    np.testing.assert_array_equal(shift(U), [[1, 2, 3, 3], [5, 6, 7, 7]])
    w = U.reshape(-1, order="F")
    np.testing.assert_array_equal(shift(w, 2), shift(U).reshape(-1, order="F"))
    Us, ws, ok = ca.MX.sym("U", 2, 4), ca.MX.sym("w", 8), ca.MX.sym("ok")
    f = ca.Function("f", [Us, ws, ok], [shift(Us), shift(ws, 2), fall_back(ok, ws, shift(ws, 2))])
    a, b, c = (np.asarray(v) for v in f(U, w, 0.0))
    np.testing.assert_array_equal(a, shift(U))
    np.testing.assert_array_equal(b.ravel(), shift(w, 2))
    np.testing.assert_array_equal(c.ravel(), fall_back(False, w, shift(w, 2)))
    np.testing.assert_array_equal(np.asarray(f(U, w, 1.0)[2]).ravel(), w)


def test_the_reference_is_traced_into_the_cycle_where_numpy_allows():
    """q^N(t) of NumPy ufuncs becomes part of the compiled call (no Python per cycle for the
    sliding window); a branch on t, a float() of it or a wrong shape keeps the Python point."""
    from workbench.loop.compiled import symbolic_reference
    from workbench_problems import scara

    traced = symbolic_reference(scara.nominal, 4)
    assert traced is not None
    for t in (0.0, 0.0123, 0.4, 7.0):
        np.testing.assert_allclose(np.asarray(traced(t)).ravel(), scara.nominal(t), rtol=1e-14, atol=1e-16)
    assert symbolic_reference(lambda t: [np.sin(t), 0.5], 2) is not None
    assert symbolic_reference(scara.threshold_nominal, 4) is None  # min/max on t: a Python branch
    assert symbolic_reference(lambda t: scara.nominal(float(t)), 4) is None
    assert symbolic_reference(scara.nominal, 3) is None  # not nq points
    assert symbolic_reference(lambda t: np.sin(t) + ca.SX.sym("other"), 1) is None

    def two_faced(t):  # symbolically one function, numerically another
        return np.array([np.sin(t) if isinstance(t, ca.SX) else np.cos(t)])
    assert symbolic_reference(two_faced, 1) is None  # the trace is checked against the Python values


def test_a_reference_that_cannot_be_traced_runs_from_python_with_the_same_result():
    run = _run("scara-heavy-rhc", solver="newton-compiled", solver_options=VM, steps=30)
    a = compiled(run)
    from workbench_problems import scara
    run.controller.rhc.reference = lambda t: scara.nominal(float(t))  # the same q^N, not traceable
    stepper = CompiledStepper(jit=False)
    b = simulate(run.plant, run.controller, run.steps, run.x0, stepper=stepper, progress=False)
    assert stepper.info()["reference_inside"] is False
    assert a.config["loop"] == b.config["loop"] == "compiled"
    _assert_same_run(a, b, rtol=1e-9)  # q_nominal included: the point from C and from Python
