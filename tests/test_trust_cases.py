"""The second round of bad inputs, case by case, grouped by the mechanism that now covers them:
each ends as a clear error (a ValueError naming the argument; on the command line one
``error: …`` line and exit code 2, before anything ran) or as a correct, reported outcome.
Mechanism 1 (Ctrl-C) is tested with real signals in tests/test_interrupts.py; the property-based
tests over the same mechanisms are tests/test_trust_properties.py; files and folders (typed
reading, one folder one run) are tests/test_trust_files.py."""
from __future__ import annotations

import json
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import workbench as wb

from cli_checks import one_error_line as _one_error_line, run_cli as _cli

ROOT = Path(__file__).resolve().parents[1]
NAN, INF = float("nan"), float("inf")


def pendulum(inverse=None, **kw) -> wb.Model:
    inverse = inverse or (lambda q, qd, qdd, p: [p["m"] * p["l"] ** 2 * qdd[0] + p["m"] * 9.81 * p["l"] * ca.sin(q[0])])
    return wb.Model.from_inverse_dynamics("pendulum", ["q"], {"m": (1.0, "mass [kg]"), "l": (0.5, "length [m]")},
                                          inverse, **kw)


def cart_pole(input_matrix) -> wb.Model:
    return wb.Model.from_inverse_dynamics(
        "cp", ["x", "th"], {"m": (1.0, "kg")},
        lambda q, qd, qdd, p: [2 * qdd[0] + 0.1 * qdd[1], 0.1 * qdd[0] + qdd[1] + 9.81 * ca.sin(q[1])],
        controls=["F"], input_matrix=input_matrix)


def horizon(model=None, **kw) -> wb.HorizonProblem:
    kw.setdefault("reference", lambda t: [0.1 * t] * (model.nq if model else 1))
    return wb.HorizonProblem(model or pendulum(), 6, 1e-2, kw.pop("state_cost", lambda q, r: ca.sumsqr(q - r)), **kw)


def static(**kw) -> wb.StaticProblem:
    return wb.StaticProblem("s", kw.pop("variables", ["a", "b"]), kw.pop("objective", lambda x, th: ca.sumsqr(x - 1)),
                            kw.pop("constraints", lambda x, th: [x[0] + x[1] - 1]), kw.pop("x0", [0.0, 0.0]), **kw)


def _raise(exc):
    def fn(*args):
        raise exc
    return fn


# ------------------------------------------------------------- 3. expressions are checked for meaning
MEANING = [
    ("static equality written x == 1", lambda: static(constraints=lambda x, th: [x[0] == 1]),
     r"constraints: the expression is the comparison \(x_0==1\).*write x_0 - 1 for x_0 = 1"),
    ("static inequality among equalities", lambda: static(constraints=lambda x, th: [x[0] <= 1]),
     r"constraints: .*equalities g = 0.*path_constraints as x_0 - 1"),
    ("path constraint written qd <= 5", lambda: horizon(path_constraints=lambda q, qd, u, p: [qd[0] <= 5]),
     r"path_constraints: .*comparison \(qd<=5\).*write qd - 5 for qd ≤ 5"),
    ("path constraint written qd >= -5", lambda: horizon(path_constraints=lambda q, qd, u, p: [qd[0] >= -5]),
     r"path_constraints: .*write -5 - qd for -5 ≤ qd"),
    ("path constraint written as an equality", lambda: horizon(path_constraints=lambda q, qd, u, p: [q[0] == 1]),
     r"path_constraints: .*two of them"),
    ("a cost that is a comparison", lambda: horizon(state_cost=lambda q, r: q[0] < r[0]),
     r"state_cost: .*comparison.*a cost is a number to minimise"),
    ("a control cost that is a logical and", lambda: horizon(control_cost=lambda u: ca.logic_and(u[0] > 0, u[0] < 1)),
     r"control_cost: .*comparison"),
    ("a static objective that is a comparison", lambda: static(objective=lambda x, th: x[0] <= x[1]),
     r"objective: .*comparison"),
    ("NaN inside a path constraint", lambda: horizon(path_constraints=lambda q, qd, u, p: [qd[0] - NAN]),
     r"path_constraints: contains the constant nan"),
    ("inf inside a cost", lambda: horizon(state_cost=lambda q, r: ca.sumsqr(q - r) + INF * q[0]),
     r"state_cost: contains the constant inf"),
    ("an input_matrix returning NaN", lambda: cart_pole(lambda q, p: [[1.0], [NAN]]), r"input_matrix: contains non-finite"),
    ("an input_matrix of numbers with NaN", lambda: cart_pole([[1.0], [NAN]]), r"input_matrix: expected a finite"),
    ("a singular mass matrix", lambda: horizon(wb.Model.from_inverse_dynamics(
        "sing", ["a", "b"], {"m": (1.0, "")}, lambda q, qd, qdd, p: [qdd[0] + q[1], q[1] - q[0]]),
        reference=lambda t: [0.0, 0.0]),
     r"model: the mass matrix .* singular .*model 'sing' at the initial state"),
    ("dynamics NaN at the reference", lambda: horizon(pendulum(lambda q, qd, qdd, p: [qdd[0] + ca.sqrt(q[0] - 1)])),
     r"model: the dynamics .* not finite at model 'pendulum' at the initial state .*x = \["),
    ("a path constraint NaN at the start", lambda: horizon(path_constraints=lambda q, qd, u, p: [ca.sqrt(q[0] - 1)]),
     r"path_constraints: not finite at the initial state"),
    ("a bound that is an expression", lambda: horizon(control_bounds=(ca.SX.sym("a"), 1.0)),
     r"control_bounds: the lower bound is an expression"),
]

