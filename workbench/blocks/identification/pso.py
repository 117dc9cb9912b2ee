"""The thesis' particle swarm optimisation, eq. (5.2) (§5.1.2; the same form in §5.2.2).

    v_i(t+1) = c1 v_i(t) + c2 rand() (BL_i − P_i(t)) + c3 rand() (BG − P_i(t))
               + c4 (rand() − 0.5) v_i(t)                                     (5.2)
    P_i(t+1) = P_i(t) + v_i(t+1)

with BL_i the best point particle i has found ("best local"), BG the swarm's best ("best
global"), rand() uniform on [0, 1]. Thesis values: c1 = 1 (no velocity damping), c2 = 0.2,
c3 = 2.1, c4 = 2 when the random term is used and 0 otherwise. The swarm is a matrix with one
particle per row, as in the thesis.

Readings where the thesis is silent (all selectable):

* ``rand``: ``"per-particle"`` (default, literal: "c3 rand() [k_bg − k, …]" — one scalar per
  particle and term, multiplying the whole vector) or ``"per-component"`` (the usual PSO,
  one number per coordinate).
* ``boundary``: the position update leaves the box [lower, upper]; ``"clip"`` (default) puts
  the particle on the bound and zeroes that velocity component, ``"reflect"`` mirrors it
  back and reverses the component.
* ``init``: ``"uniform"`` in the box, or ``"vertices"`` — Fig. 5.23: around an estimate δp a
  random box δp_l < δp < δp_u is drawn (relative half-widths uniform in (0, ``spread``)) and
  the 2ⁿ particles sit on its vertices (extra particles uniform in the bounds; with fewer
  than 2ⁿ particles a random subset of vertices).
* Initial velocities are zero (so c4 only acts once the swarm moves).
* A particle whose cost is not finite (e.g. a singular mass matrix) never becomes a best;
  such evaluations are counted in ``PSOResult.non_finite``.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

__all__ = ["ParticleSwarm", "PSOResult", "pso", "THESIS_COEFFICIENTS"]

THESIS_COEFFICIENTS = {"c1": 1.0, "c2": 0.2, "c3": 2.1, "c4": 0.0}

SwarmCost = Callable[[np.ndarray], np.ndarray]  # (P × n) -> (P,)


@dataclass
class PSOResult:
    """Outcome of a PSO run: the best point, its cost, and the history per iteration."""

    x: np.ndarray
    cost: float
    iterations: int
    n_evaluations: int
    history_cost: np.ndarray  # best global cost after each iteration (index 0: initial swarm)
    history_x: np.ndarray     # best global point after each iteration
    wall_time: float
    non_finite: int = 0
    method: str = "pso-5.2"
    extra: dict = field(default_factory=dict)


class ParticleSwarm:
    """The swarm state of (5.2); :meth:`step` does one iteration, :meth:`rescore` re-evaluates
    the stored bests on a changed cost (the online mode's moving window)."""

    def __init__(self, lower: Sequence[float], upper: Sequence[float], n_particles: int = 32, *,
                 c1: float = 1.0, c2: float = 0.2, c3: float = 2.1, c4: float = 0.0, seed: int | None = 0,
                 init: str = "uniform", estimate: Sequence[float] | None = None, spread: float = 0.5,
                 rand: str = "per-particle", boundary: str = "clip") -> None:
        lo, hi = np.asarray(lower, dtype=float).reshape(-1), np.asarray(upper, dtype=float).reshape(-1)
        if lo.shape != hi.shape or lo.size == 0:
            raise ValueError(f"bounds: lower and upper must be non-empty and of equal length, got {lo.size} and {hi.size}")
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(lo < hi)):
            raise ValueError(f"bounds: need finite lower < upper, got lower={lo}, upper={hi}")
        if int(n_particles) < 2:
            raise ValueError(f"n_particles: need at least 2, got {n_particles}")
        for name, c in (("c1", c1), ("c2", c2), ("c3", c3), ("c4", c4)):
            if not np.isfinite(c):
                raise ValueError(f"{name}: must be finite, got {c}")
        if rand not in ("per-particle", "per-component"):
            raise ValueError(f"rand: expected 'per-particle' or 'per-component', got {rand!r}")
        if boundary not in ("clip", "reflect"):
            raise ValueError(f"boundary: expected 'clip' or 'reflect', got {boundary!r}")
        if init not in ("uniform", "vertices"):
            raise ValueError(f"init: expected 'uniform' or 'vertices', got {init!r}")
        self.lower, self.upper = lo, hi
        self.n, self.n_particles = lo.size, int(n_particles)
        self.c1, self.c2, self.c3, self.c4 = float(c1), float(c2), float(c3), float(c4)
        self.rand, self.boundary = rand, boundary
        self.rng = np.random.default_rng(seed)
        self.positions = self._initial_positions(init, estimate, spread)
        self.velocities = np.zeros_like(self.positions)
        self.best_local = self.positions.copy()
        self.best_local_cost = np.full(self.n_particles, np.inf)
        self.best_global = self.positions[0].copy()
        self.best_global_cost = np.inf
        self.n_evaluations = 0
        self.non_finite = 0
        self.iterations = 0

    # ------------------------------------------------------------------ initialisation
    def _initial_positions(self, init: str, estimate, spread: float) -> np.ndarray:
        P, n = self.n_particles, self.n
        pos = self.lower + self.rng.random((P, n)) * (self.upper - self.lower)
        if init == "vertices":
            if estimate is None:
                raise ValueError("estimate: init='vertices' needs the estimate δp around which the box is drawn")
            est = np.asarray(estimate, dtype=float).reshape(-1)
            if est.size != n:
                raise ValueError(f"estimate: expected {n} values, got {est.size}")
            if not 0 < spread:
                raise ValueError(f"spread: expected a positive relative half-width, got {spread}")
            low = est * (1 - spread * self.rng.random(n))   # δp_l < δp (random, Fig. 5.23)
            up = est * (1 + spread * self.rng.random(n))    # δp_u > δp
            n_vert = 2 ** n
            chosen = np.arange(min(P, n_vert)) if P >= n_vert else self.rng.choice(n_vert, P, replace=False)
            for row, j in enumerate(chosen):
                bits = (int(j) >> np.arange(n)) & 1
                pos[row] = np.where(bits == 1, up, low)
        return np.clip(pos, self.lower, self.upper)

    # ------------------------------------------------------------------ evaluation
    def _evaluate(self, cost: SwarmCost, points: np.ndarray) -> np.ndarray:
        c = np.asarray(cost(points), dtype=float).reshape(-1)
        if c.size != points.shape[0]:
            raise ValueError(f"cost: expected {points.shape[0]} costs from the swarm cost, got {c.size}")
        self.n_evaluations += points.shape[0]
        bad = ~np.isfinite(c)
        self.non_finite += int(bad.sum())
        c[bad] = np.inf
        return c

    def _update_bests(self, c: np.ndarray) -> None:
        better = c < self.best_local_cost
        self.best_local[better] = self.positions[better]
        self.best_local_cost[better] = c[better]
        j = int(np.argmin(self.best_local_cost))
        if self.best_local_cost[j] <= self.best_global_cost or not np.isfinite(self.best_global_cost):
            self.best_global = self.best_local[j].copy()
            self.best_global_cost = float(self.best_local_cost[j])

    def initialize(self, cost: SwarmCost) -> None:
        """Evaluate the initial swarm (iteration 0)."""
        self._update_bests(self._evaluate(cost, self.positions))

    def rescore(self, cost: SwarmCost) -> None:
        """Re-evaluate BL_i and BG on a new cost (the window moved); BG is the best of the BL_i."""
        self.best_local_cost = self._evaluate(cost, self.best_local)
        j = int(np.argmin(self.best_local_cost))
        self.best_global = self.best_local[j].copy()
        self.best_global_cost = float(self.best_local_cost[j])

    # ------------------------------------------------------------------ one iteration of (5.2)
    def _rand(self) -> np.ndarray:
        shape = (self.n_particles, 1) if self.rand == "per-particle" else (self.n_particles, self.n)
        return self.rng.random(shape)

    def step(self, cost: SwarmCost) -> None:
        """v ← c1 v + c2 r (BL − P) + c3 r′ (BG − P) + c4 (r″ − 0.5) v;  P ← P + v  (5.2)."""
        if not np.isfinite(self.best_global_cost) and self.iterations == 0 and self.n_evaluations == 0:
            self.initialize(cost)
        P, v = self.positions, self.velocities
        r2, r3, r4 = self._rand(), self._rand(), self._rand()
        v = (self.c1 * v + self.c2 * r2 * (self.best_local - P) + self.c3 * r3 * (self.best_global - P)
             + self.c4 * (r4 - 0.5) * v)
        P = P + v
        if self.boundary == "clip":
            out = (P < self.lower) | (P > self.upper)
            P = np.clip(P, self.lower, self.upper)
            v = np.where(out, 0.0, v)
        else:
            span = self.upper - self.lower
            for _ in range(3):  # a few mirror passes cover any overshoot smaller than 3 box widths
                below, above = P < self.lower, P > self.upper
                P = np.where(below, 2 * self.lower - P, np.where(above, 2 * self.upper - P, P))
                v = np.where(below | above, -v, v)
            P = np.clip(P, self.lower, self.lower + span)
        self.positions, self.velocities = P, v
        self._update_bests(self._evaluate(cost, P))
        self.iterations += 1


