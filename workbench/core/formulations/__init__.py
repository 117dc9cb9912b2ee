"""Formulations: problem → symbolic NLP. Every module of this package is imported, so a new
formulation is one file that registers itself with ``@FORMULATIONS.register(name)``."""
import importlib as _importlib
import pkgutil as _pkgutil

from workbench.core.formulations.base import FORMULATIONS, NLP, Formulation, build_nlp

for _m in sorted(_pkgutil.iter_modules(__path__), key=lambda m: m.name):
    if _m.name != "base":
        _importlib.import_module(f"{__name__}.{_m.name}")

__all__ = ["FORMULATIONS", "NLP", "Formulation", "build_nlp"]