# ------------------------------------------------------------- 4. one wrapper for every user function
USER_FUNCTIONS = [
    ("inverse_dynamics raises", lambda: pendulum(_raise(ZeroDivisionError("boom"))),
     r"inverse_dynamics: raised ZeroDivisionError: boom \(at .*test_trust_cases\.py:\d+\)"),
    ("inverse_dynamics returns None", lambda: pendulum(lambda q, qd, qdd, p: None), r"inverse_dynamics: returned None"),
    ("inverse_dynamics returns a dict", lambda: pendulum(lambda q, qd, qdd, p: {"q": qdd[0]}),
     r"inverse_dynamics: returned a dict"),
    ("inverse_dynamics returns a nested list", lambda: pendulum(lambda q, qd, qdd, p: [[qdd[0]]]),
     r"inverse_dynamics: an entry of the returned list is a nested list"),
    ("inverse_dynamics returns too many forces", lambda: pendulum(lambda q, qd, qdd, p: [qdd[0], qdd[0]]),
     r"inverse_dynamics: expected 1 generalized forces"),
    ("inverse_dynamics returns a string", lambda: pendulum(lambda q, qd, qdd, p: "qdd"), r"inverse_dynamics: returned a str"),
    ("inverse_dynamics calls sys.exit", lambda: pendulum(_raise(SystemExit(0))), r"inverse_dynamics: called sys.exit\(0\)"),
    ("inverse_dynamics names an unknown parameter", lambda: pendulum(lambda q, qd, qdd, p: [p["mm"] * qdd[0]]),
     r"inverse_dynamics: 'mm' is not a parameter of the model"),
    ("rhs raises", lambda: wb.Model.from_state_space("s", ["x"], ["u"], {}, _raise(TypeError("bad"))),
     r"rhs: raised TypeError: bad"),
    ("input_matrix raises", lambda: cart_pole(_raise(RuntimeError("no B"))), r"input_matrix: raised RuntimeError: no B"),
    ("input_matrix returns None", lambda: cart_pole(lambda q, p: None), r"input_matrix: returned None"),
    ("input_matrix returns a dict", lambda: cart_pole(lambda q, p: {"B": 1}), r"input_matrix: returned a dict"),
    ("input_matrix of the wrong shape", lambda: cart_pole(lambda q, p: [[1.0, 0.0], [0.0, 1.0]]),
     r"input_matrix: expected shape 2×1"),
    ("static objective raises", lambda: static(objective=_raise(ValueError("no"))), r"objective: no"),
    ("static objective returns None", lambda: static(objective=lambda x, th: None), r"objective: returned None"),
    ("static objective returns a string", lambda: static(objective=lambda x, th: "f"), r"objective: returned a str"),
    ("static objective returns a vector", lambda: static(objective=lambda x, th: x), r"objective: must return a scalar"),
    ("static constraints return a string", lambda: static(constraints=lambda x, th: "g"), r"constraints: returned a str"),
    ("static constraints return None", lambda: static(constraints=lambda x, th: None), r"constraints: returned None"),
    ("static constraints return a dict", lambda: static(constraints=lambda x, th: {"g": x[0]}),
     r"constraints: returned a dict"),
    ("reference raises", lambda: horizon(reference=_raise(IndexError("t"))), r"reference: raised IndexError: t"),
    ("reference returns a string", lambda: horizon(reference=lambda t: "up"), r"reference: returned 'up'.*1 numbers"),
    ("reference returns None", lambda: horizon(reference=lambda t: None), r"reference: returned None"),
    ("reference returns the wrong size", lambda: horizon(reference=lambda t: [0.0, 1.0]),
     r"reference: returned 2 values.*expected 1.*at t = 0"),
    ("a NaN reference is the reference's fault", lambda: horizon(reference=lambda t: [NAN]),
     r"reference: returned non-finite values"),
    ("path_constraints return None", lambda: horizon(path_constraints=lambda q, qd, u, p: None),
     r"path_constraints: returned None"),
    ("path_constraints return a dict", lambda: horizon(path_constraints=lambda q, qd, u, p: {"c": qd[0]}),
     r"path_constraints: returned a dict"),
    ("path_constraints return a nested list", lambda: horizon(path_constraints=lambda q, qd, u, p: [[qd[0] - 1]]),
     r"path_constraints: an entry of the returned list is a nested list"),
    ("terminal_cost returns a vector", lambda: horizon(terminal_cost=lambda q, qd, r: ca.vertcat(q, qd)),
     r"terminal_cost: must return a scalar"),
    ("control_cost raises", lambda: horizon(control_cost=_raise(TypeError("u"))), r"control_cost: raised TypeError: u"),
    ("a parameter value None", lambda: wb.Model.from_inverse_dynamics("x", ["q"], {"m": None},
                                                                       lambda q, qd, qdd, p: [qdd[0]]),
     r"parameters: 'm': expected a number"),
    ("parameters given as a list", lambda: wb.Model.from_inverse_dynamics("x", ["q"], [1.0], lambda q, qd, qdd, p: [qdd[0]]),
     r"parameters: expected a mapping"),
    ("variant=None", lambda: horizon(variant=None), r"variant: expected a variant name"),
    ("control_bounds=2.0", lambda: horizon(control_bounds=2.0), r"control_bounds: expected \(lower, upper\)"),
    ("control_bounds=(inf, inf)", lambda: horizon(control_bounds=(INF, INF)), r"control_bounds: .*no admissible value"),
    ("a string bound", lambda: horizon(control_bounds=("low", 1.0)), r"control_bounds: the lower bound must be a number"),
    ("feasibility_tol=None", lambda: horizon(feasibility_tol=None), r"feasibility_tol: must be a finite number"),
    ("build_nlp on a name", lambda: wb.build_nlp("toy", "constrained"),
     r"problem: expected a StaticProblem or a HorizonProblem, got str"),
    ("solve on a problem, not an NLP", lambda: wb.solve(horizon(), "ipopt"), r"nlp: expected an NLP .*build it first"),
    ("Scenario(steps=0)", lambda: wb.Scenario("s", "d", lambda: None, steps=0), r"steps: must be a positive integer"),
    ("variants={'exact': …}", lambda: pendulum(variants={"exact": {"m": 2.0}}), r"'exact' is the nominal parameter set"),
    ("duplicate static variable names", lambda: static(variables=["a", "a"]), r"variables: .*given twice: a"),
    ("coordinates='q1'", lambda: wb.Model.from_inverse_dynamics("x", "q1", {}, lambda q, qd, qdd, p: [qdd[0]]),
     r"coordinates: expected a list of names, got the string 'q1'"),
    ("a ProblemDefinition of non-scenarios", lambda: wb.ProblemDefinition("p", "d", {"default": lambda: None}),
     r"scenarios: 'default' is a function, expected a Scenario"),
    ("a Method without a solver name", lambda: wb.Method("constrained", None), r"Method: solver: expected a name"),
]


