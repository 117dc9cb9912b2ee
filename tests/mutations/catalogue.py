"""The deliberate breakages of :mod:`run_mutations`: each names a file, a text that must occur
there exactly once, its broken replacement, the tests that must catch it and why it matters."""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Mutation", "MUTATIONS"]


@dataclass(frozen=True)
class Mutation:
    name: str
    file: str
    find: str
    replace: str
    tests: tuple[str, ...]
    why: str


MUTATIONS: list[Mutation] = [
    Mutation("fatrop-one-sided-bounds", "workbench/core/solvers/fatrop.py",
             "room = hi - lo > 2 * BOUND_RELAX * scale",
             "room = hi - lo > 2 * BOUND_RELAX * np.maximum(1.0, np.maximum(np.abs(lo), np.abs(hi)))",
             ("tests/test_structure_solvers.py",),
             "fatrop's bound relaxation breaches a one-sided wall and reports a cost below the optimum"),
    Mutation("ukf-process-noise-sigma", "workbench/blocks/filters/ukf.py",
             "var=float(self.sigma_a) ** 2)", "var=float(self.sigma_a))",
             ("tests/test_noise.py",),
             "the standard UKF's process noise takes σ_a as the variance instead of σ_a²"),
    Mutation("riccati-full-step", "workbench/core/solvers/riccati_newton.py",
             "    wN, JN, newton_ok = search(ca.fmax(1 - pd, conv), w, dN, J0, g, pz)\n",
             "    wN = project(w + dN); JN = f_Jg(wN, pz)[0]; newton_ok = ca.MX(1)\n",
             ("tests/test_riccati_newton.py",),
             "riccati-newton without its line search (always the full Newton step)"),
]
