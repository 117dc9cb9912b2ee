"""The command line, the benchmarks and the notebooks call only the Python API: every file in
workbench/cli/, benchmarks/ and notebooks/ imports from the workbench package only ``workbench``
(its ``__all__``) and ``workbench.api`` (the cli also its own modules), and touches ``wb.NAME``
only for public names.

Read from the source with ``ast`` — every import statement, those inside functions included.
Other packages (argparse, numpy, …) are free, and so is ``workbench_problems``: the built-in
problems are data the benchmarks time (their builders and constants), not workbench internals.
Every public name of :mod:`workbench.api` is documented (each argument named in its docstring)
and exported by :mod:`workbench`.
"""
from __future__ import annotations

import ast
import inspect
import re
from pathlib import Path

import pytest

import workbench
import workbench.api as api

ROOT = Path(__file__).resolve().parents[1]
FILES = (sorted((ROOT / "workbench" / "cli").glob("*.py")) + sorted((ROOT / "benchmarks").glob("*.py"))
         + sorted((ROOT / "notebooks").glob("[0-9][0-9]-*.py")))


def violations(source: str, package: str, own: str | None = None) -> list[str]:
    """What ``source`` (a module of ``package``) uses of the workbench package beyond its API:
    ``own`` names a subpackage the module may import freely (the cli's own modules)."""
    found: list[str] = []
    aliases: set[str] = set()  # names bound to the workbench package itself
    public = set(workbench.__all__)
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name == "workbench":
                    aliases.add(alias.asname or "workbench")
                elif alias.name.startswith("workbench.") and alias.name != "workbench.api" \
                        and not (own and (alias.name + ".").startswith(own + ".")):
                    found.append(f"line {node.lineno}: import {alias.name}")
        elif isinstance(node, ast.ImportFrom):
            module = node.module or ""
            if node.level:  # relative: resolved against the module's package
                parts = package.split(".")
                module = ".".join(parts[: len(parts) - node.level + 1] + ([module] if module else []))
            if module != "workbench" and not module.startswith("workbench."):
                continue
            if own and (module + ".").startswith(own + "."):
                continue
            if module == "workbench":
                found += [f"line {node.lineno}: from workbench import {a.name} (not in workbench.__all__)"
                          for a in node.names if a.name not in public and a.name != "api"]
            elif module == "workbench.api":
                found += [f"line {node.lineno}: from workbench.api import {a.name} (not in workbench.api.__all__)"
                          for a in node.names if a.name not in api.__all__]
            else:
                found.append(f"line {node.lineno}: from {module} import …")
    for node in ast.walk(ast.parse(source)):  # wb.NAME: a public name, never a path into the package
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in aliases \
                and node.attr not in public and node.attr != "api":
            found.append(f"line {node.lineno}: {node.value.id}.{node.attr} (not in workbench.__all__)")
    return found


@pytest.mark.parametrize("path", FILES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_cli_and_benchmarks_use_only_the_api(path):
    cli = path.parent.name == "cli"
    package = "workbench.cli" if cli else path.parent.name
    found = violations(path.read_text(encoding="utf-8"), package, "workbench.cli" if cli else None)
    assert not found, f"{path.relative_to(ROOT)} reaches past workbench.api:\n  " + "\n  ".join(found)


def test_the_checker_sees_every_kind_of_import():
    source = ("import workbench as wb\n"
              "import workbench.experiments.run\n"                  # a module path
              "from workbench.core.io import atomic_write_json\n"   # a from-import
              "from workbench import compare, experiments\n"        # a subpackage through the package
              "from workbench.api import compare, run_named\n"      # not an API name
              "from . import common\n"                              # relative, own package: free
              "from ..experiments import run\n"                     # relative, elsewhere
              "def f():\n    import workbench.loop.simulate\n"      # lazy
              "x = wb.experiments.grid\n"                           # an attribute path
              "y = wb.compare\n"
              "import workbench_problems.furuta\n")                 # data, free
    found = violations(source, "workbench.cli", "workbench.cli")
    assert [f.split(":")[0] for f in found] == ["line 2", "line 3", "line 4", "line 5", "line 7", "line 9",
                                                "line 10"], found
    assert violations("from workbench.cli.common import finish\n", "benchmarks") != []


@pytest.mark.parametrize("name", api.__all__)
def test_every_api_name_is_exported_and_documents_its_arguments(name):
    obj = getattr(api, name)
    assert getattr(workbench, name) is obj, f"workbench.{name} is not workbench.api.{name}"
    doc = inspect.getdoc(obj) or ""
    assert len(doc) > 40, f"{name}: no docstring"
    if inspect.isfunction(obj):
        missing = [p for p in inspect.signature(obj).parameters
                   if p != "values" and not re.search(rf"(?<![\w.]){p}\b", doc)]
        assert not missing, f"{name}: its docstring does not name {missing}"