@pytest.mark.parametrize("case, build, match", MEANING + USER_FUNCTIONS, ids=[c[0] for c in MEANING + USER_FUNCTIONS])
def test_a_user_input_that_cannot_work_is_a_value_error_naming_it(case, build, match):
    with pytest.raises(ValueError, match=match):
        build()


def test_the_original_exception_is_chained_and_the_user_line_named():
    def dynamics(q, qd, qdd, p):
        return [qdd[0] / undefined_name]  # noqa: F821 - the user's mistake
    with pytest.raises(ValueError) as info:
        pendulum(dynamics)
    assert isinstance(info.value.__cause__, NameError)
    line = dynamics.__code__.co_firstlineno + 1
    assert f"test_trust_cases.py:{line}" in str(info.value)


def test_a_static_problem_without_constraints_is_solved_and_reported():
    """Was a reshape error: now the comparison solves it and says why the reductions do not apply."""
    prob = static(constraints=lambda x, th: [])
    comp = wb.compare(wb.ProblemDefinition("free", "no constraints", {"default": wb.Scenario("default", "d",
                                                                                             lambda: prob)}),
                      methods=["constrained/ipopt", "single-constraint"], steps=1, progress=False, jit=False)
    assert [r.method for r in comp.rows] == ["constrained/ipopt"] and comp.rows[0].success_rate == 1.0
    assert any("no constraints to fold" in s["reason"] for s in comp.skipped)
    np.testing.assert_allclose(wb.solve(wb.build_nlp(prob, "constrained"), "ipopt").x, [1.0, 1.0], atol=1e-8)


