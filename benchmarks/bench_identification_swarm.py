"""Identification cost (thesis §5.2): one swarm evaluation, 32 particles × 1000 log samples.

Not a test. Run:  python benchmarks/bench_identification_swarm.py [--particles 32] [--samples 1000]

The swarm cost is one CasADi call per PSO iteration (a particle map inside a sample map,
JIT-compiled, :class:`workbench.IdentificationCost`); this prints the best
of ``--repeats`` calls against the per-particle Python loop it replaces (a reference, run once).
"""
from __future__ import annotations

import argparse
import time

import numpy as np

import workbench_problems.robot3 as robot3
from workbench import IdentificationCost, IdentificationData


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--particles", type=int, default=32)
    ap.add_argument("--samples", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=15)
    args = ap.parse_args()
    model = robot3.build_model()
    reference = robot3.teaching_trajectory()
    q, qd, qdd = map(np.array, zip(*[reference(t) for t in np.linspace(0, 10, args.samples)]))
    p = model.parameter_values("exact")
    u = np.array([np.asarray(model.inverse_dynamics(a, b, c, p)).ravel() for a, b, c in zip(q, qd, qdd)])
    data = IdentificationData.from_arrays(q, qd, u, qdd, nq=model.nq)
    cost = IdentificationCost(model, robot3.IDENTIFIED, base="approximate")
    thetas = cost.theta_of("exact") * np.random.default_rng(0).uniform(0.5, 2.0, (args.particles, cost.n))
    f = cost.swarm_callable(data)
    t0 = time.perf_counter()
    f(thetas)
    build = time.perf_counter() - t0
    times = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        f(thetas)
        times.append(time.perf_counter() - t0)
    t0 = time.perf_counter()
    loop = cost.per_particle_loop(thetas[:2], data)
    per_particle = (time.perf_counter() - t0) / 2
    assert np.allclose(loop, f(thetas)[:2], rtol=1e-10)
    print(f"{args.particles} particles × {args.samples} samples: first call (build + JIT) {build:.2f} s, "
          f"best of {args.repeats} {min(times) * 1e3:.2f} ms, median {np.median(times) * 1e3:.2f} ms; "
          f"per-particle Python loop {per_particle * args.particles * 1e3:.0f} ms for the swarm")


if __name__ == "__main__":
    main()
