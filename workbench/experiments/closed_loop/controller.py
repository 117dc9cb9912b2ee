"""The receding-horizon controller a closed-loop run *declares* (:class:`RHCLoop`) and the one
place that builds it: :func:`build_rhc_controller` turns the declaration and the experiment's
:class:`~workbench.experiments.closed_loop.runner.RHCOptions` into the
:class:`~workbench.loop.rhc.RHCTracking` controller of Fig. 3.15 (RHC → optional smoother →
adaptive tracker), with the solver options resolved the same way for every experiment:

1. the user's ``solver_options`` (they win over everything below);
2. ``max_iter``: the option if given, else the solver class's per-cycle budget
   (:attr:`Solver.cycle_max_iter <workbench.core.solvers.base.Solver.cycle_max_iter>`), else the
   solver's own default;
3. the declaration's ``solver_defaults``, each only where the solver takes that option (e.g.
   SCARA's α_min as ``step_stop``, an option of gradient-newton only);
4. ``jit`` where the solver has that option: True / False as declared, ``"auto"`` compiled when
   the horizon is at most :attr:`Solver.jit_max_horizon
   <workbench.core.solvers.base.Solver.jit_max_horizon>` (no limit: compiled), None the
   solver's own default.

No solver is named here: what differs between solvers is read from their classes.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from workbench.core.problem import HorizonProblem
from workbench.core.solvers import SOLVERS

__all__ = ["RHCLoop", "JIT_CHOICES", "rhc_solver_options", "build_rhc_controller"]

#: what :attr:`RHCLoop.jit` takes besides None
JIT_CHOICES = (True, False, "auto")


@dataclass
class RHCLoop:
    """The controller of a closed-loop run whose trajectory comes from a receding-horizon
    optimisation, declared by a problem's ``make_run`` (the runner builds it).

    problem: the horizon problem solved every cycle (on its model variant, e.g. heavy);
    tracker: the adaptive tracker driving the plant along q^O (None only with the options'
    ``apply="optimized-force"``); smoother: e.g. ``ThirdOrderLowPass`` giving (q^Os, q̇^Os, q̈^Os)
    (None: track q^O directly); x0: the optimised model's initial state; nominal: q^N(t) for the
    logs (None: the problem's reference); solver: None for the options' solver; solver_defaults:
    solver options applied where the solver takes them (the user's win); jit: see the module
    docstring.
    """

    problem: HorizonProblem
    tracker: Any
    x0: Sequence[float]
    smoother: Any = None
    nominal: Callable[[float], Sequence[float]] | None = None
    solver: str | None = None
    solver_defaults: Mapping[str, Any] = field(default_factory=dict)
    jit: bool | str | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.problem, HorizonProblem):
            raise ValueError(f"problem: expected a HorizonProblem, got {type(self.problem).__name__}")
        if self.jit is not None and not any(self.jit is c or (isinstance(c, str) and self.jit == c)
                                            for c in JIT_CHOICES):
            raise ValueError(f"jit: expected True, False, 'auto' or None, got {self.jit!r}")
        if self.solver is not None and self.solver not in SOLVERS:
            raise ValueError(f"solver: unknown solver {self.solver!r}; known: {', '.join(SOLVERS.names())}")
        self.x0 = np.asarray(self.x0, dtype=float)


def rhc_solver_options(loop: RHCLoop, solver: str, solver_options: Mapping[str, Any],
                       max_iter: int | None) -> dict:
    """The options ``solver`` runs with in ``loop`` (the rules of the module docstring)."""
    cls = SOLVERS.get(solver)
    takes = cls.options
    out = dict(solver_options)
    if "max_iter" in takes:
        if max_iter is not None:
            out.setdefault("max_iter", int(max_iter))
        elif cls.cycle_max_iter is not None:
            out.setdefault("max_iter", int(cls.cycle_max_iter))
    for key, value in loop.solver_defaults.items():
        if key in takes:
            out.setdefault(key, value)
    if "jit" in takes and loop.jit is not None:
        if loop.jit == "auto":
            jit = cls.jit_max_horizon is None or loop.problem.horizon <= cls.jit_max_horizon
        else:
            jit = bool(loop.jit)
        out.setdefault("jit", jit)
    return out


def build_rhc_controller(loop: RHCLoop, options: Any):
    """The :class:`~workbench.loop.rhc.RHCTracking` of ``loop`` under ``options`` (an
    :class:`~workbench.experiments.closed_loop.runner.RHCOptions`: formulation, solver, mode,
    apply, max_iter, solver_options)."""
    from workbench.loop.rhc import RecedingHorizon, RHCTracking

    solver = loop.solver or options.solver
    if solver is None:
        raise ValueError("solver: neither the options nor the run name a solver")
    solver_options = rhc_solver_options(loop, solver, options.solver_options, options.max_iter)
    rhc = RecedingHorizon(loop.problem, options.formulation, solver, solver_options, mode=options.mode)
    return RHCTracking(rhc, loop.tracker, loop.smoother, x0=loop.x0, nominal=loop.nominal, apply=options.apply)
