"""Property-based trust tests that call ``main()`` and the user-facing constructors: random
command lines for every command, and every user-callable argument made to raise or return the
unexpected (None, a dict, nested lists, wrong shapes, NaN, comparison expressions …).

On the command line the outcome is one ``error: …`` line with exit code 2 — and then nothing ran
and nothing was written — or the command's own run starts (the heavy entry points are replaced
by a sentinel here, so every example stays fast: what is tested is what happens *before* a run).
At the API the outcome is a ValueError whose message starts with the argument's name."""
from __future__ import annotations

import contextlib
import os
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import workbench as wb
from workbench.cli.main import build_parser, main

ROOT = Path(__file__).resolve().parents[1]


class Ran(BaseException):
    """Raised where a command's run would start: its arguments passed every check."""


@contextlib.contextmanager
def runs_stopped_at_their_start():
    """Every command's run replaced by a sentinel (nothing is computed, nothing written by it)."""
    import workbench.experiments.compare.benchmark as benchmark
    import workbench.experiments.compare.comparison as comparison
    import workbench.experiments.compare.deploy as deploy
    import workbench.experiments.grid.study as study
    import workbench.experiments.grid.sweep as sweep
    import workbench.experiments.identification.from_log as from_log
    import workbench.experiments.ik.runs as ik
    import workbench.experiments.run as run
    import workbench.experiments.thesis.reproduce as reproduce

    def stop(*args, **kwargs):
        raise Ran

    with pytest.MonkeyPatch.context() as mp:
        for module, name in ((comparison, "compare"), (ik, "compare"), (run, "RunContext"), (study, "run_study"),
                             (sweep, "_run_claimed"), (from_log, "identify_from_log"), (reproduce, "reproduce"),
                             (deploy, "export_method"), (benchmark, "_run_claimed")):
            mp.setattr(module, name, stop)
        yield


def _subcommands() -> dict[str, list[str]]:
    """Each command (and experiment, study) → its option flags, read from the parser itself."""
    import argparse

    out: dict[str, list[str]] = {}

    def walk(parser: argparse.ArgumentParser, prefix: list[str]) -> None:
        subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
        if not subs:
            out[" ".join(prefix)] = sorted({s for a in parser._actions for s in a.option_strings if s not in ("-h",)})
            return
        for name, sub in subs[0].choices.items():
            walk(sub, prefix + [name])
    walk(build_parser(), [])
    return out


COMMANDS = _subcommands()
VALUES = ["", " ", "-", "0", "-1", "1", "2.5", "nan", "inf", "-inf", "1e300", str(10 ** 12), "x", "{}", "[1]",
          '{"max_iter": -1}', "a,b", ",", "toy", "furuta", "default", "out", "no/such/dir/x.json", "a-file",
          "tcp://", "constrained/ipopt", "embedded", "sweeps/furuta-horizon.toml"]
POSITIONALS = ["toy", "furuta", "arm7-ik", "", "nope", "a-file", "no-such.py", "x.toml", "out", "robot3", "vdp"]


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_any_command_line_is_one_error_line_before_anything_runs_or_a_run(data, tmp_path_factory):
    command = data.draw(st.sampled_from(sorted(COMMANDS)), label="command")
    flags = COMMANDS[command]
    token = st.one_of(st.sampled_from(flags) if flags else st.nothing(), st.sampled_from(VALUES),
                      st.text(alphabet="-abc,=./0123456789", max_size=6))
    positional = data.draw(st.lists(st.sampled_from(POSITIONALS), max_size=1), label="positional")
    argv = command.split() + positional + data.draw(st.lists(token, max_size=6), label="tokens")
    cwd = tmp_path_factory.mktemp("cwd")
    (cwd / "a-file").write_text("not a folder")
    before = sorted(p.name for p in cwd.iterdir())
    with runs_stopped_at_their_start(), pytest.MonkeyPatch.context() as mp, \
            contextlib.redirect_stdout(open(os.devnull, "w")):
        mp.chdir(cwd)
        import io
        err = io.StringIO()
        mp.setattr("sys.stderr", err)
        try:
            rc = main(argv)
        except Ran:
            return  # the arguments passed every check; the run would start here
    text = err.getvalue()
    assert "Traceback" not in text, (argv, text)
    if rc == 2:
        lines = [line for line in text.splitlines() if line.strip()]
        assert len(lines) == 1 and lines[0].startswith("error:"), (argv, text)
        assert sorted(p.name for p in cwd.iterdir()) == before, (argv, "something was written before the error")
    else:
        assert rc == 0, (argv, rc, text)  # listings, --help, a dry run


# ------------------------------------------------------------- every user-callable argument
EXCEPTIONS = [ValueError("v"), TypeError("t"), KeyError("k"), ZeroDivisionError("z"), RuntimeError("r"),
              IndexError("i"), AttributeError("a"), SystemExit(3), NotImplementedError("n")]


def _behaviour(kind: str, size: int, symbols: list):
    """A user function that misbehaves in the way ``kind`` says (its arguments are ``symbols``)."""
    def fn(*args):
        first = args[0] if args else None
        if kind.startswith("raise:"):
            raise EXCEPTIONS[int(kind.split(":")[1])]
        return {
            "none": None, "dict": {"a": 1}, "string": "expr", "true": True, "set": {1},
            "nested": [[first[0] if hasattr(first, "shape") else 0.0]] * max(size, 1),
            "too-many": [0.5] * (size + 2), "nan": [float("nan")] * max(size, 1), "inf": float("inf"),
            "array-wrong": np.zeros((size + 1, 3)),
            "eq": first[0] == 1 if isinstance(first, (ca.SX, ca.MX)) else True,
            "le": first[0] <= 1 if isinstance(first, (ca.SX, ca.MX)) else False,
        }[kind]
    return fn


