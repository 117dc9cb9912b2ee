"""Solvers: NLP → SolveResult. Every module of this package is imported, so a new solver is
one file that registers itself with ``@SOLVERS.register(name)``."""
import importlib as _importlib
import pkgutil as _pkgutil

from workbench.core.solvers.base import SOLVERS, Solver, SolveResult, finish, prepared, solve

for _m in sorted(_pkgutil.iter_modules(__path__), key=lambda m: m.name):
    if _m.name != "base":
        _importlib.import_module(f"{__name__}.{_m.name}")

__all__ = ["SOLVERS", "Solver", "SolveResult", "finish", "prepared", "solve"]
