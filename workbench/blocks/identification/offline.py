"""Offline mode (thesis §5.2): FPI teaching run → PSO on its log → CTC with the identified model.

This module holds the identification step (the visited points of a log, PSO (5.2) on them); the
teaching and verification runs are closed loops, built by :mod:`workbench.experiments.identification.runs`.

1. *Teaching*: the abstract-rotation FPI controller (Algorithm 1) with the original
   (approximate, Table 5.1) model tracks a teaching trajectory; the plant is the exact model.
   The log holds the visited points (q, q̇, Q, q̈^Real).
2. *Identification*: the thesis' PSO (5.2) minimises the q̈ mismatch over the log (32
   particles for the robot's 5 parameters, Fig. 5.23's 2ⁿ vertex rule); the improved model is
   *not* used by the teaching controller ("without using the improved model in the control").
3. *Verification*: the same trajectory is tracked by the non-adaptive CTC and by the adaptive
   (abstract-rotation FPI) CTC, both with the identified parameters (§5.2.3 II).

Readings where the thesis is silent (selectable): the log is subsampled to ``samples`` evenly
spaced points (default 500) — the cost is a sum over them, and all 10⁴ points of a 10 s run
would only cost time; PSO ``iterations`` (default 2000); c4 = 2 (the random term of (5.2) that
"considerably improved" the online results of §5.1.2.2; c4 = 0 selectable).
"""
from __future__ import annotations

import numpy as np

from workbench.blocks.identification.cost import IdentificationCost, IdentificationData
from workbench.blocks.identification.pso import PSOResult, pso

__all__ = ["LOG_SIGNALS", "data_from_log", "identify"]

# The signals of a closed-loop log that make a visited point (the loop's signal names).
LOG_SIGNALS = {"q": "q", "qd": "qd", "u": "force_applied", "qdd": "qdd_real"}


def data_from_log(log, signals: dict[str, str] | None = None) -> IdentificationData:
    """Visited points of a closed-loop log (``workbench.loop.simulate.RunLog``), an ``xarray.Dataset`` or a mapping of arrays."""
    names = {**LOG_SIGNALS, **(signals or {})}
    arrays = {}
    for key, name in names.items():
        try:
            value = log[name]
        except KeyError as exc:
            raise ValueError(f"log: signal {name!r} (for {key}) is missing; a run log needs "
                             f"{sorted(names.values())}") from exc
        arrays[key] = np.asarray(getattr(value, "values", value), dtype=float)
    q = arrays["q"]
    nq = 1 if q.ndim == 1 else q.shape[1]
    return IdentificationData.from_arrays(arrays["q"], arrays["qd"], arrays["u"], arrays["qdd"], nq=nq)


def identify(cost: IdentificationCost, data: IdentificationData, *, lower, upper, estimate, n_particles: int = 32,
             iterations: int = 2000, c4: float = 2.0, seed: int = 0, init: str = "vertices", spread: float = 0.5,
             rand: str = "per-particle", boundary: str = "clip", progress: bool = False, **coefficients) -> PSOResult:
    """PSO (5.2) on the whole (subsampled) log."""
    return pso(cost.swarm_callable(data), lower, upper, n_particles=n_particles, iterations=iterations, c4=c4,
               seed=seed, init=init, estimate=estimate, spread=spread, rand=rand, boundary=boundary,
               progress=progress, **coefficients)
