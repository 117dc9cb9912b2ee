"""Parameter identification beside fixed-point-iteration control (thesis chapter 5).

* :mod:`.cost` — the q̈-mismatch cost over a window of logged points, one CasADi ``map`` per swarm;
* :mod:`.pso` — the thesis' particle swarm (5.2) with c1…c4, bounds, seeded;
* :mod:`.baselines` — pyswarms GlobalBestPSO, scipy differential_evolution and least_squares
  (exact CasADi Jacobian);
* :mod:`.identifiability` — SVD of the residual Jacobian in log-parameters;
* :mod:`.online` — the online-PSO controller of §5.1; :mod:`.offline` — the visited points of a
  log and PSO on them (§5.2). The closed loops around them: :mod:`workbench.experiments.identification.runs`.
"""
from workbench.blocks.identification.cost import IdentificationCost, IdentificationData
from workbench.blocks.identification.pso import ParticleSwarm, PSOResult, pso
from workbench.blocks.identification.identifiability import IdentifiabilityReport, identifiability

__all__ = ["IdentificationCost", "IdentificationData", "ParticleSwarm", "PSOResult", "pso",
           "IdentifiabilityReport", "identifiability"]