KINDS = [f"raise:{i}" for i in range(len(EXCEPTIONS))] + ["none", "dict", "string", "true", "set", "nested",
                                                          "too-many", "nan", "inf", "array-wrong", "eq", "le"]


def _pendulum(inverse=None, input_matrix=None):
    inv = inverse or (lambda q, qd, qdd, p: [qdd[0] + ca.sin(q[0]), qdd[1]])
    return wb.Model.from_inverse_dynamics("two", ["a", "b"], {"m": (1.0, "")}, inv, input_matrix=input_matrix,
                                          controls=["F"] if input_matrix is not None else None)


def _horizon(**kw):
    model = kw.pop("model", None) or _pendulum()
    kw.setdefault("reference", lambda t: [0.1 * t, 0.0])
    return wb.HorizonProblem(model, 6, 1e-2, kw.pop("state_cost", lambda q, r: ca.sumsqr(q - r)), **kw)


SLOTS = {  # argument name → (what builds with the misbehaving function, the size it should return)
    "inverse_dynamics": (lambda f: _pendulum(inverse=f), 2),
    "input_matrix": (lambda f: _pendulum(input_matrix=f), 2),
    "rhs": (lambda f: wb.Model.from_state_space("s", ["x"], ["u"], {}, f), 1),
    "state_cost": (lambda f: _horizon(state_cost=f), 1),
    "control_cost": (lambda f: _horizon(control_cost=f), 1),
    "terminal_cost": (lambda f: _horizon(terminal_cost=f), 1),
    "path_constraints": (lambda f: _horizon(path_constraints=f), 1),
    "reference": (lambda f: _horizon(reference=f), 2),
    "objective": (lambda f: wb.StaticProblem("s", ["a", "b"], f, lambda x, th: [x[0] - 1], [0, 0]), 1),
    "constraints": (lambda f: wb.StaticProblem("s", ["a", "b"], lambda x, th: ca.sumsqr(x), f, [0, 0]), 1),
}
NEVER_VALID = {"eq", "le", "none", "dict", "string", "true", "set", "nested", "too-many", "nan", "inf", "array-wrong"}
# what is legitimate for that argument: a list of rows is how a matrix B is written
MAYBE_VALID = {("input_matrix", "nested"), ("reference", "nested")}  # (a column of numbers is numbers)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(slot=st.sampled_from(sorted(SLOTS)), kind=st.sampled_from(KINDS))
def test_every_user_function_that_misbehaves_is_a_value_error_naming_it(slot, kind):
    build, size = SLOTS[slot]
    fn = _behaviour(kind, size, [])
    try:
        build(fn)
    except ValueError as exc:
        message = str(exc)
        assert message.startswith(f"{slot}:") or (slot == "reference" and "reference:" in message), message
        assert "Traceback" not in message
        if kind.startswith("raise:"):
            assert isinstance(exc.__cause__, type(EXCEPTIONS[int(kind.split(':')[1])])), exc.__cause__
            assert "test_trust_properties.py:" in message  # the user's line
        return
    assert kind not in NEVER_VALID and not kind.startswith("raise:") or (slot, kind) in MAYBE_VALID, \
        f"{slot} accepted a function that {kind}"


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(kind=st.sampled_from(KINDS), slot=st.sampled_from(["state_cost", "path_constraints", "reference",
                                                            "inverse_dynamics"]))
def test_a_problem_file_with_a_misbehaving_function_is_one_line_from_the_cli(kind, slot, tmp_path_factory):
    """The same through a user's problem file and ``workbench compare FILE``."""
    folder = tmp_path_factory.mktemp("file")
    call = {"state_cost": "_horizon(state_cost=BAD)", "path_constraints": "_horizon(path_constraints=BAD)",
            "reference": "_horizon(reference=BAD)", "inverse_dynamics": "_horizon(model=_pendulum(inverse=BAD))"}[slot]
    size = SLOTS[slot][1]
    (folder / "bad.py").write_text(
        "import sys\n"
        f"sys.path.insert(0, {str(Path(__file__).parent)!r})\n"
        "from test_trust_properties import _behaviour, _horizon, _pendulum\n"
        "from workbench import ProblemDefinition, Scenario\n"
        f"BAD = _behaviour({kind!r}, {size}, [])\n"
        f"PROBLEM = ProblemDefinition('bad', 'bad', {{'default': Scenario('default', 'd', lambda: {call})}})\n")
    import io

    import workbench.experiments.compare.comparison as comparison

    def stop(*args, **kwargs):
        raise Ran
    with pytest.MonkeyPatch.context() as mp:  # the scenario is built and checked; the replay would start
        mp.setattr(comparison, "replay_instances", stop)
        mp.chdir(folder)
        err = io.StringIO()
        mp.setattr("sys.stderr", err)
        try:
            rc = main(["compare", "bad.py", "--methods", "constrained/ipopt", "--no-jit", "--no-report", "--quiet"])
        except Ran:
            assert (slot, kind) in MAYBE_VALID, f"{slot} that {kind} was accepted"
            return
    text = err.getvalue()
    assert rc == 2 and text.count("\n") == 1 and "Traceback" not in text, text
    assert text.startswith(f"error: {slot}:") or "reference:" in text, text
