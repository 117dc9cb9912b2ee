"""Solvers: NLP → SolveResult. A new solver is one module of this package that registers
itself with ``@SOLVERS.register(name)`` and decides in ``applies_to`` by the properties of the
:class:`~workbench.core.formulations.base.NLP`; :data:`SOLVERS` finds it (its home is this
package)."""
from workbench.core.solvers.base import SOLVERS, Solver, SolveResult, finish, prepared, solve

# Discovered at the package's import rather than at the first lookup so that the order of the
# names (the order of a comparison's rows) never depends on which module was imported first.
SOLVERS.discover()

__all__ = ["SOLVERS", "Solver", "SolveResult", "finish", "prepared", "solve"]
