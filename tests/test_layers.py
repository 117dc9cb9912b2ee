"""The layers of workbench/ import only downward, no modules import each other in a circle, and
the built-in problems (the top-level folder problems/) are data and wiring on the public API.

Read from the source with ``ast`` — every ``import`` statement, those inside functions and
``if TYPE_CHECKING:`` blocks included, so a lazy import cannot hide a dependency:

    cli → api (workbench/__init__.py, api/) → experiments / report → loop → blocks → metrics → core
    report ↛ experiments; metrics: pure functions of a run's data (numbers in, numbers out)
    problems/ → the public names of ``workbench`` and ``workbench.blocks``, casadi, numpy, the
                standard library and each other; no file over PROBLEM_MAX_LINES lines
    export (standalone C of a compiled solve) → core; experiments, api, cli → export

``import a.b.c`` is an edge to the module ``a.b.c``; ``from a.b import c`` to ``a.b.c`` if that
is a module, else to ``a.b``. The implicit import of parent packages is not an edge (it would
make every module depend on ``workbench/__init__.py``).

Plug-in discovery is not an edge either: a :class:`~workbench.core.registry.Registry` imports its
*home* by name with :mod:`importlib` at run time (no import statement, so nothing here sees it),
because the plug-ins import the registry, not the reverse. ``tests/test_registry.py`` checks what
keeps that honest: a registry's module imports none of its plug-ins, and a home lies in the
registry's own layer or is the built-in problems.
"""
from __future__ import annotations

import ast
import sys
from functools import lru_cache
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "workbench"
PROBLEMS = ROOT.parent / "problems"
PROBLEM_MAX_LINES = 250

# layer -> the layers it may import (itself included)
ALLOWED = {
    "core": {"core"},
    "metrics": {"metrics", "core"},
    "blocks": {"blocks", "metrics", "core"},
    "loop": {"loop", "blocks", "metrics", "core"},
    "report": {"report", "loop", "blocks", "metrics", "core"},
    "export": {"export", "core"},
    "experiments": {"experiments", "report", "export", "loop", "blocks", "metrics", "core"},
    "api": {"api", "experiments", "report", "export", "loop", "blocks", "metrics", "core"},
    "cli": {"cli", "api", "experiments", "report", "export", "loop", "blocks", "metrics", "core"},
}

# Not a layering violation: the catalogue *discovers* the built-in problems (pkgutil over the
# package, then importlib by the names found) — how plug-ins are found; it names no problem.
DISCOVERY = {("workbench.experiments.problems", "workbench_problems")}

# Known violations in code other sessions are rebuilding right now. Each entry is one edge
# (importer, imported), so the list can only shrink: an entry that no longer occurs fails
# test_allow_list_is_current, a new violation fails test_layers_import_only_downward.
EXPECTED_TO_BE_FIXED: set[tuple[str, str]] = set()


def _module_name(path: Path, root: Path) -> str:
    parts = path.relative_to(root.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports_of(name: str, is_package: bool, source: str, modules: set[str] | dict) -> set[str]:
    """The modules among ``modules`` that the module ``name`` imports anywhere in ``source``."""
    package = name if is_package else name.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # relative: `from ..x import y` inside package a.b → a.x
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base for a in node.names]
        else:
            continue
        for target in targets:
            while target and target not in modules:  # `import a.b.attr`: the module a.b
                target = target.rpartition(".")[0]
            if target and target != name:
                found.add(target)
    return found


@lru_cache(maxsize=None)
def _graph() -> dict[str, frozenset[str]]:
    paths = {_module_name(p, ROOT): p for p in sorted(ROOT.rglob("*.py"))}
    return {name: frozenset(imports_of(name, path.name == "__init__.py", path.read_text(encoding="utf-8"), paths))
            for name, path in paths.items()}


def _layer(name: str) -> str | None:
    parts = name.split(".")
    if parts == ["workbench"] or parts[1:] == ["api"]:
        return "api"
    return parts[1] if len(parts) > 1 and parts[1] in ALLOWED else None


def _violations() -> set[tuple[str, str]]:
    return {(source, target) for source, targets in _graph().items() for target in targets
            if (source, target) not in DISCOVERY and _layer(target) not in ALLOWED[_layer(source)]}


