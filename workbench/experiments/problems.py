"""Problems and what they offer: scenarios and methods (for ``compare``), experiments, studies
and identifiable models — and the one loader that reads them from a problem module.

A problem file is a module defining ``PROBLEM = ProblemDefinition(...)`` and/or declaring
``EXPERIMENTS = [...]``, ``STUDIES = [...]``, ``IDENTIFIABLES = [...]`` (see
:mod:`workbench.experiments.experiment`). The built-ins are the modules of
:mod:`workbench_problems` (the top-level folder ``problems/``, sub-packages included), walked
once by :func:`load_builtins`; any path to a ``.py`` file is loaded by :func:`load_problem`, and
such a file may import the modules beside it. Both go through :func:`register_declarations`.
"""
from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from workbench.core.registry import Registry
from workbench.experiments.experiment import EXPERIMENTS, IDENTIFIABLE, STUDIES

__all__ = ["Method", "Scenario", "ProblemDefinition", "PROBLEMS", "DECLARATIONS", "load_problem", "list_problems",
           "load_builtins", "register_declarations", "find_experiment", "all_experiments"]


@dataclass(frozen=True)
class Method:
    """A formulation × solver pair with its options."""

    formulation: str
    solver: str
    formulation_options: dict = field(default_factory=dict)
    solver_options: dict = field(default_factory=dict)
    label: str = ""

    def __post_init__(self) -> None:
        for what in ("formulation", "solver"):
            if not isinstance(getattr(self, what), str) or not getattr(self, what).strip():
                raise ValueError(f"Method: {what}: expected a name, got {getattr(self, what)!r}")
        for what in ("formulation_options", "solver_options"):
            if not isinstance(getattr(self, what), dict):
                raise ValueError(f"Method: {what}: expected a dict of options, got {getattr(self, what)!r}")
        if not isinstance(self.label, str):
            raise ValueError(f"Method: label: expected a string, got {self.label!r}")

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

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise ValueError(f"Scenario: name: expected a non-empty string, got {self.name!r}")
        where = f"Scenario {self.name!r}"
        if not callable(self.build):
            raise ValueError(f"{where}: build: expected a function returning the problem, got "
                             f"{type(self.build).__name__}")
        if isinstance(self.steps, bool) or not isinstance(self.steps, int) or self.steps < 1:
            raise ValueError(f"{where}: steps: must be a positive integer, got {self.steps!r}")
        if not isinstance(self.reference_method, Method):
            raise ValueError(f"{where}: reference_method: expected a Method, got {type(self.reference_method).__name__}")
        if isinstance(self.t0, bool) or not isinstance(self.t0, (int, float)) or self.t0 != self.t0 \
                or abs(self.t0) == float("inf"):
            raise ValueError(f"{where}: t0: expected a finite number [s], got {self.t0!r}")


@dataclass
class ProblemDefinition:
    """A problem for ``workbench compare``: scenarios, the methods to compare (None: every
    applicable formulation × solver) and, optionally, a head-to-head of its own:
    ``compare(scenario=, methods=, steps=, jit=, progress=) -> Result`` (e.g. the three IK
    methods of arm7-ik, which are not formulation × solver pairs)."""

    name: str
    description: str
    scenarios: dict[str, Scenario]
    methods: list[Method] | None = None
    default_scenario: str = "default"
    compare: Callable[..., Any] | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise ValueError(f"ProblemDefinition: name: expected a non-empty string, got {self.name!r}")
        where = f"ProblemDefinition {self.name!r}"
        if not isinstance(self.scenarios, dict) or not self.scenarios:
            raise ValueError(f"{where}: scenarios: expected a dict name → Scenario with at least one entry, got "
                             f"{self.scenarios!r}")
        bad = [k for k, v in self.scenarios.items() if not isinstance(v, Scenario)]
        if bad:
            raise ValueError(f"{where}: scenarios: {bad[0]!r} is a {type(self.scenarios[bad[0]]).__name__}, expected "
                             "a Scenario")
        if self.methods is not None and (not isinstance(self.methods, list)
                                         or not all(isinstance(m, Method) for m in self.methods)):
            raise ValueError(f"{where}: methods: expected a list of Method (or None: every applicable pair)")
        if self.methods is not None and len({m.name for m in self.methods}) != len(self.methods):
            raise ValueError(f"{where}: methods: two methods have the same name; give one a label")
        if self.default_scenario not in self.scenarios and len(self.scenarios) == 1 and self.default_scenario == "default":
            self.default_scenario = next(iter(self.scenarios))
        if self.default_scenario not in self.scenarios:
            raise ValueError(f"{where}: default_scenario: {self.default_scenario!r} is not one of its scenarios "
                             f"({', '.join(self.scenarios)})")
        if self.compare is not None and not callable(self.compare):
            raise ValueError(f"{where}: compare: expected a function or None")

    def scenario(self, name: str | None = None) -> Scenario:
        if name is not None and (not isinstance(name, str) or not name.strip()):
            raise ValueError(f"scenario: expected a scenario name of problem {self.name!r} ({', '.join(self.scenarios)}),"
                             f" got {name!r}")
        name = name or self.default_scenario
        if name not in self.scenarios:
            raise ValueError(f"scenario: unknown scenario {name!r} of problem {self.name!r}; known: {', '.join(self.scenarios)}")
        return self.scenarios[name]


def _admit_problem(problem: Any) -> None:
    if not isinstance(problem, ProblemDefinition):
        raise TypeError(f"PROBLEM must be a ProblemDefinition, got {type(problem).__name__}")


