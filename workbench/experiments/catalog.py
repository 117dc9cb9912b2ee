"""Problem files and what they offer: scenarios (for ``compare``), methods, experiments
(for ``simulate``). A problem file is a module defining ``PROBLEM = ProblemDefinition(...)``;
built-ins live in the ``problems`` package, and any path to a ``.py`` file works the same way.
"""
from __future__ import annotations

import argparse
import importlib
import importlib.util
import pkgutil
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

__all__ = ["Method", "Scenario", "Experiment", "ProblemDefinition", "load_problem", "list_problems",
           "find_experiment", "all_experiments"]


@dataclass(frozen=True)
class Method:
    """A formulation × solver pair with its options."""

    formulation: str
    solver: str
    formulation_options: dict = field(default_factory=dict)
    solver_options: dict = field(default_factory=dict)
    label: str = ""

    @property
    def name(self) -> str:
        return self.label or f"{self.formulation}/{self.solver}"

    def config(self) -> dict:
        return {"name": self.name, "formulation": self.formulation, "solver": self.solver,
                "formulation_options": dict(self.formulation_options), "solver_options": dict(self.solver_options)}


@dataclass
class Scenario:
    """A named problem instance. ``build(**kwargs)`` returns a StaticProblem or HorizonProblem.

    For horizon problems the comparison replays ``steps`` receding-horizon steps: the initial
    states are produced once by ``reference_method`` in hypothetical-model mode (the next
    x(1) is the optimised x(2)), starting on ``problem.reference`` at t0.
    """

    name: str
    description: str
    build: Callable[..., Any]
    steps: int = 50
    reference_method: Method = field(default_factory=lambda: Method("constrained", "ipopt"))
    t0: float = 0.0
    notes: str = ""


@dataclass
class Experiment:
    """A named closed-loop run for ``workbench simulate NAME``.

    ``add_arguments(parser)`` adds its own options; ``run(args)`` performs it and returns a
    JSON-serialisable summary dict (``--json`` and ``--out`` are handled by the CLI and passed
    in ``args.json`` / ``args.out``).
    """

    name: str
    description: str
    run: Callable[[argparse.Namespace], dict]
    add_arguments: Callable[[argparse.ArgumentParser], None] = lambda parser: None


@dataclass
class ProblemDefinition:
    name: str
    description: str
    scenarios: dict[str, Scenario]
    methods: list[Method] | None = None  # None: every applicable formulation × solver
    experiments: dict[str, Experiment] = field(default_factory=dict)
    default_scenario: str = "default"
    # Optional custom head-to-head (e.g. the three IK methods of arm7-ik): compare(args) -> dict
    compare: Callable[[argparse.Namespace], dict] | None = None

    def scenario(self, name: str | None = None) -> Scenario:
        name = name or self.default_scenario
        if name not in self.scenarios:
            raise ValueError(f"scenario: unknown scenario {name!r} of problem {self.name!r}; known: {sorted(self.scenarios)}")
        return self.scenarios[name]


def _builtin_modules() -> dict[str, str]:
    """Short name → module path of every module of the ``problems`` package and its sub-packages
    (``problems/examples/cartpole.py`` is ``cartpole``); packages themselves are not problems."""
    import workbench.problems
    out: dict[str, str] = {}
    for m in pkgutil.walk_packages(workbench.problems.__path__, prefix="workbench.problems."):
        short = m.name.rsplit(".", 1)[-1]
        if m.ispkg or short.startswith("_"):
            continue
        if short in out:
            raise ValueError(f"problem module name {short!r} is used twice ({out[short]}, {m.name})")
        out[short] = m.name
    return dict(sorted(out.items()))


def _builtin_names(include_all: bool = False) -> list[str]:
    """Modules of the ``problems`` package (sub-packages included); by default only those
    defining PROBLEM."""
    mods = _builtin_modules()
    if include_all:
        return list(mods)
    return [n for n, path in mods.items()
            if isinstance(getattr(importlib.import_module(path), "PROBLEM", None), ProblemDefinition)]


def load_problem(name_or_path: str) -> ProblemDefinition:
    """A built-in problem by name (``furuta``) or a user's problem file by path."""
    path = Path(name_or_path)
    if path.suffix == ".py":
        if not path.is_file():
            raise ValueError(f"problem: no such file {name_or_path!r}")
        mod_name = f"workbench_user_problem_{abs(hash(str(path.resolve())))}"
        folder = str(path.resolve().parent)
        if folder not in sys.path:  # so the file may `import helper` from a module beside it
            sys.path.insert(0, folder)
        spec = importlib.util.spec_from_file_location(mod_name, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[mod_name] = module
        spec.loader.exec_module(module)
    else:
        mod = name_or_path.replace("-", "_")
        names = _builtin_names()
        if mod not in names:
            # a problem may be asked for by its PROBLEM.name ("two-link") as well as its module name
            by_name = {load_problem(n).name.replace("-", "_"): n for n in names}
            if mod not in by_name:
                raise ValueError(f"problem: unknown problem {name_or_path!r}; built-in: {', '.join(names)} "
                                 f"(or give a path to a .py file defining PROBLEM)")
            mod = by_name[mod]
        module = importlib.import_module(_builtin_modules()[mod])
    problem = getattr(module, "PROBLEM", None)
    if not isinstance(problem, ProblemDefinition):
        raise ValueError(f"problem: {name_or_path!r} does not define PROBLEM = ProblemDefinition(...)")
    return problem


def list_problems() -> list[ProblemDefinition]:
    return [load_problem(n) for n in _builtin_names()]


def all_experiments() -> dict[str, tuple[str, Experiment]]:
    """Every experiment of every built-in module: ``PROBLEM.experiments`` and a module-level
    ``EXPERIMENTS`` list (for modules that add closed-loop runs to a problem defined elsewhere)."""
    out: dict[str, tuple[str, Experiment]] = {}
    for mod_name, path in _builtin_modules().items():
        module = importlib.import_module(path)
        prob = getattr(module, "PROBLEM", None)
        exps = list(prob.experiments.values()) if isinstance(prob, ProblemDefinition) else []
        exps += list(getattr(module, "EXPERIMENTS", []))
        for exp in exps:
            if exp.name in out:
                raise ValueError(f"experiment {exp.name!r} is defined twice ({out[exp.name][0]}, {mod_name})")
            out[exp.name] = (mod_name, exp)
    return out


def find_experiment(name: str) -> Experiment:
    exps = all_experiments()
    if name not in exps:
        raise ValueError(f"experiment: unknown experiment {name!r}; known: {', '.join(sorted(exps)) or 'none'}")
    return exps[name][1]