def test_a_correct_constraint_written_as_the_hint_says_solves():
    """The message's advice is right: x[0] - 1 (for x[0] = 1) gives the equality that x[0] == 1 did not."""
    prob = static(constraints=lambda x, th: [x[0] - 0.25])
    res = wb.solve(wb.build_nlp(prob, "constrained"), "ipopt")
    assert res.success and abs(res.x[0] - 0.25) < 1e-9


# ------------------------------------------------------------- the command line: one line, exit 2, nothing ran


EVIL = "from pathlib import Path\nPath({marker!r}).write_text('ran')\n"

CLI = [  # (argv, the word the one error line must contain); run in an empty temporary working directory
    # 6. sizes before the run
    (["compare", "toy", "--steps", str(10 ** 9), "--no-report"], "steps: compare toy would need"),
    (["compare", "furuta", "--steps", str(10 ** 9), "--no-report"], "--force"),
    (["simulate", "vdp-saturation", "--steps", str(10 ** 9), "--no-report"], "steps: experiment 'vdp-saturation'"),
    (["simulate", "furuta-adaptive-rhc", "--horizon", str(10 ** 6), "--no-report"], "horizon:"),
    (["study", "vdp-filters-vs-ukf", "--seeds", str(10 ** 9)], "seeds: study 'vdp-filters-vs-ukf' would need"),
    (["identify", "vdp", "--log", "nowhere", "--iterations", str(10 ** 12)], "iterations: identify vdp would need"),
    # 7. command-line arguments
    (["compare", "toy", "--methods", "constrained/ipopt", "--methods", "embedded"], "--methods: given twice"),
    (["compare", "toy", "--steps", "1", "--steps", "2"], "--steps: given twice"),
    (["compare", "toy", "--jit", "--no-jit"], "given twice"),
    (["simulate", "vdp-saturation", "--steps", "3", "--steps", "4"], "--steps: given twice"),
    (["compare", "furuta", "--scenario", ""], "--scenario: an empty value"),
    (["compare", "toy", "--out", ""], "--out: an empty value"),
    (["compare", "toy", "--json", ""], "--json: an empty value"),
    (["compare", ""], "problem: an empty value"),
    (["sweep", "x.toml", "--problem-file", ""], "--problem-file: an empty value"),
    (["study", "vdp-filters-vs-ukf", "--methods", "fpi-2,fpi-2"], "methods: given twice: fpi-2"),
    (["compare", "toy", "--out", "o", "--no-report"], "--out, --no-report: choose one"),
    # 5. typed reading / sweep files
    (["sweep", "no-such-sweep.toml"], "sweep: no such file"),
    (["sweep", "no-such-sweep"], "sweep: no such file"),
    # the vague ones, now precise
    (["compare", "arm7-ik", "--scenario", "nope", "--no-report"], "scenario: unknown scenario 'nope' of problem 'arm7-ik'"),
]


@pytest.mark.parametrize("argv, word", CLI, ids=[" ".join(a)[:60] for a, _ in CLI])
def test_a_bad_command_line_is_one_line_before_anything_runs(argv, word, capsys, monkeypatch, tmp_path):
    rc, out, err = _cli(argv, capsys, monkeypatch, tmp_path)
    _one_error_line(rc, err, word)
    assert list(tmp_path.iterdir()) == [], "something was written before the error"


