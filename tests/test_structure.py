"""The shape of the project: the top-level entries, small modules, small folders, and docstrings
that state contracts rather than the history of the code.

* Top level (what git tracks): exactly pyproject.toml, README.md, workbench/, problems/,
  notebooks/, tests/, plus benchmarks/, docs/, sweeps/, .ci/ and the dot-files git needs.
* No module anywhere (workbench/, problems/, tests/, benchmarks/, notebooks/) over
  :data:`MODULE_MAX_LINES` lines; the files of problems/ have their own, smaller bound
  (tests/test_layers.py).
* No folder under workbench/ with more than :data:`FOLDER_MAX_MODULES` modules (``__init__``
  aside), the plug-in folders — one file per solver, formulation, renderer, figure set — aside.
* No text in the code, tests, notebooks or docs points at a ticket ("the … of ticket N"): a
  docstring says what holds, not where it came from.
"""
from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
REQUIRED = {"pyproject.toml", "README.md", "workbench", "problems", "notebooks", "tests"}
OPTIONAL = {"benchmarks", "docs", "sweeps", ".ci", ".gitignore", ".gitattributes", ".github"}
MODULE_MAX_LINES = 400
FOLDER_MAX_MODULES = 12
#: folders of one plug-in per file (a new solver is a new file there, never an edit elsewhere)
PLUGIN_FOLDERS = {"workbench/core/solvers", "workbench/core/formulations", "workbench/report/renderers",
                  "workbench/report/figures", "workbench/cli"}  # cli: one module per sub-command
SOURCES = ("workbench", "problems", "tests", "benchmarks", "notebooks")
#: modules over the limit that another change is splitting right now; shrink-only (an entry back
#: under the limit fails test_the_over_long_list_is_current)
OVER_LONG: dict[str, str] = {}
# the word is assembled so that this file does not match itself
TICKET = re.compile(r"\b" + "iss" + r"ues?\b", re.I)


def _tracked() -> list[str]:
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    return out.splitlines()


def test_the_top_level_holds_exactly_the_project_entries():
    top = {path.split("/")[0] for path in _tracked()}
    assert REQUIRED <= top, f"missing at the top level: {sorted(REQUIRED - top)}"
    assert top <= REQUIRED | OPTIONAL, f"not a top-level entry of the project: {sorted(top - REQUIRED - OPTIONAL)}"
    assert not (ROOT / "workbench" / "problems").exists(), "the built-in problems live in the top-level problems/"


def _modules() -> list[Path]:
    return [p for folder in SOURCES for p in sorted((ROOT / folder).rglob("*.py")) if "__pycache__" not in p.parts]


def _sizes() -> dict[str, int]:
    return {str(p.relative_to(ROOT)): len(p.read_text(encoding="utf-8").splitlines()) for p in _modules()}


def test_no_module_is_over_the_line_limit():
    over = {p: n for p, n in _sizes().items() if n > MODULE_MAX_LINES and p not in OVER_LONG}
    assert not over, f"modules over {MODULE_MAX_LINES} lines (split them by job): {over}"


def test_the_over_long_list_is_current():
    sizes = _sizes()
    done = [p for p in OVER_LONG if sizes.get(p, 0) <= MODULE_MAX_LINES]
    assert not done, f"back under {MODULE_MAX_LINES} lines (or gone) — remove from OVER_LONG: {done}"


def test_no_folder_of_workbench_has_more_than_a_dozen_modules():
    counts = {}
    for folder in sorted({p.parent for p in (ROOT / "workbench").rglob("*.py") if "__pycache__" not in p.parts}):
        rel = str(folder.relative_to(ROOT))
        if rel not in PLUGIN_FOLDERS:
            counts[rel] = len([p for p in folder.glob("*.py") if p.name != "__init__.py"])
    over = {f: n for f, n in counts.items() if n > FOLDER_MAX_MODULES}
    assert not over, f"folders with more than {FOLDER_MAX_MODULES} modules (one subpackage per job): {over}"
    assert all((ROOT / f).is_dir() for f in PLUGIN_FOLDERS)


def test_docstrings_state_contracts_not_history():
    texts = _modules() + [p for p in (ROOT / "notebooks").glob("*.ipynb")] + [ROOT / "README.md"]
    texts += sorted((ROOT / "docs").rglob("*.md")) if (ROOT / "docs").is_dir() else []
    hits = [f"{p.relative_to(ROOT)}:{i}: {line.strip()[:80]}" for p in texts
            for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1) if TICKET.search(line)]
    assert not hits, "state the contract instead of pointing at a ticket:\n" + "\n".join(hits)
