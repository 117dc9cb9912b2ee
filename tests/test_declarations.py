"""Problem modules declare, the framework registers and runs: the one loader (built-ins and a
user's file alike), the closed-loop solver defaults read from the solver classes, the public
namespaces a problem file uses."""
from __future__ import annotations

import textwrap

import numpy as np
import pytest

import workbench as wb
from workbench.core.solvers import SOLVERS
from workbench.experiments.closed_loop.controller import RHCLoop, rhc_solver_options
from workbench.experiments.experiment import EXPERIMENTS, IDENTIFIABLE, STUDIES
from workbench.experiments.problems import find_experiment, load_builtins

@pytest.fixture(autouse=True)
def _registries_restored(monkeypatch):
    """What a test's user files register is gone after it (other tests list every experiment)."""
    for registry in (EXPERIMENTS, STUDIES, IDENTIFIABLE):
        monkeypatch.setattr(registry, "_items", dict(registry._items))


USER_FILE = '''
from dataclasses import dataclass

from workbench import (ClosedLoopExperiment, ClosedLoopOptions, ClosedLoopRun, Experiment, Model, ProblemDefinition,
                       Scenario, register_experiment, option)
from workbench.blocks import AdaptiveTracker, ComputedTorque, KinematicBlock, Plant, ReferenceTracking, RFPT
import numpy as np

MODEL = Model.from_inverse_dynamics("{tag}", ["q"], {{"m": (2.0, "mass [kg]"), "k": (5.0, "stiffness [N/m]")}},
                                    lambda q, qd, qdd, p: [p["m"] * qdd[0] + p["k"] * q[0]],
                                    variants={{"approximate": {{"m": 1.5}}}})


def reference(t):
    return np.array([0.1 * np.sin(t)]), np.array([0.1 * np.cos(t)]), np.array([-0.1 * np.sin(t)])


@dataclass(frozen=True, kw_only=True)
class Opts(ClosedLoopOptions):
    """A spring tracked by RFPT."""

    steps: int = option(200, "control steps", low=1)


def make_run(opts, adaptive):
    tracker = AdaptiveTracker(KinematicBlock(6.0, 1e-3, 1, "PID"), ComputedTorque(MODEL, "approximate"),
                              RFPT(1e4, -1.0, 0.1 / 1e4) if adaptive else None)
    return ClosedLoopRun("spring", Plant(MODEL, 1e-3, "exact"), ReferenceTracking(tracker, reference),
                         np.array([0.0, 0.1]), opts.steps)


PROBLEM = ProblemDefinition("{tag}", "a spring", {{"default": Scenario("default", "x", lambda: None)}})
EXPERIMENTS = [ClosedLoopExperiment("{tag}-declared", "declared", options=Opts, make_run=make_run)]
# the equivalent spelling: registered while the file is executed
CALLED = register_experiment(ClosedLoopExperiment("{tag}-called", "called", options=Opts, make_run=make_run))
EXPERIMENTS.append(CALLED)  # listed as well: registered once, not twice
'''


def test_a_user_file_declares_experiments_the_loader_registers_them(tmp_path):
    path = tmp_path / "spring.py"
    path.write_text(textwrap.dedent(USER_FILE.format(tag="spring-user")))
    definition = wb.load_problem(path)
    assert definition.name == "spring-user"
    assert {"spring-user-declared", "spring-user-called"} <= set(EXPERIMENTS.names())
    assert wb.load_problem(path) is definition  # loaded again: nothing registered twice
    res = wb.run_experiment("spring-user-declared", compare_adaptive=True, progress=False, figures=False)
    a, n = res.summary["adaptive"], res.summary["non_adaptive"]
    assert a["finite"] and n["finite"] and a["rms_error_nominal"][0] < n["rms_error_nominal"][0]