#: The built-in problems: the ``PROBLEM`` of each module of :mod:`workbench_problems`, read on the
#: first lookup. A user's problem file is loaded by :func:`load_problem`, not added here.
PROBLEMS: Registry[ProblemDefinition] = Registry("problem", home="workbench_problems", declared="PROBLEM",
                                                 single=True, admit=_admit_problem)
#: the registries a problem module declares into besides PROBLEMS (its EXPERIMENTS, STUDIES, IDENTIFIABLES)
DECLARATIONS = (EXPERIMENTS, STUDIES, IDENTIFIABLE)


def register_declarations(module: Any, where: str | None = None) -> ProblemDefinition | None:
    """Register what a problem module declares and return its ``PROBLEM`` (None if it has none).

    The one loader: every registry reads the module with :meth:`~workbench.core.registry.Registry.read`,
    the call its discovery of the built-ins makes for each module of its home — ``EXPERIMENTS``,
    ``STUDIES``, ``IDENTIFIABLES`` (lists), each item registered once (an item the module
    registered itself with ``register_experiment(...)``, the equivalent spelling, is not
    registered again). where: how messages name the module (default: its name). A declaration
    of the wrong shape, or a name registered twice, is a ValueError naming the module.
    """
    where = where or module.__name__
    problem = getattr(module, "PROBLEM", None)
    if problem is not None and not isinstance(problem, ProblemDefinition):
        raise ValueError(f"problem: {where}: PROBLEM must be a ProblemDefinition, got {type(problem).__name__}")
    for registry in DECLARATIONS:
        try:
            registry.read(module, where)
        except ValueError as exc:
            raise ValueError(f"problem: {exc}") from None
    return problem


def load_builtins() -> None:
    """Discover the built-ins: every registry a problem module declares into reads every module
    of :mod:`workbench_problems` (once; later calls do nothing)."""
    for registry in (PROBLEMS, *DECLARATIONS):
        registry.discover()


def _module_names() -> dict[str, str]:
    """Short module name ("first_order") → the name of the problem it defines."""
    return {PROBLEMS.origin(name).rsplit(".", 1)[-1]: name for name in PROBLEMS}


def _load_file(path: Path):
    """Execute a user's problem file as a module; the folder it is in is importable meanwhile
    (and stays so for the modules it imported lazily)."""
    path = path.resolve()
    digest = hashlib.sha1(str(path).encode()).hexdigest()[:12]
    name = f"workbench_user_problem_{path.stem}_{digest}"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise ValueError(f"problem: cannot load {str(path)!r} as a Python module")
    module = importlib.util.module_from_spec(spec)
    folder = str(path.parent)
    if folder not in sys.path:
        sys.path.insert(0, folder)
    sys.modules[name] = module
    cwd = os.getcwd()
    try:
        spec.loader.exec_module(module)
    except SyntaxError as exc:
        del sys.modules[name]
        raise ValueError(f"problem: {path} line {exc.lineno}: syntax error: {exc.msg}") from None
    except ImportError as exc:
        del sys.modules[name]
        raise ValueError(f"problem: {path}: cannot import {exc.name or exc} ({exc})") from None
    except SystemExit as exc:  # a problem file does not end the program that loads it
        del sys.modules[name]
        raise ValueError(f"problem: {path} called sys.exit({exc.code!r}) while loading; a problem file defines "
                         "things, it does not end the program") from None
    except Exception as exc:
        del sys.modules[name]
        raise ValueError(f"problem: {path} raised {type(exc).__name__} while loading: {exc}") from None
    finally:
        moved = os.getcwd() != cwd
        if moved:
            os.chdir(cwd)  # the caller's relative paths keep their meaning
    if moved:
        del sys.modules[name]
        raise ValueError(f"problem: {path} changed the working directory while loading (os.chdir); a problem file "
                         "must not — use paths relative to its own folder (Path(__file__).parent) instead")
    return module


def load_problem(problem: "str | os.PathLike | ProblemDefinition") -> ProblemDefinition:
    """A problem by name (``furuta``), by path to a problem file, or a definition as it is."""
    if isinstance(problem, ProblemDefinition):
        return problem
    if not isinstance(problem, (str, os.PathLike)):
        raise ValueError(f"problem: expected a name, a path to a .py file or a ProblemDefinition, got "
                         f"{type(problem).__name__}")
    text = os.fspath(problem)
    path = Path(text)
    if path.suffix == ".py" or os.sep in text:
        if path.suffix != ".py":
            raise ValueError(f"problem: {text!r} is not a .py file")
        if not path.is_file():
            raise ValueError(f"problem: no such file {text!r}")
        module = _load_file(path)
        definition = register_declarations(module, where=text)
        if definition is None:
            raise ValueError(f"problem: {text!r} does not define PROBLEM = ProblemDefinition(...)")
        return definition
    load_builtins()
    short = _module_names()
    for candidate in (text, text.replace("_", "-"), short.get(text), short.get(text.replace("-", "_"))):
        if candidate in PROBLEMS:
            return PROBLEMS.get(candidate)
    raise ValueError(f"problem: unknown problem {text!r}; built-in: {', '.join(sorted(PROBLEMS.names()))} "
                     f"(or give a path to a .py file defining PROBLEM)")


def list_problems() -> list[ProblemDefinition]:
    load_builtins()
    return [PROBLEMS.get(n) for n in sorted(PROBLEMS.names())]


def all_experiments() -> dict[str, Any]:
    """Every registered experiment, name → :class:`~workbench.experiments.experiment.Experiment`."""
    load_builtins()
    return dict(EXPERIMENTS.items())


def find_experiment(name: str):
    load_builtins()
    if not isinstance(name, str) or name not in EXPERIMENTS:
        raise ValueError(f"experiment: unknown experiment {name!r}; known: {', '.join(sorted(EXPERIMENTS.names()))}")
    return EXPERIMENTS.get(name)
