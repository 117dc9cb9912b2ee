"""Ctrl-C is an interrupt, wherever it lands: a real SIGINT sent to a `workbench` process (its
whole process group, as a terminal does) while IPOPT is inside a solve — CasADi catches it there
and returns a status — ends the run with exit code 130 and one line, stores nothing of the
interrupted step, and never becomes a failed solve in a verdict; for compare (while the replayed
instances are built and while a method solves them), simulate, study, sweep and reproduce. Then the
mechanism itself (workbench.core.boundary.interrupt) on solvers that swallow the interrupt, in process."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]

# IPOPT solves that do not end on their own (limited-memory Hessian, a tolerance no solve reaches):
# each takes ≥ 0.7 s on the development machine before its first answer, so Ctrl-C sent 0.3 s into
# one lands inside IPOPT.
LONG = textwrap.dedent('''
    """Never-ending IPOPT solves on the Furuta pendulum (HL 40), for the interrupt tests."""
    from dataclasses import dataclass

    from workbench import (Method, ProblemDefinition, Scenario, StudyDefinition, StudyOptions, build_nlp, option,
                           solve)
    from workbench_problems.furuta import build as furuta

    SLOW = {"hessian_approximation": "limited-memory", "tol": 1e-30, "acceptable_tol": 1e-30, "max_iter": 10**7}
    SLOW_IPOPT = Method("constrained", "ipopt", solver_options=SLOW)


    def build():
        return furuta(horizon=40, effort=1e-2)


    PROBLEM = ProblemDefinition("long", "never-ending IPOPT solves",
                                {"default": Scenario("default", "Furuta, HL 40", build, steps=3,
                                                     reference_method=SLOW_IPOPT)},
                                methods=[SLOW_IPOPT])


    def run_case(case):
        problem = build()
        p = problem.pack(problem.start_state(), problem.reference_window(None, 0.0))
        res = solve(build_nlp(problem, "constrained"), "ipopt", p=p, **SLOW)
        return {"metrics": {"true": {"mae_q": res.cost}}, "diverged": False, "filter_failures": 0}


    @dataclass(frozen=True, kw_only=True)
    class LongStudyOptions(StudyOptions):
        """A one-case study."""
        size: int = option(1, "unused", low=1)


    STUDIES = [StudyDefinition("long-study", "one never-ending IPOPT solve per case", ["ipopt"], {"only": {}},
                               run_case, seeds=1, metrics=("mae_q",), error_measures=("true",),
                               options=LongStudyOptions)]
''')

# The test's own scaffolding, not the workbench: before `workbench.cli.main(argv)` runs, it wraps
# one solver class's run() so that the CALL-th solve gets Ctrl-C (SIGINT to the process group)
# DELAY seconds after it started, and reports on stderr (lines "harness: …") how that solve ended.
HARNESS = textwrap.dedent('''
    import os, signal, sys, threading, time
    import workbench as wb
    from workbench.core.solvers.base import SOLVERS

    if os.environ.get("HARNESS_LOAD"):
        wb.load_problem(os.environ["HARNESS_LOAD"])  # its STUDIES join the command line
    cls = SOLVERS.get(os.environ.get("HARNESS_SOLVER", "ipopt"))
    CALL, DELAY = int(os.environ["HARNESS_CALL"]), float(os.environ.get("HARNESS_DELAY", "0.3"))
    orig, count = cls.run, [0]

    def run(self, nlp, w0, p):
        count[0] += 1
        if count[0] != CALL:
            return orig(self, nlp, w0, p)
        timer = threading.Timer(DELAY, os.killpg, (os.getpgrp(), signal.SIGINT))
        try:
            timer.start()  # inside: with DELAY 0 the interrupt may land before the solve starts
            res = orig(self, nlp, w0, p)
        except BaseException as exc:
            print(f"harness: the interrupted solve raised {type(exc).__name__}", file=sys.__stderr__, flush=True)
            raise
        finally:
            timer.cancel()
        print(f"harness: the interrupted solve returned status {res.status}", file=sys.__stderr__, flush=True)
        return res

    cls.run = run
    from workbench.cli.main import main
    sys.exit(main(sys.argv[1:]))
''')


def _default_sigint() -> None:
    """In the child: SIGINT back to its default (a launcher started in the background leaves it ignored)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("interrupts")
    (folder / "long.py").write_text(LONG)
    (folder / "harness.py").write_text(HARNESS)
    (folder / "long.toml").write_text("[sweep]\nname = 'long'\n[grid]\nproblem = ['long']\nhorizon = [40]\n")
    return {"folder": folder, "long": folder / "long.py", "harness": folder / "harness.py",
            "sweep": folder / "long.toml"}


