"""Online mode (thesis §5.1.2): PSO identification while the RFPT-based adaptive controller runs.

While the FPI controller (kinematic block (3.3) → RFPT deformation (3.14) → CTC with the
approximate model, Fig. 3.1) tracks the nominal trajectory, the swarm of (5.2) minimises the
q̈ mismatch (:mod:`.cost`) over the *last ``window`` visited points* (12 in the thesis), and
every ``period`` digital steps (30) the controller's approximate model is replaced by the
swarm's best estimation ("Following 30 digital steps the initial approximate model was
replaced with the PSO-based best estimation").

Readings where the thesis is silent (selectable):

* ``iterations_per_step`` = 1: one PSO iteration per control cycle (the swarm runs "while the
  controller is in operation"), started once ``window`` points have been visited.
* ``rescore`` = False (default, literal): the thesis stores each best *with its cost*
  ("rows [k_bl, m_bl, b_bl, a_bl, cost_bl]"), so a best keeps the cost it had on the window
  where it was found and new positions (costed on the current window) must beat that.
  ``rescore=True`` re-evaluates BL_i and BG on the current window before every iteration
  (the window moves every cycle); measured: with it the bests drift to the corners of the
  box (a 12-point window determines only ~2 of the 4 combinations).
* ``replace`` = ``"always"``: every ``period`` steps the model is replaced by BG
  unconditionally; ``"if-better"`` only when BG has a lower cost than the controller's
  current model on the current window.
* A visited point is (q_k, q̇_k, Q_k applied, q̈_k^Real) of the plant's step k, taken from the
  simulation's per-step record (``observe``), i.e. exactly what a real controller could log.
"""
from __future__ import annotations

from collections import deque
from typing import Sequence

import numpy as np

from workbench.blocks.control import ComputedTorque, ReferenceTracking
from workbench.blocks.identification.cost import IdentificationCost, IdentificationData
from workbench.blocks.identification.pso import ParticleSwarm

__all__ = ["OnlineIdentification"]


class OnlineIdentification:
    """A controller (``reset()``, ``step(t, measurement)``): FPI tracking + online PSO (§5.1).

    Pass :meth:`observe` as the closed loop's per-step ``callback`` so that every step's visited
    point (q, q̇, Q applied, q̈^Real) enters the window; the loop itself is built by
    :func:`workbench.experiments.identification.runs.run_online`.
    """

    def __init__(self, tracking: ReferenceTracking, cost: IdentificationCost, lower: Sequence[float],
                 upper: Sequence[float], *, window: int = 12, period: int = 30, iterations_per_step: int = 1,
                 n_particles: int = 16, c1: float = 1.0, c2: float = 0.2, c3: float = 2.1, c4: float = 0.0,
                 seed: int | None = 0, init: str = "vertices", spread: float = 0.5, rand: str = "per-particle",
                 boundary: str = "clip", rescore: bool = False, replace: str = "always") -> None:
        if int(window) < 1:
            raise ValueError(f"window: expected a positive number of visited points, got {window}")
        if int(period) < 1:
            raise ValueError(f"period: expected a positive number of steps, got {period}")
        if int(iterations_per_step) < 1:
            raise ValueError(f"iterations_per_step: expected >= 1, got {iterations_per_step}")
        if replace not in ("always", "if-better"):
            raise ValueError(f"replace: expected 'always' or 'if-better', got {replace!r}")
        if cost.model is not tracking.tracker.ctc.model and cost.model.parameter_names != tracking.tracker.ctc.model.parameter_names:
            raise ValueError("cost: the identification cost and the controller must use the same model")
        self.tracking, self.cost = tracking, cost
        self.ctc: ComputedTorque = tracking.tracker.ctc
        self.lower, self.upper = np.asarray(lower, float), np.asarray(upper, float)
        self.window, self.period, self.iterations_per_step = int(window), int(period), int(iterations_per_step)
        self.swarm_options = dict(n_particles=int(n_particles), c1=c1, c2=c2, c3=c3, c4=c4, seed=seed, init=init,
                                  spread=spread, rand=rand, boundary=boundary)
        self.rescore, self.replace = bool(rescore), replace
        self.initial_parameters = self.ctc.parameters.copy()
        self.reset()

    def reset(self) -> None:
        """Fresh swarm (same seed → same run), empty window, the initial approximate model."""
        self.tracking.reset()
        self.ctc.set_parameters(self.initial_parameters)
        self.swarm = ParticleSwarm(self.lower, self.upper, estimate=self.initial_parameters[self.cost.index],
                                   **self.swarm_options)
        self._started = False
        self._points: deque = deque(maxlen=self.window)
        self.k = 0
        self.replacements: list[int] = []

    def observe(self, k: int, row: dict) -> None:
        """Simulation callback: the visited point of step k enters the window."""
        self._points.append((row["q"], row["qd"], row["force_applied"], row["qdd_real"]))

    def _window_data(self) -> IdentificationData:
        q, qd, u, qdd = (np.array(col, dtype=float) for col in zip(*self._points))
        return IdentificationData(q, qd, u, qdd)

    def step(self, t: float, measurement) -> tuple[np.ndarray, dict]:
        replaced = 0.0
        best_cost = np.nan
        if len(self._points) >= self.window:
            data = self._window_data()
            f = self.cost.swarm_callable(data)
            if not self._started:
                self.swarm.initialize(f)
                self._started = True
            elif self.rescore:
                self.swarm.rescore(f)
            for _ in range(self.iterations_per_step):
                self.swarm.step(f)
            best_cost = self.swarm.best_global_cost
            if self.k > 0 and self.k % self.period == 0 and np.isfinite(best_cost):
                candidate = self.cost.full_parameters(self.swarm.best_global)
                accept = True
                if self.replace == "if-better":
                    current = float(f(self.ctc.parameters[self.cost.index][None, :])[0])
                    accept = best_cost < current
                if accept:
                    self.ctc.set_parameters(candidate)
                    self.replacements.append(self.k)
                    replaced = 1.0
        Q, signals = self.tracking.step(t, measurement)
        signals["theta_model"] = self.ctc.parameters[self.cost.index].copy()
        signals["theta_best"] = self.swarm.best_global.copy()
        signals["pso_best_cost"] = best_cost if np.isfinite(best_cost) else -1.0  # −1: swarm not started / no finite best
        signals["model_replaced"] = replaced
        self.k += 1
        return Q, signals

    def config(self) -> dict:
        return {"type": "online_pso_identification", "window": self.window, "period": self.period,
                "iterations_per_step": self.iterations_per_step, "rescore": self.rescore, "replace": self.replace,
                "identified": list(self.cost.names), "lower": self.lower.tolist(), "upper": self.upper.tolist(),
                "pso": self.swarm_options, "tracking": self.tracking.config()}
