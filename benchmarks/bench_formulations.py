"""Furuta head-to-head timing: median solve-time ratios against constrained + IPOPT.

Not a test. Run:  python benchmarks/bench_formulations.py [--steps 50] [--rounds 3]

Every round runs the whole comparison twice in this one process — once with every method
JIT-compiled, once with every method in CasADi's virtual machine — and prints the ratios of
median solve times against constrained/ipopt side by side, so machine-load drifts of a shared
machine show up as round-to-round spread rather than as a bias between methods.
"""
from __future__ import annotations

import argparse
import os

import numpy as np

import workbench as wb


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=50)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--scenario", default="default")
    ap.add_argument("--methods", default="constrained/ipopt,constrained/sqp-osqp,embedded/ipopt,embedded/sqp-osqp,"
                                         "embedded/gradient-newton")
    args = ap.parse_args()
    definition = wb.load_problem("furuta")
    modes = [True, False] if wb.jit_available() else [False]
    print(f"furuta/{args.scenario}, {args.steps} replayed RHC steps, load average {os.getloadavg()}")
    table: dict[tuple[str, bool], list[float]] = {}
    gaps: dict[str, float] = {}
    for rnd in range(args.rounds):
        for jit in modes:
            comp = wb.compare(definition, scenario=args.scenario, methods=args.methods.split(","), steps=args.steps,
                              progress=False, jit=jit)
            ref = next(s for s in comp.rows if s.method == "constrained/ipopt").solve_time_median_s
            for s in comp.rows:
                table.setdefault((s.method, jit), []).append(ref / s.solve_time_median_s)
                gaps[s.method] = max(gaps.get(s.method, 0.0), s.cost_gap_median)
                print(f"round {rnd + 1} jit={jit!s:5} {s.method:32s} median {s.solve_time_median_s * 1e6:9.1f} µs "
                      f"ratio vs constrained/ipopt {ref / s.solve_time_median_s:6.2f}×  gap {s.cost_gap_median:.1e}")
    print("\nspeed-up against constrained/ipopt (min … max over rounds):")
    for (method, jit), vals in table.items():
        print(f"  jit={jit!s:5} {method:32s} {np.min(vals):6.2f}× … {np.max(vals):6.2f}×   worst median cost gap {gaps[method]:.1e}")


if __name__ == "__main__":
    main()