def _interrupted(files, argv, call: int, cwd: Path, **env) -> tuple[str, list[str]]:
    """Run the harness; return (the interrupted solve's harness line, the other stderr lines)."""
    proc = subprocess.Popen([sys.executable, str(files["harness"]), *argv], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True, preexec_fn=_default_sigint,
                            env={**os.environ, "HARNESS_CALL": str(call), "PYTHONPATH": os.pathsep.join(sys.path),
                                 **env})
    try:
        stdout, stderr = proc.communicate(timeout=150)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        stdout, stderr = proc.communicate()
        pytest.fail(f"the run did not stop after Ctrl-C:\n{stderr[-2000:]}")
    lines = [line for line in stderr.splitlines() if line.strip() and "%|" not in line]  # progress bars aside
    harness = [line for line in lines if line.startswith("harness:")]
    own = [line for line in lines if not line.startswith("harness:")]
    assert proc.returncode == 130, (proc.returncode, stdout, stderr)
    assert len(harness) == 1, stderr
    assert "Traceback" not in stderr and "KeyboardInterruptException" not in stderr, stderr
    assert len(own) == 1 and own[0].startswith("interrupted"), own  # one line, the workbench's
    assert not stdout.strip() or "interrupted" in stdout, stdout  # no summary, no verdict, no "failed"
    return harness[0], own


def _inside_ipopt(line: str) -> None:
    """The interrupted solve came back from IPOPT with the status CasADi gives a caught Ctrl-C."""
    assert "NonIpopt_Exception_Thrown" in line or "User_Requested_Stop" in line, line


@pytest.mark.parametrize("call, where", [(1, "while the replayed instances are built"), (4, "in a method's solve")])
def test_ctrl_c_inside_ipopt_stops_a_comparison(files, tmp_path, call, where):
    out, report = tmp_path / "cmp", tmp_path / "cmp.json"
    line, _ = _interrupted(files, ["compare", str(files["long"]), "--no-jit", "--quiet", "--out", str(out),
                                   "--json", str(report)], call, tmp_path)
    _inside_ipopt(line)
    assert not out.exists() and not report.exists(), where  # nothing stored
    assert [p.name for p in tmp_path.iterdir()] == [], list(tmp_path.iterdir())  # no lock, no temporary folder


def test_ctrl_c_stops_the_thesis_audit_and_stores_no_verdict(files, tmp_path):
    """reproduce runs the thesis' experiments: Ctrl-C inside the Furuta loop's third solve
    (gradient-newton, the experiment's solver) ends it with 130, nothing judged or stored."""
    out = tmp_path / "reproduce"
    _interrupted(files, ["reproduce", "--size", "tiny", "--only", "furuta-adaptive-rhc", "--quiet", "--out", str(out)],
                 3, tmp_path, HARNESS_SOLVER="gradient-newton", HARNESS_DELAY="0.0")
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_ctrl_c_inside_ipopt_stops_a_closed_loop(files, tmp_path):
    out = tmp_path / "far"
    line, _ = _interrupted(files, ["simulate", "furuta-adaptive-rhc", "--formulation", "constrained", "--solver",
                                   "ipopt", "--horizon", "40", "--steps", "3", "--no-figures", "--quiet",
                                   "--solver-options", json.dumps(json.loads('{"hessian_approximation": '
                                                                             '"limited-memory", "tol": 1e-30, '
                                                                             '"acceptable_tol": 1e-30, '
                                                                             '"max_iter": 10000000}')),
                                   "--out", str(out)], 1, tmp_path)
    _inside_ipopt(line)
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_ctrl_c_inside_ipopt_stops_a_study_which_resumes_nothing_half_done(files, tmp_path):
    out = tmp_path / "study"
    line, own = _interrupted(files, ["study", "long-study", "--workers", "1", "--quiet", "--out", str(out)], 1,
                             tmp_path, HARNESS_LOAD=str(files["long"]))
    _inside_ipopt(line)
    assert "0 of 1 runs are stored" in own[0] and "resume" in own[0]
    assert not list((out / "runs").glob("*.json")), "the interrupted case was stored"


