"""Toy problem (2.4): cost per reduced-gradient iteration, single reduction vs sequential.

Not a test. Run:  python benchmarks/bench_toy_gram_schmidt.py [--rounds 5]

The thesis (§2.1.1) reports the reduced-gradient phase at 18–32 µs per iteration for the single
reduction G = g1² + g2² against 75–100 µs for the two-constraint sequential one, and G_β
(β = 1.1) "considerably" costlier. Per-iteration time here = gradient evaluations + Gram–Schmidt
+ the step (the corrections are counted apart); all three variants run alternately in this one
process and the ratios are printed per round.
"""
from __future__ import annotations

import argparse

import numpy as np

import workbench as wb
from workbench_problems.toy import RG, build

VARIANTS = [("sequential (K = 2 columns)", "constrained", {}), ("single G = Σg²", "single-constraint", {}),
            ("single G_β, β = 1.1", "single-constraint", {"beta": 1.1})]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    prob = build()
    runs = [(label, wb.prepared(wb.build_nlp(prob, f, **o), "reduced-gradient", **RG)) for label, f, o in VARIANTS]
    per_iter: dict[str, list[float]] = {label: [] for label, _ in runs}
    for rnd in range(args.rounds):
        for label, run in runs:
            r = run(prob.x0, prob.parameter_values())
            t = np.median(r.history["iteration_time"]) * 1e6
            per_iter[label].append(t)
            if rnd == 0:
                print(f"{label:28s} f after projection {r.extra['cost_after_projection']:.2f}, final f {r.cost:.4f}, "
                      f"iterations {r.iterations}, NR steps {r.extra['projection_steps']}, corrections "
                      f"{r.extra['corrections']}, true violation {r.max_violation:.2g}, total {r.wall_time * 1e3:.2f} ms")
    seq = np.array(per_iter[VARIANTS[0][0]])
    print("\nmedian time per reduced-gradient iteration [µs] and ratio to the sequential version, per round:")
    for label, vals in per_iter.items():
        v = np.array(vals)
        print(f"  {label:28s} " + "  ".join(f"{x:6.2f}" for x in v) + "   ratio " +
              "  ".join(f"{x:.2f}" for x in v / seq))


if __name__ == "__main__":
    main()
