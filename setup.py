"""The packages: the library ``workbench/`` and the built-in problems, the top-level folder
``problems/`` (data and wiring beside the library), installed as the package ``workbench_problems``.
Everything else is in pyproject.toml."""
from setuptools import find_packages, setup

PROBLEMS = ["workbench_problems" + name[len("problems"):] for name in find_packages(include=["problems", "problems.*"])]

setup(packages=find_packages(include=["workbench", "workbench.*"]) + PROBLEMS,
      package_dir={"workbench_problems": "problems"})
