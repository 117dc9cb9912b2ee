"""One way to find plug-ins: every registry has a home, imported whole on the first lookup.

* The mechanism, on a package written to a temporary folder: lazy discovery (sub-packages
  included, ``_private`` modules left out), the origin of each name, re-entrant lookups, a
  plug-in that fails to import, duplicate and unknown names, ``remove`` and ``scope``.
* The meta-test, on the library as it is (in a fresh interpreter, so that no other test's
  registrations count): each registry's names come exactly from the modules of its home that
  contain a registration call for it (read from the source with ``ast``), name for name.
* A plug-in module dropped into a copy of the tree (a formulation, a solver, a renderer, a
  filter, a problem module with an experiment, a study and an identifiable model) is found
  with no list edited.
* Layers: a home is imported by name (:mod:`importlib`), never by an ``import`` statement, so
  ``tests/test_layers.py`` — which reads import statements — sees no edge for it. That is
  the point (the plug-ins import the registry, not the reverse); what keeps it honest is checked
  here: a registry's module imports none of its plug-ins, and a home lies in the registry's own
  layer or is the built-in problems (``workbench_problems``, above every layer).
"""
from __future__ import annotations

import ast
import json
import os
import shutil
import subprocess
import sys
import textwrap
import uuid
from pathlib import Path

import pytest

from workbench.core.registry import Registry, home_modules

ROOT = Path(__file__).resolve().parents[1]

# Registries filled by another loader, with the reason; shrink-only (an entry that gets a home
# fails test_every_library_registry_has_a_home). Empty: every registry has a home.
WITHOUT_HOME: dict[str, str] = {}


# ---------------------------------------------------------------------------------------------- the mechanism
def _write(root: Path, files: dict[str, str]) -> None:
    for rel, text in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text), encoding="utf-8")


@pytest.fixture
def plugins(tmp_path, monkeypatch):
    """A fresh package ``pkg`` with ``base.THINGS = Registry("thing", home=pkg)`` and plug-ins."""
    pkg = f"plugpkg_{uuid.uuid4().hex[:8]}"
    _write(tmp_path / pkg, {
        "__init__.py": "",
        "base.py": f"from workbench.core.registry import Registry\nTHINGS = Registry('thing', home={pkg!r})\n",
        "alpha.py": f"from {pkg}.base import THINGS\nTHINGS.add('alpha', 1)\n",
        "helper.py": "VALUE = 3\n",
        "reentrant.py": f"from {pkg}.base import THINGS\nSEEN = THINGS.names()\n",
        "_private.py": f"from {pkg}.base import THINGS\nTHINGS.add('private', 0)\n",
        "sub/__init__.py": "",
        "sub/beta.py": f"from {pkg}.base import THINGS\n\n@THINGS.register('beta')\nclass Beta:\n    pass\n",
    })
    monkeypatch.syspath_prepend(str(tmp_path))
    yield pkg, tmp_path / pkg
    for name in [n for n in sys.modules if n == pkg or n.startswith(pkg + ".")]:
        del sys.modules[name]


def test_the_home_is_imported_on_the_first_lookup_and_a_dropped_module_is_found(plugins):
    import importlib
    pkg, folder = plugins
    things = importlib.import_module(f"{pkg}.base").THINGS
    assert f"{pkg}.alpha" not in sys.modules  # nothing imported before a lookup
    _write(folder, {"gamma.py": f"from {pkg}.base import THINGS\nTHINGS.add('gamma', 7)\n"})  # no list edited
    assert things.names() == ["alpha", "gamma", "beta"]  # modules by dotted name, sub-packages included
    assert things.get("gamma") == 7 and things.get("beta").name == "beta"
    assert {n: things.origin(n) for n in things} == {"alpha": f"{pkg}.alpha", "beta": f"{pkg}.sub.beta",
                                                    "gamma": f"{pkg}.gamma"}
    assert "private" not in things and f"{pkg}._private" not in sys.modules
    assert sys.modules[f"{pkg}.reentrant"].SEEN == ["alpha", "gamma"]  # a lookup during discovery: what is there
    assert home_modules(pkg) == [pkg, f"{pkg}.alpha", f"{pkg}.base", f"{pkg}.gamma", f"{pkg}.helper",
                                 f"{pkg}.reentrant", f"{pkg}.sub", f"{pkg}.sub.beta"]