def test_ctrl_c_inside_ipopt_stops_a_sweep(files, tmp_path):
    out = tmp_path / "sweep"
    line, own = _interrupted(files, ["sweep", str(files["sweep"]), "--problem-file", str(files["long"]), "--serial",
                                     "--quiet", "--out", str(out)], 1, tmp_path)
    _inside_ipopt(line)
    assert "0 of 1 runs are stored" in own[0]
    assert not list((out / "runs").glob("*.json")), "the interrupted run was stored"


# ----------------------------------------------------------------------------------- the mechanism
def _sigint_after(seconds: float) -> threading.Timer:
    timer = threading.Timer(seconds, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    return timer


def _long_ipopt(n: int = 20000):
    """A CasADi IPOPT solve that runs for seconds (≈ 1 s on the development machine, a tolerance it
    does not reach), and its arguments."""
    import casadi as ca

    x = ca.SX.sym("x", n)
    f = ca.sum1(ca.exp(ca.sin(3 * x))) + ca.sumsqr(x[1:] - x[:-1] ** 2) + ca.sumsqr(1 - x)
    g = ca.sin(x[1:]) * x[:-1] - 0.1
    solver = ca.nlpsol("s", "ipopt", {"x": x, "f": f, "g": g},
                       {"ipopt": {"print_level": 0, "max_iter": 100000, "tol": 1e-30, "acceptable_tol": 1e-30,
                                  "sb": "yes"}, "print_time": False, "error_on_fail": False})
    return solver, {"x0": 0.5, "lbg": -ca.inf, "ubg": 0}


def test_casadi_swallows_ctrl_c_and_the_one_check_turns_it_back():
    """What the mechanism is for: IPOPT interrupted by a real SIGINT returns a status (no
    KeyboardInterrupt reaches Python); the count moved, so check() raises it."""
    from workbench.core.boundary import interrupt

    interrupt.install()
    solver, args = _long_ipopt()
    n0 = interrupt.count()
    timer = _sigint_after(0.3)
    tic = time.monotonic()
    try:
        solver(**args)  # returns: CasADi caught the interrupt
    finally:
        timer.cancel()
    assert solver.stats()["return_status"] in ("NonIpopt_Exception_Thrown", "User_Requested_Stop")
    assert time.monotonic() - tic < 30, "the solve did not stop at Ctrl-C"
    assert interrupt.count() == n0 + 1
    with pytest.raises(KeyboardInterrupt):
        interrupt.check(n0)


def test_a_swallowing_solver_raises_through_solve_and_prepared():
    """A throw-away solver plug-in whose run() calls that IPOPT solve and returns a result as any
    solver does: Ctrl-C during it is a KeyboardInterrupt out of solve() and out of a prepared
    solver's call, never a SolveResult."""
    import casadi as ca

    import workbench as wb
    from workbench.core.solvers.base import SOLVERS, Solver, finish

    model = wb.Model.from_state_space("lag", ["x"], ["u"], {}, lambda x, u, p: [-x[0] + u[0]])
    problem = wb.HorizonProblem(model, 4, 0.1, lambda x, r: ca.sumsqr(x - r), reference=lambda t: [1.0])
    nlp = wb.build_nlp(problem, "embedded")
    p = problem.pack(problem.start_state(), problem.reference_window(None, 0.0))

    with SOLVERS.scope():
        @SOLVERS.register("swallows-ctrl-c")
        class Swallowing(Solver):
            def run(self, nlp, w0, p):
                solver, args = _long_ipopt(10000)
                timer = _sigint_after(0.2)
                try:
                    solver(**args)
                finally:
                    timer.cancel()
                return finish(nlp, self.name, w0, p, success=False, status="NonIpopt_Exception_Thrown",
                              message="interrupted", iterations=0, wall_time=0.0)

        with pytest.raises(KeyboardInterrupt):
            wb.solve(nlp, "swallows-ctrl-c", p=p)
        run = wb.prepared(nlp, "swallows-ctrl-c")
        with pytest.raises(KeyboardInterrupt):
            run(nlp.default_guess(p), p)
        # and nothing is left over: the next solve of a well-behaved solver is a result
        assert wb.solve(nlp, "ipopt", p=p).success


def test_interruptible_turns_a_failure_after_ctrl_c_into_the_interrupt_and_forgets_it_after():
    from workbench.core.boundary import interrupt

    interrupt.install()
    with pytest.raises(KeyboardInterrupt):
        with interrupt.interruptible():
            try:
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(0.05)
            except KeyboardInterrupt:
                pass  # swallowed, as CasADi does …
            raise RuntimeError("KeyboardInterruptException")  # … and failed on
    with interrupt.interruptible():  # the next run starts clean
        assert np.isfinite(1.0)
