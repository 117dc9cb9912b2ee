"""Reference tracking with the adaptation switched on late: a controller for
:func:`workbench.loop.simulate.simulate` that tracks a known q^N(t) with the adaptive tracker of
Fig. 3.1 and keeps the deformation out of the loop while t < ``warmup``."""
from __future__ import annotations

from typing import Callable

import numpy as np

__all__ = ["WarmupTracking"]


class WarmupTracking:
    """While t < ``warmup`` the deformation gets no response, so it restarts at q̈^Def = q̈^Des
    (4.2a) every cycle: the loop is the non-adaptive computed torque; adaptation is switched on
    at t = warmup (0: from the start). Logs the nominal motion and q̈^Des, q̈^Def only (a long
    noisy run stays small).

    tracker: :class:`~workbench.blocks.control.tracker.AdaptiveTracker`; reference: t ->
    (q^N, q̇^N, q̈^N).
    """

    def __init__(self, tracker, reference: Callable[[float], tuple], warmup: float = 0.0) -> None:
        self.tracker, self.reference, self.warmup = tracker, reference, float(warmup)
        if not (np.isfinite(self.warmup) and self.warmup >= 0):
            raise ValueError(f"warmup: must be a finite time ≥ 0 [s], got {warmup!r}")

    def reset(self) -> None:
        self.tracker.reset()

    def step(self, t: float, measurement):
        qn, qdn, qddn = self.reference(t)
        response = measurement.qdd if t >= self.warmup else None
        out = self.tracker.step(qn, qdn, qddn, measurement.q, measurement.qd, response)
        return out.force, {"q_nominal": qn, "qd_nominal": qdn, "qdd_desired": out.qdd_desired,
                           "qdd_deformed": out.qdd_deformed}

    def config(self) -> dict:
        return {"type": "warmup_tracking", "warmup": self.warmup, **self.tracker.config()}