def cycles(graph: dict[str, frozenset[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)

    for root in sorted(graph):
        if root in index:
            continue
        visit(root)
        work = [(root, iter(sorted(graph[root])))]
        while work:
            node, children = work[-1]
            for child in children:
                if child not in index:
                    visit(child)
                    work.append((child, iter(sorted(graph.get(child, ())))))
                    break
                if child in on_stack:
                    low[node] = min(low[node], index[child])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    component = []
                    while not component or component[-1] != node:
                        component.append(stack.pop())
                        on_stack.discard(component[-1])
                    if len(component) > 1:
                        found.append(sorted(component))
    return found


def test_every_module_is_in_a_layer():
    assert _graph(), "no modules found"
    assert not [n for n in _graph() if _layer(n) is None], "modules outside every layer"


def test_layers_import_only_downward():
    new = sorted(_violations() - EXPECTED_TO_BE_FIXED)
    listing = "\n".join(f"  {a} → {b}" for a, b in new)
    assert not new, "imports against the layers (importer → imported):\n" + listing


def test_allow_list_is_current():
    stale = sorted(EXPECTED_TO_BE_FIXED - _violations())
    assert not stale, "fixed — remove from EXPECTED_TO_BE_FIXED:\n" + "\n".join(f"  {a} → {b}" for a, b in stale)


def test_no_import_circles():
    graph = {a: frozenset(b for b in targets if (a, b) not in EXPECTED_TO_BE_FIXED) for a, targets in _graph().items()}
    circles = cycles(graph)
    assert not circles, "import circles:\n" + "\n".join("  " + " ↔ ".join(c) for c in circles)


def test_the_checker_sees_lazy_relative_and_from_imports():
    """What the tests above stand on: every kind of import statement is an edge."""
    modules = {"pkg", "pkg.a", "pkg.b", "pkg.sub", "pkg.sub.c", "pkg.sub.d", "pkg.e"}
    source = ("import pkg.a\n"
              "from pkg import b\n"                       # a submodule
              "from pkg.sub import helper\n"              # an attribute of a package
              "from . import d\n"                         # relative, same package
              "def f():\n    from ..e import thing\n"    # lazy and relative, parent package
              "if False:\n    import pkg.sub.c.attr\n")  # an attribute path
    assert imports_of("pkg.sub.x", False, source, modules) == {"pkg.a", "pkg.b", "pkg.sub", "pkg.sub.d", "pkg.e",
                                                               "pkg.sub.c"}
    assert imports_of("pkg.sub", True, "from . import d\nfrom .c import y\n", modules) == {"pkg.sub.d", "pkg.sub.c"}
    assert cycles({"a": frozenset({"b"}), "b": frozenset({"c"}), "c": frozenset({"a"}), "d": frozenset({"a"})}) \
        == [["a", "b", "c"]]
    assert cycles({"a": frozenset({"b"}), "b": frozenset()}) == []
    assert _layer("workbench.blocks.identification.online") == "blocks" and _layer("workbench") == "api"


# ---------------------------------------------------------------------- problems/: data and wiring
#: third-party packages a problem file may import besides the workbench's public API
PROBLEM_PACKAGES = {"casadi", "numpy"}


def public_names() -> dict[str, set[str]]:
    """The public namespaces a problem file may import from: module → its ``__all__``."""
    import workbench
    import workbench.blocks
    return {"workbench": set(workbench.__all__), "workbench.blocks": set(workbench.blocks.__all__)}


def problem_import_errors(source: str, public: dict[str, set[str]]) -> list[str]:
    """What in ``source`` (a problem file) reaches past the public API: an import of a module that
    is not a public namespace, the standard library, casadi/numpy or a sibling problem module; a
    name that is not public; ``wb.X`` on the imported ``workbench`` for a non-public ``X``."""
    errors, aliases = [], set()
    tree = ast.parse(source)
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                top = a.name.split(".")[0]
                if a.name in public:
                    if a.name == "workbench":
                        aliases.add(a.asname or "workbench")
                elif not (top in sys.stdlib_module_names or top in PROBLEM_PACKAGES or top == "workbench_problems"):
                    errors.append(f"line {node.lineno}: import {a.name}")
        elif isinstance(node, ast.ImportFrom):
            module = node.module or ""
            top = module.split(".")[0]
            if node.level or top == "workbench_problems" or top in PROBLEM_PACKAGES or top in sys.stdlib_module_names:
                continue
            if module not in public:
                errors.append(f"line {node.lineno}: from {module} import …")
                continue
            errors += [f"line {node.lineno}: from {module} import {a.name} (not public)" for a in node.names
                       if a.name not in public[module] and a.name != "*"]
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in aliases \
                and node.attr not in public["workbench"]:
            errors.append(f"line {node.lineno}: {node.value.id}.{node.attr} (not public)")
    return sorted(errors, key=lambda e: int(e.split(":")[0].split()[1]))


def test_problems_import_only_the_public_api():
    files = sorted(PROBLEMS.rglob("*.py"))
    assert len(files) >= 15, f"problem files not found under {PROBLEMS}"
    public = public_names()
    found = {str(f.relative_to(PROBLEMS)): problem_import_errors(f.read_text(encoding="utf-8"), public) for f in files}
    bad = {f: e for f, e in found.items() if e}
    assert not bad, "problems/ reaching past the public API:\n" + "\n".join(
        f"  {f}: {'; '.join(e)}" for f, e in sorted(bad.items()))


def test_problem_files_are_small():
    sizes = {str(f.relative_to(PROBLEMS)): len(f.read_text(encoding="utf-8").splitlines())
             for f in sorted(PROBLEMS.rglob("*.py"))}
    big = {f: n for f, n in sizes.items() if n > PROBLEM_MAX_LINES}
    assert not big, f"problem files over {PROBLEM_MAX_LINES} lines: {big}"


def test_the_problem_checker_refuses_internals_plotting_and_private_names():
    public = {"workbench": {"Model", "costs", "verdicts"}, "workbench.blocks": {"Plant"}}
    clean = ("from __future__ import annotations\nimport math\nfrom dataclasses import dataclass\n"
             "import casadi as ca\nimport numpy as np\nimport workbench as wb\n"
             "from workbench import Model, costs\nfrom workbench.blocks import Plant\n"
             "from workbench_problems.furuta import build\nfrom . import sibling\nx = wb.verdicts.outperforms\n")
    assert problem_import_errors(clean, public) == []
    dirty = ("import matplotlib.pyplot as plt\nimport pandas as pd\n"
             "from workbench.experiments.closed_loop.runner import run_closed_loop\n"
             "def f():\n    from workbench.core.solvers import SOLVERS\n"
             "from workbench.blocks.control import RFPT\nfrom workbench import Secret\n"
             "import workbench as wb\ny = wb.experiments\n")
    errors = problem_import_errors(dirty, public)
    assert [e.split(":")[0] for e in errors] == [f"line {n}" for n in (1, 2, 3, 5, 6, 7, 9)], errors
    assert "import matplotlib.pyplot" in errors[0] and "Secret (not public)" in errors[5] and "wb.experiments" in errors[6]
