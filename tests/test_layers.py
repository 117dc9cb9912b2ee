"""The layers of workbench/ import only downward, and no modules import each other in a circle.

Read from the source with ``ast`` — every ``import`` statement, those inside functions and
``if TYPE_CHECKING:`` blocks included, so a lazy import cannot hide a dependency:

    cli → api (workbench/__init__.py, api.py) → experiments / report → loop → blocks → core
    problems → experiments, report, loop, blocks, core;  report ↛ experiments
    export (standalone C of a compiled solve) → core; experiments, problems, api, cli → export

``import a.b.c`` is an edge to the module ``a.b.c``; ``from a.b import c`` to ``a.b.c`` if that
is a module, else to ``a.b``. The implicit import of parent packages is not an edge (it would
make every module depend on ``workbench/__init__.py``).
"""
from __future__ import annotations

import ast
from functools import lru_cache
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "workbench"

# layer -> the layers it may import (itself included)
ALLOWED = {
    "core": {"core"},
    "blocks": {"blocks", "core"},
    "loop": {"loop", "blocks", "core"},
    "report": {"report", "loop", "blocks", "core"},
    "export": {"export", "core"},
    "experiments": {"experiments", "report", "export", "loop", "blocks", "core"},
    "problems": {"problems", "experiments", "report", "export", "loop", "blocks", "core"},
    "api": {"api", "experiments", "report", "export", "loop", "blocks", "core"},
    "cli": {"cli", "api", "experiments", "report", "export", "loop", "blocks", "core"},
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
