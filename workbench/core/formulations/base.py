"""The symbolic NLP every formulation produces, and the formulation registry."""
from __future__ import annotations

import threading
from dataclasses import dataclass, field
from typing import Any, Callable

import casadi as ca
import numpy as np

from workbench.core.problem import HorizonProblem, StaticProblem
from workbench.core.registry import Registry

__all__ = ["NLP", "StageLayout", "Formulation", "FORMULATIONS", "build_nlp"]


@dataclass(frozen=True)
class StageLayout:
    """Where stage k of an optimal-control NLP sits in w and g, k = 0..N (N = M controls).

    ``x[k]``: the w indices of the state x_k (x_0 = x(1) is a parameter, so ``x[0]`` is empty);
    ``u[k]``: the w indices of the control u_k (``u[N]`` empty); ``dynamics[k]``: the g rows of
    the defect closing stage k → k+1 (k < N); ``path[k]``: g rows of constraints on stage k alone
    (x_k, u_k), empty today. Structure-exploiting solvers (fatrop, HPIPM) permute w and g into
    stage order [x_0 u_0 x_1 u_1 … x_N] / [dyn_0 path_0 dyn_1 …] with it; the formulation keeps
    its own layout."""

    x: tuple[tuple[int, ...], ...]
    u: tuple[tuple[int, ...], ...]
    dynamics: tuple[tuple[int, ...], ...]
    path: tuple[tuple[int, ...], ...]

    @property
    def N(self) -> int:
        return len(self.x) - 1

    def variable_order(self) -> np.ndarray:
        """w indices in stage order: z = w[order]."""
        return np.array([i for k in range(self.N + 1) for i in (*self.x[k], *self.u[k])], dtype=int)

    def constraint_order(self) -> np.ndarray:
        """g rows in stage order: dyn_0, path_0, dyn_1, path_1, …, path_N."""
        rows = [i for k in range(self.N) for i in (*self.dynamics[k], *self.path[k])]
        return np.array(rows + list(self.path[self.N]), dtype=int)


