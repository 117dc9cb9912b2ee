"""How long a researcher waits for the first answer: ``workbench compare`` of a user's problem,
every method, with a cold compile cache and then with the same cache warm.

Each run is a fresh process (``python -m workbench.cli compare PROBLEM --cache-dir DIR …``), so
the times include start-up, the problem's build, every method's build (with the default
``jit="auto"``: compiled only where its solves pay for it), the replayed solves and the report;
the cold run starts from an empty cache folder, the warm one reuses it. The default problem is the
hanging chain given by path, as a user's file (nx = 21, HL = 20). The machine's load is printed
beside the times: they follow it.

    python benchmarks/first_answer.py                                  # the chain, cold then warm
    python benchmarks/first_answer.py --problem problems/examples/cstr.py --jit on --json out.json
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import workbench as wb

ROOT = Path(__file__).resolve().parents[1]
BUDGET = {"cold": 60.0, "warm": 20.0}  # seconds, on 2 cores (the target of the "first answer")


def run_once(problem: str, cache: Path, jit: str, extra: list[str]) -> dict:
    cmd = [sys.executable, "-c", "import sys; from workbench.cli.main import main; sys.exit(main())", "compare",
           problem, "--cache-dir", str(cache), "--quiet", "--no-report"]
    cmd += {"on": ["--jit"], "off": ["--no-jit"], "auto": []}[jit] + extra
    with tempfile.TemporaryDirectory() as tmp:
        js = Path(tmp) / "summary.json"
        load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
        t0 = time.perf_counter()
        out = subprocess.run(cmd + ["--json", str(js)], capture_output=True, text=True, cwd=ROOT)
        wall = time.perf_counter() - t0
        if out.returncode != 0:
            raise SystemExit(f"workbench compare failed:\n{out.stderr[-3000:]}")
        summary = json.loads(js.read_text())
    converged = [r["method"] for r in summary["results"] if r["success_rate"] == 1.0]
    return {"wall_s": wall, "load_average_1min_before": load, "methods": len(summary["results"]),
            "converged_every_step": converged, "verdict": summary.get("verdict")}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--problem", default=str(ROOT / "problems" / "examples" / "chain.py"),
                    help="a problem name or a path to a problem file (default: the chain, as a user's file)")
    ap.add_argument("--jit", choices=["auto", "on", "off"], default="auto")
    ap.add_argument("--steps", type=int, default=None, help="replayed steps (default: the scenario's)")
    ap.add_argument("--methods", default=None, help="comma-separated subset (default: every method)")
    ap.add_argument("--json", type=Path, default=None, help="write the measurements here")
    args = ap.parse_args(argv)
    definition = wb.load_problem(args.problem)
    prob = definition.scenario().build()
    extra = (["--steps", str(args.steps)] if args.steps else []) + (["--methods", args.methods] if args.methods else [])
    rows = {}
    with tempfile.TemporaryDirectory() as cache:
        for kind in ("cold", "warm"):
            rows[kind] = run_once(args.problem, Path(cache), args.jit, extra)
            r = rows[kind]
            print(f"{definition.name} (nx = {prob.model.nx}, HL = {prob.horizon}), {kind} cache, jit {args.jit}: "
                  f"{r['wall_s']:.1f} s for {r['methods']} methods (target ≤ {BUDGET[kind]:.0f} s; "
                  f"load {r['load_average_1min_before']:.1f} on {os.cpu_count()} cores); converged: "
                  f"{', '.join(r['converged_every_step'])}", flush=True)
    out = {"problem": definition.name, "nx": prob.model.nx, "horizon": prob.horizon, "jit": args.jit,
           "cpu_count": os.cpu_count(), "runs": rows, "target_s": BUDGET}
    if args.json:
        wb.write_json(args.json, out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
