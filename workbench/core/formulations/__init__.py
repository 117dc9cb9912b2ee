"""Formulations: problem → symbolic NLP. A new formulation is one module of this package that
registers itself with ``@FORMULATIONS.register(name)`` and sets the properties of the
:class:`NLP` it builds (solvers decide by them); :data:`FORMULATIONS` finds it (its home is
this package)."""
from workbench.core.formulations.base import FORMULATIONS, NLP, Formulation, build_nlp

# Discovered at the package's import rather than at the first lookup so that the order of the
# names (the order of a comparison's rows) never depends on which module was imported first.
FORMULATIONS.discover()

__all__ = ["FORMULATIONS", "NLP", "Formulation", "build_nlp"]
