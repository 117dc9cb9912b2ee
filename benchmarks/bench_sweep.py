"""Sweep on a 2-worker LocalCluster against the serial path, end to end, in one process.

Not a test. Run:  python benchmarks/bench_sweep.py [--file sweeps/furuta-horizon.toml] [--workers 2] [--rounds 3]

Every round runs the whole sweep (16 Furuta comparison runs by default) twice into fresh folders —
serially in this process and on a fresh LocalCluster of ``--workers`` processes — alternating which
goes first, and prints the wall-time ratio cluster/serial (without rendering the report, which both
would pay alike). The cluster time is end to end: it includes
starting and closing the cluster (see ``workbench.experiments.sweep.default_start_method``). The serial path is
warmed once first, so neither side pays the first import of CasADi/problems. The summed per-run
``elapsed_s`` is printed as well: when it grows on the cluster, the workers were competing for the
CPU (a shared machine), not waiting on Dask.
"""
from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from workbench.experiments.sweep import load_spec, load_sweep, run_sweep

ROOT = Path(__file__).resolve().parents[1]


def timed(spec, folder: Path, **kw) -> tuple[float, float]:
    t0 = time.perf_counter()
    res = run_sweep(spec, out=folder, progress=False, report=False, **kw)
    wall = time.perf_counter() - t0
    if res.computed != res.total or res.errors or res.lost:
        raise RuntimeError(f"sweep incomplete: {res}")
    return wall, float(load_sweep(folder)["elapsed_s"].sum())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--file", type=Path, default=ROOT / "sweeps" / "furuta-horizon.toml")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    spec = load_spec(args.file)
    tmp = Path(tempfile.mkdtemp(prefix="bench-sweep-"))
    try:
        warm = load_spec(args.file.read_text().replace("steps = [50]", "steps = [1]"))
        run_sweep(warm, out=tmp / "warm", serial=True, progress=False)
        print(f"{spec.name}: {len(spec.runs)} runs, {args.workers} workers, cpu_count {os.cpu_count()}, "
              f"load average {tuple(round(x, 2) for x in os.getloadavg())}")
        ratios = []
        for rnd in range(args.rounds):
            order = ["serial", "cluster"] if rnd % 2 == 0 else ["cluster", "serial"]
            out = {}
            for mode in order:
                folder = tmp / f"{mode}-{rnd}"
                out[mode] = timed(spec, folder, serial=(mode == "serial"),
                                  workers=None if mode == "serial" else args.workers)
            ratio = out["cluster"][0] / out["serial"][0]
            ratios.append(ratio)
            print(f"round {rnd + 1} ({order[0]} first): serial {out['serial'][0]:6.2f} s (runs {out['serial'][1]:6.2f} s)  "
                  f"cluster {out['cluster'][0]:6.2f} s (runs {out['cluster'][1]:6.2f} s)  ratio {ratio:.2f}  "
                  f"load {os.getloadavg()[0]:.2f}")
        print(f"\ncluster/serial wall-time ratio: median {np.median(ratios):.2f}, min {np.min(ratios):.2f}, "
              f"max {np.max(ratios):.2f} (target ≤ 0.70)")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