def test_unknown_duplicate_remove_and_scope(plugins):
    import importlib
    pkg, _ = plugins
    things = importlib.import_module(f"{pkg}.base").THINGS
    with pytest.raises(ValueError, match=r"unknown thing 'zeta'; known: alpha, beta"):
        things.get("zeta")
    with pytest.raises(ValueError, match=rf"thing 'alpha' is registered twice \(first by {pkg}.alpha\)"):
        things.add("alpha", 2)
    with pytest.raises(ValueError, match="a plug-in name must be a non-empty string"):
        things.add("", 2)
    assert [] not in things and len(things) == 2
    with things.scope():
        things.add("delta", 4)
        assert things.remove("alpha") == 1 and things.names() == ["beta", "delta"]
    assert things.names() == ["alpha", "beta"] and things.origin("alpha") == f"{pkg}.alpha"
    with pytest.raises(ValueError, match="unknown thing 'delta'"):
        things.remove("delta")


def test_a_plugin_that_fails_to_import_is_reported_and_retried(plugins):
    import importlib
    pkg, folder = plugins
    _write(folder, {"broken.py": "raise ImportError('needs the package frobnicate')\n"})
    things = importlib.import_module(f"{pkg}.base").THINGS
    with pytest.raises(ImportError, match="frobnicate"):
        things.names()
    _write(folder, {"broken.py": f"from {pkg}.base import THINGS\nTHINGS.add('mended', 5)\n"})
    importlib.invalidate_caches()
    assert "mended" in things.names()


def test_a_registry_without_a_home_holds_what_is_registered():
    reg = Registry("widget")
    assert reg.names() == [] and reg.home is None
    reg.add("w", 1)
    assert reg.items() == [("w", 1)] and reg.module == __name__


# ---------------------------------------------------------------------------------------------- the library
_DUMP = """
import importlib, json, pkgutil, sys
import workbench
from workbench.core.registry import Registry, home_modules
for info in pkgutil.walk_packages(workbench.__path__, "workbench."):
    importlib.import_module(info.name)
found = {}
for module in list(sys.modules.values()):
    for value in list(vars(module).values()):
        if isinstance(value, Registry):
            found[id(value)] = value
out = []
for reg in found.values():
    names = reg.names()
    homes = home_modules(reg.home) if reg.home else []
    attr = next(a for a, v in vars(sys.modules[reg.module]).items() if v is reg)
    out.append({"kind": reg.kind, "module": reg.module, "attr": attr, "home": reg.home, "names": names,
                "declared": reg.declared,
                "origins": {n: reg.origin(n) for n in names}, "home_modules": homes,
                "files": {m: sys.modules[m].__file__ for m in homes + [reg.module]}})
print(json.dumps(out))
"""


def _env(*path: str) -> dict:
    """This process's environment with ``path`` first on the import path."""
    return {**os.environ, "PYTHONPATH": os.pathsep.join([*path, *sys.path]), "MPLBACKEND": "Agg"}


def _library_registries() -> list[dict]:
    """Every Registry of the library, after importing every module of workbench/ (and the
    homes), in a fresh interpreter: no other test's registration counts."""
    if not hasattr(_library_registries, "cache"):
        run = subprocess.run([sys.executable, "-c", _DUMP], capture_output=True, text=True, timeout=600,
                             env=_env(str(ROOT), str(ROOT / ".dev")))
        assert run.returncode == 0, run.stderr[-3000:]
        _library_registries.cache = json.loads(run.stdout.strip().splitlines()[-1])
    return _library_registries.cache


def _dotted(node: ast.AST) -> str:
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        return f"{_dotted(node.value)}.{node.attr}"
    return ""


def _registrars(source: str, attr: str) -> dict[str, ast.FunctionDef]:
    """The functions of the registry's module that register into it (``register_renderer``, …)."""
    calls = {f"{attr}.add", f"{attr}.register"}
    return {node.name: node for node in ast.parse(source).body if isinstance(node, ast.FunctionDef)
            and any(isinstance(c, ast.Call) and _dotted(c.func) in calls for c in ast.walk(node))}