def test_an_unreachable_scheduler_is_one_line(tmp_path):
    with pytest.raises(ValueError, match=r"scheduler: cannot reach a dask scheduler at tcp://127\.0\.0\.1:9 within 5 s"):
        wb.run_study("vdp-filters-vs-ukf", out=tmp_path / "s", seeds=1, scheduler="tcp://127.0.0.1:9",
                     methods=("fpi-2",), conditions=("no noise",), progress=False)
    assert not (tmp_path / "s").exists()  # the claimed folder stored nothing and is gone
    with pytest.raises(ValueError, match="scheduler: expected an address"):
        wb.run_sweep(ROOT / "sweeps" / "furuta-horizon.toml", scheduler="not an address", out=tmp_path / "w")


@pytest.mark.parametrize("body, word", [
    ("import sys\nsys.exit(0)\n", "called sys.exit(0) while loading"),
    ("import os\nos.chdir('/')\n", "changed the working directory while loading"),
], ids=["sys.exit", "os.chdir"])
def test_a_problem_file_cannot_end_the_cli_or_move_its_outputs(body, word, capsys, monkeypatch, tmp_path):
    (tmp_path / "bad.py").write_text(body)
    rc, out, err = _cli(["compare", "bad.py", "--no-report"], capsys, monkeypatch, tmp_path)
    _one_error_line(rc, err, word)
    assert Path.cwd() == tmp_path


def test_outputs_are_checked_and_resolved_before_a_problem_file_is_loaded(capsys, monkeypatch, tmp_path):
    marker = tmp_path / "imported"
    (tmp_path / "p.py").write_text(EVIL.format(marker=str(marker)))
    (tmp_path / "a-file").write_text("x")
    rc, _, err = _cli(["compare", "p.py", "--out", "a-file"], capsys, monkeypatch, tmp_path)
    _one_error_line(rc, err, "is a file")
    assert not marker.exists(), "the problem file ran before the output place was checked"


def test_a_read_only_working_directory_is_refused_before_the_run(capsys, monkeypatch, tmp_path, user_permissions):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        rc, _, err = _cli(["compare", "toy", "--steps", "1"], capsys, monkeypatch, ro)
    finally:
        ro.chmod(0o755)
    _one_error_line(rc, err, "not writable")


def test_identify_with_fewer_equations_than_parameters_says_so(tmp_path):
    res = wb.run_experiment("vdp-saturation", steps=30, out=tmp_path / "run", progress=False, figures=False)
    assert res.summary
    with pytest.raises(ValueError, match=r"samples: 1 sample\(s\) × 1 coordinate\(s\) give 1 equation\(s\) for 4 parameters"):
        wb.identify("vdp", tmp_path / "run", samples=1, iterations=3, progress=False)


def test_a_head_to_head_of_its_own_refuses_a_tolerance_it_cannot_use():
    with pytest.raises(ValueError, match="feasibility_tol: problem 'arm7-ik' runs a head-to-head of its own"):
        wb.compare("arm7-ik", feasibility_tol=1e-3, progress=False)


def test_force_runs_past_the_limit_and_prints_the_estimate(capsys):
    from workbench.experiments.budget import check_resources, estimate_compare

    big = estimate_compare("compare x", 10 ** 9, 3, 6, 1, 10)
    with pytest.raises(ValueError, match="steps: compare x would need .* or --force"):
        check_resources(big)
    check_resources(big, force=True)
    assert "estimate for compare x" in capsys.readouterr().err
    check_resources(estimate_compare("compare x", 50, 3, 6, 1, 10))  # an ordinary run: silent
    assert capsys.readouterr().err == ""


def test_json_dash_writes_the_summary_to_stdout_alone(capsys, monkeypatch, tmp_path):
    rc, out, err = _cli(["compare", "toy", "--methods", "constrained/ipopt", "--steps", "1", "--no-jit", "--quiet",
                         "--no-report", "--json", "-"], capsys, monkeypatch, tmp_path)
    assert rc == 0 and json.loads(out)["problem"] == "toy", out  # stdout is the JSON, nothing else
    assert "verdict" in err and not (tmp_path / "-").exists()
