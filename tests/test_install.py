"""The project works installed non-editably, not only from the checkout.

A wheel is built from a copy of the sources and installed into a temporary folder (``pip
install --no-deps --no-build-isolation --no-index --target``: no network, the dependencies are
those of this environment); ``workbench list`` and ``workbench compare furuta`` then run from
another directory with only that folder first on the path, and both packages — ``workbench``
and the top-level ``problems/`` installed as ``workbench_problems`` (pyproject.toml's package-dir
mapping, every package listed there) — must resolve there. The editable mode is what the rest of
the suite runs on.
"""
from __future__ import annotations

import importlib.util
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: what a build reads: the metadata and the two package trees
SOURCES = ("pyproject.toml", "README.md", "workbench", "problems")


def _packages(folder: str, name: str) -> set[str]:
    """The packages of a source folder (every folder with an __init__.py), named as installed."""
    root = ROOT / folder
    return {".".join((name, *p.parent.relative_to(root).parts)) for p in root.rglob("__init__.py")
            if "__pycache__" not in p.parts}


def test_pyproject_lists_every_package_of_the_tree():
    import tomllib

    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = _packages("workbench", "workbench") | _packages("problems", "workbench_problems")
    assert found == listed, (f"add to [tool.setuptools] packages in pyproject.toml: {sorted(found - listed)}; "
                             f"remove: {sorted(listed - found)}")


def _can_build_wheels() -> bool:
    """setuptools builds wheels itself from 70.1 on; before, it needs the ``wheel`` package (the test extra)."""
    import setuptools
    version = tuple(int(p) for p in setuptools.__version__.split(".")[:2] if p.isdigit())
    return version >= (70, 1) or importlib.util.find_spec("wheel") is not None


def _run(args: list[str], cwd: Path, env: dict, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)


def test_a_non_editable_install_runs_from_another_directory(tmp_path):
    if not _can_build_wheels():
        pytest.fail("building a wheel needs setuptools >= 70.1 or the 'wheel' package (pip install -e '.[test]')")
    src, target, elsewhere = tmp_path / "src", tmp_path / "site", tmp_path / "elsewhere"
    before = sorted(p.name for p in ROOT.iterdir())  # an editable install's egg-info may be there already
    src.mkdir()
    elsewhere.mkdir()
    for name in SOURCES:  # a copy, so the build leaves nothing in the checkout
        path = ROOT / name
        if path.is_dir():
            shutil.copytree(path, src / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        else:
            shutil.copy2(path, src / name)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env.update(MPLBACKEND="Agg", PIP_DISABLE_PIP_VERSION_CHECK="1")
    built = _run([sys.executable, "-m", "pip", "install", "--no-deps", "--no-build-isolation", "--no-index", "--quiet",
                  "--target", str(target), str(src)], elsewhere, env)
    assert built.returncode == 0, built.stdout + built.stderr
    assert (target / "workbench_problems" / "vdp_noise" / "controllers.py").is_file()
    assert not (target / "problems").exists()  # installed under its package name only

    env["PYTHONPATH"] = str(target)
    where = _run([sys.executable, "-c", "import workbench, workbench_problems; "
                                        "print(workbench.__file__); print(workbench_problems.__file__)"], elsewhere, env)
    assert where.returncode == 0, where.stderr
    for line in where.stdout.split():
        assert Path(line).resolve().is_relative_to(target.resolve()), (line, target)

    script = target / "bin" / "workbench"  # the console script the install wrote
    listing = _run([sys.executable, str(script), "list"], elsewhere, env)
    assert listing.returncode == 0, listing.stderr
    for name in ("furuta", "cartpole", "scara-heavy-rhc", "vdp-filters-vs-ukf", "robot3-pso-offline"):
        assert name in listing.stdout, name  # problems, examples/, experiments, the vdp_noise package's studies

    out = elsewhere / "furuta.json"
    compared = _run([sys.executable, str(script), "compare", "furuta", "--steps", "2", "--no-jit", "--no-report",
                     "--quiet", "--json", str(out)], elsewhere, env, timeout=300)
    assert compared.returncode == 0, compared.stdout + compared.stderr
    summary = json.loads(out.read_text())
    assert (summary["problem"], summary["scenario"], summary["steps"]) == ("furuta", "tradeoff", 2)
    converged = [r for r in summary["results"] if r["success_rate"] == 1.0]
    assert len(converged) >= 5, [(r["formulation"], r["solver"], r["success_rate"]) for r in summary["results"]]
    assert sorted(p.name for p in ROOT.iterdir()) == before  # the checkout untouched (built from the copy)