def pso(cost: SwarmCost, lower: Sequence[float], upper: Sequence[float], *, n_particles: int = 32,
        iterations: int = 300, c1: float = 1.0, c2: float = 0.2, c3: float = 2.1, c4: float = 0.0,
        seed: int | None = 0, init: str = "uniform", estimate: Sequence[float] | None = None,
        spread: float = 0.5, rand: str = "per-particle", boundary: str = "clip",
        cost_tol: float = 0.0, progress: bool = False) -> PSOResult:
    """Minimise a swarm cost (P × n -> P) by (5.2) for ``iterations`` iterations (stops early
    when the best cost ≤ ``cost_tol``). Same seed, same result."""
    if int(iterations) < 0:
        raise ValueError(f"iterations: expected a non-negative number, got {iterations}")
    t0 = time.perf_counter()
    swarm = ParticleSwarm(lower, upper, n_particles, c1=c1, c2=c2, c3=c3, c4=c4, seed=seed, init=init,
                          estimate=estimate, spread=spread, rand=rand, boundary=boundary)
    swarm.initialize(cost)
    hist_c, hist_x = [swarm.best_global_cost], [swarm.best_global.copy()]
    rng = range(int(iterations))
    if progress:
        from tqdm import tqdm
        rng = tqdm(rng, desc="PSO (5.2)", leave=False)
    for _ in rng:
        if swarm.best_global_cost <= cost_tol:
            break
        swarm.step(cost)
        hist_c.append(swarm.best_global_cost)
        hist_x.append(swarm.best_global.copy())
    return PSOResult(x=swarm.best_global.copy(), cost=swarm.best_global_cost, iterations=swarm.iterations,
                     n_evaluations=swarm.n_evaluations, history_cost=np.array(hist_c), history_x=np.array(hist_x),
                     wall_time=time.perf_counter() - t0, non_finite=swarm.non_finite,
                     extra={"c1": c1, "c2": c2, "c3": c3, "c4": c4, "n_particles": n_particles, "seed": seed,
                            "init": init, "rand": rand, "boundary": boundary})
