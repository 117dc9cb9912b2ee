"""Formulations: problem → symbolic NLP. Importing this package registers the built-ins."""
from .base import FORMULATIONS, NLP, Formulation, build_nlp
from . import constrained, single_constraint, embedded  # noqa: F401  (register plug-ins)

__all__ = ["FORMULATIONS", "NLP", "Formulation", "build_nlp"]
