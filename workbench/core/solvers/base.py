"""One result type for every solver, and the solver registry."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from workbench.core.boundary import interrupt
from workbench.core.fastcall import BufferedFunction
from workbench.core.formulations.base import NLP, violation_expression
from workbench.core.boundary.validation import finite_vector
from workbench.core.registry import Registry

__all__ = ["SolveResult", "Solver", "SOLVERS", "solve", "finish"]


@dataclass
class SolveResult:
    """What every solver returns (in the spirit of ``scipy.optimize.OptimizeResult``).

    ``cost`` is the NLP objective at ``w``; ``max_violation`` the largest violation of the
    underlying problem: |true defect| (0 for the embedded formulation, by construction), bound
    excess and path-constraint excess h⁺ alike; ``success`` holds only when the solver's own
    stopping test held AND ``max_violation`` ≤ the problem's feasibility tolerance (else
    status "infeasible"); ``wall_time`` the
    end-to-end time of the ``solve`` call [s] and ``solver_time`` the solver's own time where
    it reports one (IPOPT/SQP ``t_wall_total``), else equal to ``wall_time``.
    """

    success: bool
    status: str
    message: str
    cost: float
    max_violation: float
    iterations: int
    wall_time: float
    w: np.ndarray
    formulation: str
    solver: str
    solver_time: float = float("nan")
    q: np.ndarray | None = None
    qd: np.ndarray | None = None
    u: np.ndarray | None = None
    x: np.ndarray | None = None
    history: dict[str, list] = field(default_factory=dict, repr=False)
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def method(self) -> str:
        return f"{self.formulation}/{self.solver}"

    @property
    def finite(self) -> bool:
        return bool(np.isfinite(self.w).all() and np.isfinite(self.cost))


def _check_option(solver: str, key: str, value: Any, default: Any) -> None:
    """A solver option has the type of its default (a float option takes an int too), is finite,
    and is not negative where the default is not: ValueError naming solver and option otherwise."""
    where = f"solver {solver!r}: option {key}"
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ValueError(f"{where}: expected true or false, got {value!r}")
    elif isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise ValueError(f"{where}: expected an integer, got {value!r}")
        if default >= 0 and value < 0:
            raise ValueError(f"{where}: must be ≥ 0, got {value}")
    elif isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise ValueError(f"{where}: expected a number, got {value!r}")
        if math.isnan(value) or (math.isinf(value) and not math.isinf(default)):
            raise ValueError(f"{where}: expected a finite number, got {value}")
        if default >= 0 and value < 0:
            raise ValueError(f"{where}: must be ≥ 0, got {value}")
    elif isinstance(default, str) and not isinstance(value, str):
        raise ValueError(f"{where}: expected a string, got {value!r}")


class Solver:
    """A plug-in solving an :class:`NLP`. Subclasses register a name, declare ``options``
    (defaults; unknown keys raise) and implement :meth:`run`, returning a SolveResult built
    with :func:`finish`. :meth:`applies_to` may refuse an NLP with a reason."""

    name: str = ""
    options: dict[str, Any] = {}
    #: iterations per cycle of a receding-horizon loop, where every solve starts warm from the
    #: shifted previous solution (None: the solver's own ``max_iter``); read by the closed-loop runner
    cycle_max_iter: int | None = None
    #: the longest horizon HL whose JIT build (``jit`` option) is made by default in a closed loop
    #: (None: any; the build of dense whole-horizon derivatives grows steeply with HL)
    jit_max_horizon: int | None = None
    #: how many times faster a solve runs with ``jit`` than in CasADi's virtual machine — an estimate
    #: the comparison's ``jit="auto"`` weighs against the compile time; nlpsol-based solvers compile
    #: their NLP Functions only (the solver's own work stays), so the default is modest
    jit_speedup: float = 2.0

    def __init__(self, **options: Any) -> None:
        unknown = set(options) - set(self.options)
        if unknown:
            raise ValueError(f"solver {self.name!r}: unknown option(s) {sorted(unknown)}; known: {sorted(self.options)}")
        for key, value in options.items():
            _check_option(self.name, key, value, self.options[key])
        self.opts = {**self.options, **options}

    @classmethod
    def applies_to(cls, nlp: NLP) -> tuple[bool, str]:
        return True, ""

    @classmethod
    def defaults_for(cls, nlp: NLP) -> dict[str, Any]:
        """Option defaults this solver takes on ``nlp`` in place of ``options`` (e.g. the reduced
        gradient's horizon settings); options the caller gives override them. None by default."""
        return {}

    @classmethod
    def make(cls, nlp: NLP, **options: Any) -> "Solver":
        """An instance for ``nlp``: :meth:`defaults_for` below the caller's ``options``."""
        return cls(**{**cls.defaults_for(nlp), **options})

    def prepare(self, nlp: NLP) -> None:
        """Build (and cache on the NLP) whatever CasADi Functions the solver needs. Called
        outside the timed region; the default does nothing."""

    def run(self, nlp: NLP, w0: np.ndarray, p: np.ndarray) -> "SolveResult":  # pragma: no cover
        raise NotImplementedError


SOLVERS: Registry[type[Solver]] = Registry("solver", home="workbench.core.solvers")


def finish(nlp: NLP, solver: str, w: np.ndarray, p: np.ndarray, *, success: bool, status: str,
           message: str, iterations: int, wall_time: float, solver_time: float | None = None,
           cost: float | None = None, history: dict | None = None, **extra: Any) -> SolveResult:
    """Assemble a SolveResult: true violation and trajectories evaluated the same way for all.

    Hot path (called once per RHC solve): one buffered call of the build-once ``_post``
    Function, the finiteness of w tested once."""
    w = np.asarray(w, dtype=float).reshape(-1)
    post = nlp.cache.get("_post")
    if post is None:
        post = nlp.function("_post", lambda: BufferedFunction(_post_function(nlp)))
    args = post.args
    args[0][:] = w
    args[1][:] = np.ravel(p, order="F") if np.ndim(p) > 1 else p
    post._eval()
    outs = post.outputs
    cost = float(outs[0][0]) if cost is None else float(cost)
    viol = float(outs[1][0])
    w_finite = bool(np.isfinite(w).all())
    feasible = viol <= nlp.feasibility_tol
    if success and w_finite and not feasible:
        status, message = "infeasible", (f"{message}; but the violation {viol:.3g} exceeds the feasibility "
                                         f"tolerance {nlp.feasibility_tol:g}")
    res = SolveResult(
        success=bool(success) and math.isfinite(cost) and w_finite and feasible,
        status=status, message=message, cost=cost, max_violation=viol, iterations=int(iterations),
        wall_time=float(wall_time), w=w, formulation=nlp.label(), solver=solver,
        solver_time=float(wall_time if solver_time is None else solver_time),
        history=history or {}, extra=extra,
    )
    if not w_finite and success:
        res.status, res.message = "non_finite", "solver returned non-finite values"
    if nlp.is_horizon:
        res.q, res.qd, res.u = (np.array(o, copy=True) for o in outs[2:])
    else:
        res.x = w.copy()
    return res


def _post_function(nlp: NLP) -> ca.Function:
    """One Function for everything a result needs: (w, p) -> (J, violation[, q, qd, u])."""
    viol = violation_expression(nlp)
    outs = [nlp.f, viol]
    if nlp.is_horizon:
        outs += list(nlp.decode(nlp.w, nlp.p))
    return ca.Function("post", [nlp.w, nlp.p], outs)


def solve(nlp: NLP, solver: str = "ipopt", w0: np.ndarray | None = None, p: np.ndarray | None = None,
          **options: Any) -> SolveResult:
    """Solve an NLP with a registered solver, e.g. ``solve(nlp, "ipopt", p=problem.pack(x0, ref))``.

    ``w0`` defaults to the formulation's default guess; ``p`` is required when the NLP has
    parameters. Bad shapes raise ValueError; a solver that fails returns success=False.
    """
    _check_nlp(nlp)
    if not isinstance(solver, str):
        raise ValueError(f"solver: expected a name such as 'ipopt', got {solver!r}")
    cls = SOLVERS.get(solver)
    ok, why = cls.applies_to(nlp)
    if not ok:
        raise ValueError(f"solver {solver!r} does not apply to formulation {nlp.label()!r}: {why}")
    inst = cls.make(nlp, **options)
    p = finite_vector("p", p if p is not None else _default_p(nlp), int(nlp.p.numel()))
    w0 = finite_vector("w0", nlp.default_guess(p) if w0 is None else w0, nlp.n_w)
    n0 = interrupt.since()
    try:
        inst.prepare(nlp)
        res = inst.run(nlp, w0, p)
    except Exception:
        interrupt.check(n0)  # CasADi's RuntimeError stands for the Ctrl-C it caught
        raise
    interrupt.check(n0)  # a solve that saw Ctrl-C returned a status, not a result
    return res


def _check_nlp(nlp: Any) -> None:
    if not isinstance(nlp, NLP):
        hint = (" — build it first: build_nlp(problem, FORMULATION)"
                if type(nlp).__name__ in ("HorizonProblem", "StaticProblem") else "")
        raise ValueError(f"nlp: expected an NLP (from build_nlp), got {type(nlp).__name__}{hint}")


def _default_p(nlp: NLP) -> np.ndarray:
    prob = nlp.problem
    if hasattr(prob, "parameter_values") and not nlp.is_horizon:
        return prob.parameter_values()
    if nlp.p.numel() == 0:
        return np.zeros(0)
    raise ValueError("p: this NLP has parameters (initial state, reference, model); pass p=problem.pack(...)")


class Timer:
    """perf_counter stopwatch used by every solver the same way."""

    def __enter__(self) -> "Timer":
        self.t0 = time.perf_counter()
        return self

    def __exit__(self, *exc) -> None:
        self.elapsed = time.perf_counter() - self.t0


def prepared(nlp: NLP, solver: str, lazy: bool = False, **options: Any):
    """A ready solver for repeated calls (closed loops, comparisons): ``run(w0, p)``.

    Functions are built once here, outside any timed region; each call is then only the solve.
    ``lazy``: check the options now but build on the first call (a closed loop that may never
    call it — :mod:`workbench.loop.compiled` compiles its own cycle — pays nothing).
    """
    _check_nlp(nlp)
    cls = SOLVERS.get(solver)
    ok, why = cls.applies_to(nlp)
    if not ok:
        raise ValueError(f"solver {solver!r} does not apply to formulation {nlp.label()!r}: {why}")
    return PreparedSolver(nlp, cls.make(nlp, **options), lazy)


class PreparedSolver:
    """``run(w0, p)`` of one solver on one NLP (see :func:`prepared`); :meth:`prepare` builds
    its Functions now if they are not built yet."""

    def __init__(self, nlp: NLP, solver: Solver, lazy: bool = False) -> None:
        self.nlp, self.solver, self.ready = nlp, solver, False
        if not lazy:
            self.prepare()

    def prepare(self) -> None:
        if not self.ready:
            self.solver.prepare(self.nlp)
            self.ready = True

    def __call__(self, w0, p) -> SolveResult:
        n0 = interrupt.since()
        try:
            if not self.ready:
                self.prepare()
            res = self.solver.run(self.nlp, np.asarray(w0, float).reshape(-1), np.asarray(p, float).reshape(-1))
        except Exception:
            interrupt.check(n0)  # CasADi's RuntimeError stands for the Ctrl-C it caught
            raise
        interrupt.check(n0)  # a solve that saw Ctrl-C returned a status (NonIpopt_Exception_Thrown …), not a result
        return res