@dataclass
class NLP:
    """min_w f(w; p) s.t. g(w; p) = 0, h(w; p) ≤ 0, lbw ≤ w ≤ ubw — the common currency of solvers.

    ``h`` holds the inequality constraints (path, rate and terminal constraints, the state
    bounds of the last position; for the embedded formulation also the state bounds of the
    roll-out), empty for a problem without them. ``feasibility_tol`` is the problem's: the largest
    violation a solver may report as success. The reported violation
    (``SolveResult.max_violation``) covers the defects, h⁺ and the bounds
    (:func:`violation_expression`), always in the user's units: where a formulation works in
    scaled variables (``state_scale``/``control_scale``), ``w_scale`` is the nominal magnitude of
    each entry of w (a bound excess counts as w_scale·excess) and ``h_scale`` that of each row of
    h (h⁺ counts as h_scale·h⁺); both default to ones.

    ``defects(w, p)`` gives the *true* constraint residuals of the underlying problem (the
    Euler defects of eq. 3.26, or the g_k of a static problem) whatever the formulation folds
    them into, so every method's violation is measured the same way.
    ``decode(w, p)`` maps a solution back to trajectories (q: nq×HL, qd, u: nu×M) or to x.
    ``guess_from_controls(U, p)`` builds the decision vector from a control sequence (states by
    roll-out), which is how every method is warm started alike.
    ``stages``: a :class:`StageLayout` where the NLP has the stage structure of multiple
    shooting (None otherwise).

    **What the NLP has** — the properties a solver's ``applies_to`` reads (never the
    formulation's name). The formulation sets the first three; a field left at its default
    claims nothing:

    * ``dynamics_defects``: the rows of g are the dynamics defects of a horizon problem one by
      one, x(k+1) − x(k) − Δt·f(x(k), u(k)) = 0 (eq. 3.26: multiple shooting, the states are
      decision variables);
    * ``folded_constraint``: g is one aggregated row G = Σ|d_i|^β + Σ max(0, c_j)^β = 0 of the
      true defects d and of the inequality rows c folded with them (§2.1; ``folded_inequalities``
      gives c, in the user's units, so the violation counts them); ∇G vanishes on G = 0, so
      methods that linearise g (interior point, SQP) have no constraint qualification;
    * ``controls_only``: w is the controls alone, the states rolled out inside f and h
      (eq. 3.27); no equality rows;
    * ``stages`` (above): the stage layout structure-exploiting solvers permute into;
    * derived from the symbols: ``n_g`` (equality rows), ``n_h`` / ``has_inequalities``
      (inequality rows: path constraints, rolled-out state bounds), ``has_bounds`` (a finite
      bound on w), ``is_horizon`` (a horizon problem, not a static one).

    Inconsistent claims (a folded constraint that is not one row, controls-only with equality
    rows, a stage layout without dynamics defects, …) raise ValueError when the NLP is made.
    """

    formulation: str
    problem: HorizonProblem | StaticProblem
    w: ca.SX
    p: ca.SX
    f: ca.SX
    g: ca.SX
    lbw: np.ndarray
    ubw: np.ndarray
    defects: ca.Function
    decode: ca.Function
    guess_from_controls: Callable[[np.ndarray, np.ndarray], np.ndarray]
    default_guess: Callable[[np.ndarray], np.ndarray]
    options: dict[str, Any] = field(default_factory=dict)
    cache: dict[str, Any] = field(default_factory=dict, repr=False)
    h: ca.SX = field(default_factory=lambda: ca.SX(0, 1))
    feasibility_tol: float = 1e-6
    stages: StageLayout | None = None
    dynamics_defects: bool = False
    folded_constraint: bool = False
    controls_only: bool = False
    w_scale: np.ndarray | None = None
    h_scale: np.ndarray | None = None
    folded_inequalities: ca.Function | None = None

    def __post_init__(self) -> None:
        self.w_scale = np.ones(self.n_w) if self.w_scale is None else np.asarray(self.w_scale, float).reshape(-1)
        self.h_scale = np.ones(self.n_h) if self.h_scale is None else np.asarray(self.h_scale, float).reshape(-1)
        if self.w_scale.shape != (self.n_w,) or self.h_scale.shape != (self.n_h,):
            raise ValueError(f"NLP of formulation {self.formulation!r}: w_scale needs {self.n_w} entries and "
                             f"h_scale {self.n_h}, got {self.w_scale.size} and {self.h_scale.size}")
        claims = [k for k in ("dynamics_defects", "folded_constraint", "controls_only") if getattr(self, k)]
        wrong = []
        if len(claims) > 1:
            wrong.append(f"{' and '.join(claims)} exclude each other")
        if self.folded_constraint and self.n_g != 1:
            wrong.append(f"folded_constraint needs exactly one equality row, g has {self.n_g}")
        if self.folded_inequalities is not None and not self.folded_constraint:
            wrong.append("folded_inequalities describe rows folded into G (set folded_constraint)")
        if self.controls_only and (self.n_g or not self.is_horizon):
            wrong.append("controls_only needs a horizon problem and no equality rows")
        if self.dynamics_defects and (not self.n_g or not self.is_horizon):
            wrong.append("dynamics_defects needs a horizon problem with equality rows")
        if self.stages is not None and not self.dynamics_defects:
            wrong.append("a stage layout describes dynamics defects (set dynamics_defects)")
        if wrong:
            raise ValueError(f"NLP of formulation {self.formulation!r}: {'; '.join(wrong)}")

    @property
    def n_w(self) -> int:
        return int(self.w.numel())

    @property
    def n_g(self) -> int:
        return int(self.g.numel())

    @property
    def n_h(self) -> int:
        return int(self.h.numel())

    @property
    def has_inequalities(self) -> bool:
        return self.n_h > 0

    @property
    def is_horizon(self) -> bool:
        return isinstance(self.problem, HorizonProblem)

    @property
    def has_bounds(self) -> bool:
        return bool(np.any(np.isfinite(self.lbw)) or np.any(np.isfinite(self.ubw)))

    def label(self) -> str:
        opts = ",".join(f"{k}={v}" for k, v in self.options.items())
        return f"{self.formulation}({opts})" if opts else self.formulation

    def function(self, key: str, build: Callable[[], Any]) -> Any:
        """Build-once cache for solver-side CasADi Functions (never rebuilt per call). Safe across
        threads: a second caller of the same key waits for the first build (the comparison builds
        its methods in parallel, and methods on one NLP share Functions)."""
        if key in self.cache:
            return self.cache[key]
        with _LOCKS_GUARD:
            lock = self.cache.setdefault(("__lock__", key), threading.Lock())
        with lock:
            if key not in self.cache:
                self.cache[key] = build()
        return self.cache[key]


class Formulation:
    """A plug-in turning a problem into an :class:`NLP`. Subclasses set ``name`` by
    registering, implement :meth:`build`, and may refuse a problem in :meth:`applies_to`."""

    name: str = ""
    options: dict[str, Any] = {}

    @classmethod
    def applies_to(cls, problem) -> tuple[bool, str]:
        return True, ""

    @classmethod
    def build(cls, problem, **options) -> NLP:  # pragma: no cover - interface
        raise NotImplementedError

    @classmethod
    def check_options(cls, options: dict) -> dict:
        unknown = set(options) - set(cls.options)
        if unknown:
            raise ValueError(f"formulation {cls.name!r}: unknown option(s) {sorted(unknown)}; known: {sorted(cls.options)}")
        return {**cls.options, **options}


_LOCKS_GUARD = threading.Lock()