def test_a_malformed_declaration_names_the_file(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("from workbench import ProblemDefinition, Scenario\n"
                   "PROBLEM = ProblemDefinition('bad-decl', 'b', {'default': Scenario('default', 'x', lambda: None)})\n"
                   "EXPERIMENTS = {'not': 'a list'}\n")
    with pytest.raises(ValueError, match=r"bad\.py: EXPERIMENTS must be a list of experiment declarations, got dict"):
        wb.load_problem(bad)
    other = tmp_path / "other.py"
    other.write_text("from workbench import ProblemDefinition, Scenario\n"
                     "PROBLEM = ProblemDefinition('o', 'o', {'default': Scenario('default', 'x', lambda: None)})\n"
                     "EXPERIMENTS = [42]\n")
    with pytest.raises(ValueError, match=r"other\.py: EXPERIMENTS: expected an Experiment, got a int"):
        wb.load_problem(other)


def test_the_builtins_are_registered_from_their_declarations():
    import importlib
    import pkgutil

    import workbench_problems

    load_builtins()
    declared = {"EXPERIMENTS": EXPERIMENTS, "STUDIES": STUDIES, "IDENTIFIABLES": IDENTIFIABLE}
    seen = {k: 0 for k in declared}
    for info in pkgutil.walk_packages(workbench_problems.__path__, "workbench_problems."):
        module = importlib.import_module(info.name)
        for attr, registry in declared.items():
            for item in getattr(module, attr, ()):
                assert registry.get(item.name) is item, (info.name, item.name)
                seen[attr] += 1
    assert seen == {"EXPERIMENTS": 11, "STUDIES": 2, "IDENTIFIABLES": 2}, seen


# ---------------------------------------------------------------------- the closed loop's solver defaults
def _loop(**kw) -> RHCLoop:
    from workbench_problems.scara import build
    return RHCLoop(build(1), tracker=None, x0=np.zeros(8), **kw)


def test_closed_loop_solver_defaults_come_from_the_solver_classes():
    loop = _loop(solver_defaults={"step_stop": 0.1}, jit="auto")
    gn = rhc_solver_options(loop, "gradient-newton", {}, None)
    assert gn == {"max_iter": SOLVERS.get("gradient-newton").cycle_max_iter, "step_stop": 0.1, "jit": True}
    # riccati-newton: no per-cycle budget of its own, no step_stop option, compiled at any horizon
    assert rhc_solver_options(loop, "riccati-newton", {}, None) == {"jit": True}
    assert rhc_solver_options(loop, "ipopt", {}, 7) == {"max_iter": 7, "jit": True}
    assert rhc_solver_options(loop, "do-mpc", {}, None) == {}  # no jit option (and no per-cycle budget): nothing set
    # the user's solver options win over every default
    assert rhc_solver_options(loop, "gradient-newton", {"jit": False, "step_stop": 0.5}, None)["step_stop"] == 0.5
    # "auto" on a horizon longer than the class's jit_max_horizon: not compiled
    from workbench_problems.scara import build
    long = RHCLoop(build(2), tracker=None, x0=np.zeros(8), jit="auto")
    assert long.problem.horizon > SOLVERS.get("gradient-newton").jit_max_horizon
    assert rhc_solver_options(long, "gradient-newton", {}, None)["jit"] is False
    assert "jit" not in rhc_solver_options(_loop(jit=None), "gradient-newton", {}, None)  # None: the solver's own
    with pytest.raises(ValueError, match="jit: expected True, False, 'auto' or None"):
        _loop(jit="sometimes")
    with pytest.raises(ValueError, match="solver: unknown solver 'newtonn'"):
        _loop(solver="newtonn")


def test_the_experiments_build_their_rhc_controllers_as_before():
    """What scara and furuta used to choose by solver name, now from the classes: the same options."""
    def options_of(name, **kw):
        exp = find_experiment(name)
        return exp.build_run(exp.options.create(kw), True).controller.rhc.solver_options

    assert options_of("scara-heavy-rhc") == {"max_iter": 30, "step_stop": 1e-2, "jit": True}
    assert options_of("scara-heavy-rhc", set=2) == {"jit": True}  # riccati-newton: compiled at any horizon
    assert options_of("scara-heavy-rhc", set=2, solver="gradient-newton") == {"max_iter": 30, "step_stop": 1e-2,
                                                                           "jit": False}
    assert options_of("scara-heavy-rhc", jit="off", max_iter=5) == {"max_iter": 5, "step_stop": 1e-2, "jit": False}
    assert options_of("furuta-adaptive-rhc") == {"max_iter": 30}  # no force penalty: the solver's jit default
    assert options_of("furuta-adaptive-rhc", penalty=1000.0) == {"max_iter": 30, "jit": True}
    assert options_of("furuta-lugre") == {"max_iter": 30, "jit": True}
    assert options_of("furuta-lugre", jit=False, solver="gradient-descent") == {"jit": False}
    with pytest.raises(ValueError, match="max_iter, solver_options: give the per-cycle iteration budget once"):
        find_experiment("furuta-lugre").options.create({"max_iter": 5, "solver_options": {"max_iter": 9}})


# ---------------------------------------------------------------------- the public namespaces
def test_the_building_blocks_namespace_is_lazy_and_complete():
    import workbench.blocks as blocks
    from workbench.blocks.control import RFPT
    from workbench.blocks.plant import Plant

    assert blocks.RFPT is RFPT and blocks.Plant is Plant
    for name in blocks.__all__:
        assert getattr(blocks, name) is not None, name
    with pytest.raises(AttributeError, match="no attribute 'Nothing'"):
        blocks.Nothing  # noqa: B018
    for name in wb.__all__:
        assert getattr(wb, name) is not None, name
    with pytest.raises(AttributeError, match="no attribute 'run_closed_loop'"):
        wb.run_closed_loop  # noqa: B018  (a runner, not a public name)


def test_the_readme_problem_file_example_runs(tmp_path):
    """The README's "A problem file" example, as a file with a PROBLEM beside it: loaded by path,
    its experiment runs like a built-in and RFPT tracks better than the plain CTC."""
    import re
    from pathlib import Path

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    block = next(b for b in re.findall(r"```python\n(.*?)```", readme, flags=re.S) if '"spring-rfpt"' in b)
    path = tmp_path / "spring.py"
    path.write_text(block + "\nfrom workbench import ProblemDefinition, Scenario\n"
                    "PROBLEM = ProblemDefinition('spring', 'a spring', {'default': Scenario('default', 'x', lambda: None)})\n")
    wb.load_problem(path)
    res = wb.run_experiment("spring-rfpt", compare_adaptive=True, steps=2000, progress=False, figures=False)
    a, n = res.summary["adaptive"], res.summary["non_adaptive"]
    assert a["finite"] and a["rms_error_nominal"][0] * 2 < n["rms_error_nominal"][0], (a, n)
