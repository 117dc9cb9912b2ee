"""The notebooks are source: each notebooks/NN-name.py (jupytext percent format) is the source of
truth, paired with a NN-name.ipynb stored without outputs and holding the same cells; the sources
are lint-clean (pyflakes), assert the claims they print, and execute end to end in the quick size
(nbclient; a failing cell or a failed assert fails the test)."""
import ast
import time
from pathlib import Path

import jupytext
import nbformat
import pytest
from nbclient import NotebookClient
from pyflakes.api import check as pyflakes_check
from pyflakes.reporter import Reporter

FOLDER = Path(__file__).resolve().parents[1] / "notebooks"
SOURCES = sorted(FOLDER.glob("[0-9][0-9]-*.py"))
IDS = [p.stem for p in SOURCES]


def cells(nb) -> list[tuple[str, str]]:
    return [(c.cell_type, c.source.strip()) for c in nb.cells]


def test_every_notebook_is_a_pair_of_source_and_ipynb():
    assert {"00-define-your-own-problem", "01-formulations-head-to-head"} <= set(IDS)
    stored = {p.stem for p in FOLDER.glob("*.ipynb")}
    assert stored == set(IDS), f"unpaired: {sorted(stored ^ set(IDS))} (run jupytext, see notebooks/README.md)"
    assert not (FOLDER / "build_notebooks.py").exists(), "the .py notebooks are the source; nothing builds them"


@pytest.mark.parametrize("path", SOURCES, ids=IDS)
def test_ipynb_is_stored_without_outputs_and_in_sync(path):
    stored = nbformat.read(path.with_suffix(".ipynb"), as_version=4)
    nbformat.validate(stored)
    for cell in stored.cells:
        if cell.cell_type == "code":
            assert not cell.outputs and cell.execution_count is None, f"{path.stem}.ipynb: clear the outputs"
    source = jupytext.read(path)
    assert cells(stored) == cells(source), (
        f"{path.stem}.ipynb is out of date with {path.name}: "
        f"jupytext --update --to ipynb notebooks/{path.name}")
    assert source.metadata.get("jupytext", {}).get("formats") == "ipynb,py:percent", "pair the notebook"


@pytest.mark.parametrize("path", SOURCES, ids=IDS)
def test_notebook_source_is_lint_clean_and_asserts(path):
    text = path.read_text()
    messages: list[str] = []

    class Collect:
        def write(self, s):
            messages.append(s)

    problems = pyflakes_check(text, str(path), Reporter(Collect(), Collect()))
    assert problems == 0, "pyflakes:\n" + "".join(messages)
    asserts = [n for n in ast.walk(ast.parse(text)) if isinstance(n, ast.Assert)]
    assert len(asserts) >= 3, f"{path.name}: a notebook asserts the claims it prints ({len(asserts)} asserts)"


@pytest.mark.parametrize("path", SOURCES, ids=IDS)
def test_notebook_executes_in_quick_size(path, tmp_path, monkeypatch):
    monkeypatch.setenv("WORKBENCH_NOTEBOOK_SIZE", "quick")
    nb = jupytext.read(path)
    client = NotebookClient(nb, timeout=300, kernel_name="python3", allow_errors=False,
                            resources={"metadata": {"path": str(tmp_path)}})
    t0 = time.perf_counter()
    client.execute()  # raises CellExecutionError naming the failing cell (a failed assert included)
    images = sum("image/png" in out.get("data", {}) for cell in nb.cells if cell.cell_type == "code"
                 for out in cell.outputs)
    print(f"{path.stem}: {time.perf_counter() - t0:.1f} s, {images} figures")
    assert images >= 1, "a notebook tells its story with figures; none was displayed"