FORMULATIONS: Registry[type[Formulation]] = Registry("formulation", home="workbench.core.formulations")


def build_nlp(problem, formulation: str, **options) -> NLP:
    """Build the NLP of ``problem`` under a registered formulation (ValueError if unknown or
    not applicable)."""
    from workbench.core.problem import HorizonProblem, StaticProblem

    if not isinstance(problem, (StaticProblem, HorizonProblem)):
        hint = (" (a problem's name: wb.compare(name), or load_problem(name).scenario().build() for its problem)"
                if isinstance(problem, str) else "")
        raise ValueError(f"problem: expected a StaticProblem or a HorizonProblem, got {type(problem).__name__}{hint}")
    if not isinstance(formulation, str):
        raise ValueError(f"formulation: expected a name such as 'constrained', got {formulation!r}")
    cls = FORMULATIONS.get(formulation)
    ok, why = cls.applies_to(problem)
    if not ok:
        raise ValueError(f"formulation {formulation!r} does not apply to {getattr(problem, 'name', problem)!r}: {why}")
    return cls.build(problem, **cls.check_options(options))


def violation_expression(nlp: NLP, w=None, p=None):
    """max( max|defects|, max(s_h·h, 0), max(c_folded, 0), max(s_w·(lbw − w), 0),
    max(s_w·(w − ubw), 0) ) at symbolic (w, p) (default the NLP's own symbols), in the user's
    units (s_w = ``w_scale``, s_h = ``h_scale``); bound terms only for finite bounds. Without h
    and bounds this is exactly max|defects| (0 when there are none)."""
    w = nlp.w if w is None else w
    p = nlp.p if p is None else p
    d = nlp.defects(w, p)
    parts = [ca.mmax(ca.fabs(d))] if d.numel() else []
    if nlp.n_h:
        hf = ca.Function("ineq", [nlp.w, nlp.p], [nlp.h * ca.DM(nlp.h_scale)])
        parts.append(ca.fmax(ca.mmax(hf(w, p)), 0))
    if nlp.folded_inequalities is not None and nlp.folded_inequalities.numel_out(0):
        parts.append(ca.fmax(ca.mmax(nlp.folded_inequalities(w, p)), 0))
    lo = np.flatnonzero(np.isfinite(nlp.lbw))
    hi = np.flatnonzero(np.isfinite(nlp.ubw))
    if lo.size:
        parts.append(ca.fmax(ca.mmax(ca.DM(nlp.w_scale[lo]) * (ca.DM(nlp.lbw[lo]) - w[lo.tolist()])), 0))
    if hi.size:
        parts.append(ca.fmax(ca.mmax(ca.DM(nlp.w_scale[hi]) * (w[hi.tolist()] - ca.DM(nlp.ubw[hi]))), 0))
    if not parts:
        return type(w)(0) if isinstance(w, (ca.SX, ca.MX)) else 0.0
    out = parts[0]
    for q in parts[1:]:
        out = ca.fmax(out, q)
    return out


# ---------------------------------------------------------------------- shared helpers
def horizon_controls(problem: HorizonProblem) -> tuple[ca.SX, ca.SX, list]:
    """(Ũ, U, [u(1)..u(M)]): the scaled decision controls Ũ = U / control_scale (nu × M), the
    controls in the user's units and their columns."""
    Us = ca.SX.sym("U", problem.model.nu, problem.n_controls)
    U = ca.diag(ca.DM(problem.control_scales)) @ Us if problem.is_scaled else Us
    return Us, U, [U[:, i] for i in range(problem.n_controls)]


def control_bounds(problem: HorizonProblem) -> tuple[np.ndarray, np.ndarray]:
    """The scaled control box on vec Ũ."""
    M = problem.n_controls
    return np.tile(problem.lbu / problem.control_scales, M), np.tile(problem.ubu / problem.control_scales, M)


def rollout_function(problem: HorizonProblem) -> ca.Function:
    """(U, p) -> X = [x(1)..x(M+1)] by Euler (user's units), used to build feasible guesses."""
    U = ca.SX.sym("U", problem.model.nu, problem.n_controls)
    p = ca.SX.sym("p", problem.n_parameters)
    x1, _, pm = problem.unpack_symbols(p)
    xs = problem.rollout(x1, [U[:, i] for i in range(problem.n_controls)], pm)
    return ca.Function("rollout", [U, p], [ca.horzcat(*xs)])


def trajectory_outputs(problem: HorizonProblem, xs: list, U: ca.SX) -> list:
    """[q (nq×HL), qd (nq×(HL−1) or empty), u (nu×M)] from the states x(1..M+1), user's units."""
    nq = problem.model.nq
    qs = problem.positions(xs)
    Q = ca.horzcat(*qs)
    QD = ca.horzcat(*[x[nq:] for x in xs]) if problem.order == 2 else ca.SX(0, 0)
    return [Q, QD, U]
