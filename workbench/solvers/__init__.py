"""Solvers: NLP → SolveResult. Importing this package registers the built-ins."""
from .base import SOLVERS, Solver, SolveResult, finish, prepared, solve
from . import ipopt, sqp_osqp, gradient_newton, reduced_gradient  # noqa: F401  (register plug-ins)

__all__ = ["SOLVERS", "Solver", "SolveResult", "finish", "prepared", "solve"]