def _literal_name(call: ast.Call) -> str | None:
    """The name a registration call registers, where it is spelt out: the first argument, or
    the first argument / ``name=`` of the object built in place (``Experiment("toy", …)``)."""
    for node in (call.args[:1] or [kw.value for kw in call.keywords if kw.arg == "name"]):
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            return node.value
        if isinstance(node, ast.Call):
            return _literal_name(node)
    return None


def _static_registrations(path: str, attr: str, registrars: dict[str, ast.FunctionDef],
                          declared: str | None = None) -> list[str | None]:
    """The registration calls for registry ``attr`` in a module's source (those inside the
    registrar functions themselves left out), each with its literal name or None — and, for a
    registry that reads declarations, each object of the module's top-level ``declared = [...]``
    (or ``declared = Object(...)``) assignment."""
    tree = ast.parse(Path(path).read_text(encoding="utf-8"))
    inside = {id(n) for f in ast.walk(tree) if isinstance(f, ast.FunctionDef) and f.name in registrars
              for n in ast.walk(f)}
    wanted = {f"{attr}.add", f"{attr}.register", *registrars}
    calls = [_literal_name(node) for node in ast.walk(tree) if isinstance(node, ast.Call) and id(node) not in inside
             and (_dotted(node.func) in wanted or _dotted(node.func).rpartition(".")[2] in registrars)]
    for node in tree.body if declared else ():
        if isinstance(node, (ast.Assign, ast.AnnAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            if any(isinstance(tg, ast.Name) and tg.id == declared for tg in targets):
                items = node.value.elts if isinstance(node.value, (ast.List, ast.Tuple)) else [node.value]
                calls += [_literal_name(item) if isinstance(item, ast.Call) else None for item in items]
    return calls


def test_every_library_registry_has_a_home():
    registries = _library_registries()
    kinds = {r["kind"] for r in registries}
    assert {"formulation", "solver", "report kind", "figure set", "filter", "deformation", "stepper", "executor",
            "experiment", "study", "identifiable model", "problem", "IK method", "problem collection"} <= kinds, kinds
    homeless = {r["kind"] for r in registries if not r["home"]}
    assert homeless <= set(WITHOUT_HOME), f"registries without a home: {sorted(homeless - set(WITHOUT_HOME))}"
    assert not set(WITHOUT_HOME) - homeless, f"have a home now — remove from WITHOUT_HOME: {set(WITHOUT_HOME) - homeless}"
    assert len({r["kind"] for r in registries}) == len(registries), "two registries of one kind"


@pytest.mark.parametrize("kind", ["formulation", "solver", "report kind", "figure set", "filter", "deformation",
                                  "stepper", "executor", "experiment", "study", "identifiable model", "problem",
                                  "IK method", "problem collection"])
def test_the_names_found_are_the_plugin_modules_present(kind):
    """Runtime: which module registered each name. Source: which modules of the home contain a
    registration call for this registry. They agree, module for module and name for name."""
    reg = next(r for r in _library_registries() if r["kind"] == kind)
    assert reg["names"], f"{kind}: nothing found in {reg['home']}"
    registrars = _registrars(Path(reg["files"][reg["module"]]).read_text(encoding="utf-8"), reg["attr"])
    static = {m: _static_registrations(reg["files"][m], reg["attr"], registrars, reg["declared"])
              for m in reg["home_modules"]}
    static = {m: calls for m, calls in static.items() if calls}
    by_origin: dict[str, list[str]] = {}
    for name, origin in reg["origins"].items():
        by_origin.setdefault(origin, []).append(name)
    assert set(by_origin) <= set(reg["home_modules"]), f"{kind}: registered outside {reg['home']}: {by_origin}"
    assert set(by_origin) == set(static), (f"{kind}: modules registering at run time {sorted(by_origin)} vs "
                                           f"modules with a registration call {sorted(static)}")
    for module, calls in static.items():
        if None not in calls:
            assert sorted(calls) == sorted(by_origin[module]), (kind, module)


def test_discovery_adds_no_hidden_layering():
    """A registry's module imports none of its plug-in modules, and a home lies in the
    registry's own layer (the second part of the dotted name) or is the built-in problems."""
    sys.path.insert(0, str(ROOT / "tests"))
    from test_layers import _graph  # the import graph of workbench/ from the source
    graph = _graph()
    for reg in _library_registries():
        if not reg["home"]:
            continue
        plugins = set(reg["origins"].values()) - {reg["module"]}
        assert not set(graph.get(reg["module"], ())) & plugins, (reg["kind"], "imports its own plug-ins")
        own_layer, home = reg["module"].split(".")[:2], reg["home"].split(".")
        assert home[0] == "workbench_problems" or home[:2] == own_layer, (reg["kind"], reg["home"])


# ---------------------------------------------------------------------------------------------- drop-in
_PROBES = {
    "workbench/core/formulations/zz_probe.py": """
        from workbench.core.formulations.base import FORMULATIONS
        from workbench.core.formulations.constrained import Constrained

        @FORMULATIONS.register("probe-formulation")
        class Probe(Constrained):
            pass
    """,
    "workbench/core/solvers/zz_probe.py": """
        from workbench.core.solvers.base import SOLVERS, Solver

        @SOLVERS.register("probe-solver")
        class Probe(Solver):
            pass
    """,
    "workbench/report/renderers/zz_probe.py": """
        from workbench.report.renderers.registry import register_renderer

        @register_renderer("probe-kind")
        def render(folder):
            return folder
    """,
    "workbench/blocks/filters/zz_probe.py": """
        from workbench.blocks.filters.registry import FILTERS, FilterKind

        FILTERS.add("probe-filter", FilterKind("probe-filter", lambda loop: None, (), "a probe"))
    """,
    "workbench_problems/zz_probe.py": """
        from dataclasses import dataclass

        from workbench.experiments.experiment import Experiment, register_experiment
        from workbench.experiments.grid.study import StudyDefinition, StudyOptions, register_study
        from workbench.experiments.identification.from_log import Identifiable, register_identifiable
        from workbench.experiments.options import Options

        @dataclass(frozen=True, kw_only=True)
        class ProbeOptions(Options):
            pass

        @dataclass(frozen=True, kw_only=True)
        class ProbeStudyOptions(StudyOptions):
            pass

        def run_case(case):
            return {}

        register_experiment(Experiment("probe-experiment", "a probe", ProbeOptions, lambda o, c: None))
        register_study(StudyDefinition(name="probe-study", description="a probe", methods=("m",),
                                       conditions={"c": {}}, run_case=run_case, options=ProbeStudyOptions))
        register_identifiable(Identifiable("probe-model", lambda: None, ("a",)))
    """,
}

_LIST = """
import json
import workbench as wb
from workbench.blocks.filters import FILTERS
from workbench.experiments.experiment import EXPERIMENTS
from workbench.experiments.grid.study import STUDIES
from workbench.experiments.identification.from_log import IDENTIFIABLE
from workbench.report.renderers import RENDERERS
print(json.dumps({r.kind: r.names() for r in (wb.FORMULATIONS, wb.SOLVERS, RENDERERS, FILTERS, EXPERIMENTS,
                                              STUDIES, IDENTIFIABLE)} | {"at": wb.__file__}))
"""


def test_a_plugin_module_dropped_into_a_copy_of_the_tree_is_found(tmp_path):
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    shutil.copytree(ROOT / "workbench", tmp_path / "workbench", ignore=ignore)
    shutil.copytree(ROOT / "problems", tmp_path / "workbench_problems", ignore=ignore)
    _write(tmp_path, _PROBES)
    run = subprocess.run([sys.executable, "-c", _LIST], capture_output=True, text=True, timeout=600, cwd=tmp_path,
                         env=_env(str(tmp_path)))
    assert run.returncode == 0, run.stderr[-3000:]
    names = json.loads(run.stdout.strip().splitlines()[-1])
    assert names.pop("at") == str(tmp_path / "workbench" / "__init__.py")
    assert names["formulation"][-1] == "probe-formulation" and names["solver"][-1] == "probe-solver"
    assert "probe-kind" in names["report kind"] and names["filter"][-1] == "probe-filter"
    assert "probe-experiment" in names["experiment"] and "probe-study" in names["study"]
    assert "probe-model" in names["identifiable model"]
    # and nothing else changed: the built-in names in their order
    assert names["formulation"][:-1] == ["constrained", "embedded", "single-constraint"]
