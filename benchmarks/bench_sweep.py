"""A sweep on the grid runner's parallel executors against the serial path, end to end, in one process.

Not a test. Run:  python benchmarks/bench_sweep.py [--file sweeps/furuta-horizon.toml] [--workers 2] [--rounds 3]
                  [--executors processes,dask]

Every round runs the whole sweep (16 Furuta comparison runs by default) into fresh folders —
serially in this process and on each parallel executor of :func:`workbench.run_sweep`
(``processes``: local worker processes; ``dask``: a fresh LocalCluster) with ``--workers``
workers, rotating which goes first — and prints each wall-time ratio parallel/serial (without
rendering the report, which all would pay alike). The parallel time is end to end: it includes
starting and stopping the workers. The
serial path is warmed once first, so no side pays the first import of CasADi/problems. The summed
per-run ``elapsed_s`` is printed as well: when it grows in parallel, the workers were competing
for the CPU (a shared machine), not waiting on the executor.
"""
from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

import workbench as wb

ROOT = Path(__file__).resolve().parents[1]


def timed(spec, folder: Path, **kw) -> tuple[float, float]:
    t0 = time.perf_counter()
    res = wb.run_sweep(spec, out=folder, progress=False, report=False, **kw)
    wall = time.perf_counter() - t0
    if res.computed != res.total or res.errors or res.lost:
        raise RuntimeError(f"sweep incomplete: {res}")
    return wall, float(wb.load_sweep(folder)["elapsed_s"].sum())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--file", type=Path, default=ROOT / "sweeps" / "furuta-horizon.toml")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--executors", default="processes,dask")
    args = ap.parse_args()
    spec = wb.plan_sweep(args.file).spec
    parallel = [e.strip() for e in args.executors.split(",") if e.strip()]
    tmp = Path(tempfile.mkdtemp(prefix="bench-sweep-"))
    try:
        warm = wb.plan_sweep(args.file.read_text().replace("steps = [50]", "steps = [1]")).spec
        wb.run_sweep(warm, out=tmp / "warm", serial=True, progress=False)
        print(f"{spec.name}: {len(spec.runs)} runs, {args.workers} workers, cpu_count {os.cpu_count()}, "
              f"load average {tuple(round(x, 2) for x in os.getloadavg())}")
        ratios: dict[str, list[float]] = {e: [] for e in parallel}
        modes = ["serial", *parallel]
        for rnd in range(args.rounds):
            order = modes[rnd % len(modes):] + modes[:rnd % len(modes)]
            out = {}
            for mode in order:
                kw = {"serial": True} if mode == "serial" else {"executor": mode, "workers": args.workers}
                out[mode] = timed(spec, tmp / f"{mode}-{rnd}", **kw)
            line = [f"round {rnd + 1} ({order[0]} first): serial {out['serial'][0]:6.2f} s (runs {out['serial'][1]:6.2f} s)"]
            for mode in parallel:
                ratios[mode].append(out[mode][0] / out["serial"][0])
                line.append(f"{mode} {out[mode][0]:6.2f} s (runs {out[mode][1]:6.2f} s) ratio {ratios[mode][-1]:.2f}")
            print("  ".join(line) + f"  load {os.getloadavg()[0]:.2f}")
        for mode in parallel:
            r = ratios[mode]
            print(f"{mode}/serial wall-time ratio: median {np.median(r):.2f}, min {np.min(r):.2f}, max {np.max(r):.2f}")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
