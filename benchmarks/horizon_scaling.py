"""Solve and build time against the horizon HL, every applicable method, one process.

Not a test. Run:  python benchmarks/horizon_scaling.py --json results/horizon_scaling.json

Furuta (its default "tradeoff" scenario: (3.29) tracking + quadratic effort C_F = 1e-2 from
t0 = 0.3 s; ``furuta.build(effort=..., horizon=HL)``) at HL ∈ {6, 25, 50, 100, 200}, optionally
its "thesis" scenario (C_F = 0: every method reaches J* = 0 in one iteration; ``--thesis-horizons``)
and SCARA (set 1 cost and dt = 1e-4, ``scara.build(1, horizon=HL)``) at HL ∈ {12, 24, 48}. At each horizon one :func:`workbench.compare` run
replays the same RHC instances to every method (same warm start from each method's shifted
solution, build/compile time measured apart, cost gap against the best feasible cost of the
step). Compiled methods are compiled (the solvers' ``jit`` on; riccati-newton also uncompiled, as
its own row), into a FRESH temporary cache unless ``--warm-cache``, so build_s is what a first
run costs. median_s / p95_s are over the warm-started steps k ≥ 1. ``--repeats R`` runs each horizon R
times: on a machine shared with other sessions the methods' blocks of solves run seconds to
minutes apart under different load, so a row keeps its least disturbed repeat (the smallest
median; every repeat's median is in ``median_s_repeats``).

A method whose build would exceed a few minutes is skipped with the reason (:data:`SIZE_LIMITS`,
the largest HL each is run at); a skipped method is listed in ``"skipped"``, never hidden.

JSON: {"rows": [{"problem", "horizon", "method", "formulation", "solver", "build_s", "median_s",
"p95_s", "cost_gap_median", "cost_gap_max", "success_rate", "iterations_median", "max_violation",
"median_s_repeats"}],
"skipped": [{"problem", "horizon", "method", "reason"}], "summary": {...}, "machine": {...}}
and a log-log figure (``--plot``, default beside the JSON) of solve and build time against HL.
"""
from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import workbench as wb  # noqa: E402
from workbench import SOLVERS, Method, Scenario  # noqa: E402
from workbench_problems import furuta, scara  # noqa: E402

RG = furuta.RG_HORIZON
#: Every method of the scaling runs: (Method, jit) — jit None for solvers without the option.
METHODS = [
    Method("constrained", "ipopt", solver_options={"jit": True}),
    Method("constrained", "fatrop", solver_options={"jit": True}),
    Method("constrained", "sqp-hpipm", solver_options={"jit": True}),
    Method("constrained", "sqp-osqp", solver_options={"jit": True}),
    Method("constrained", "reduced-gradient", solver_options={**RG, "jit": True}),
    Method("single-constraint", "reduced-gradient", solver_options={**RG, "jit": True}),
    Method("constrained", "do-mpc", label="do-mpc (collocation + IPOPT)"),
    Method("embedded", "ipopt", solver_options={"jit": True}),
    Method("embedded", "sqp-osqp", solver_options={"jit": True}),
    Method("embedded", "gradient-newton", solver_options={"jit": True}),
    Method("embedded", "gradient-descent", solver_options={"jit": True}),
    Method("embedded", "newton-compiled"),
    Method("embedded", "riccati-newton"),
    Method("embedded", "riccati-newton", solver_options={"jit": False}, label="embedded/riccati-newton (vm)"),
]

#: The largest HL each method is run at per problem, and why (beyond it a build takes many
#: minutes, or — said so — the solves do).
SIZE_LIMITS = {
    "embedded/newton-compiled": ({"furuta": 12, "scara": 12},
                                 "the whole solve unrolls the dense roll-out Hessian (SX size ∝ HL²): measured "
                                 "185 s of build and 5.2 MB of C at Furuta HL = 25; 109 s at SCARA HL = 12"),
    "embedded/gradient-newton": ({"furuta": 12, "scara": 12},
                                 "its compiled ∇²J is the dense roll-out Hessian (SX size ∝ HL²): 72 s of build at "
                                 "Furuta HL = 25"),
    "embedded/gradient-descent": ({"furuta": 12, "scara": 12},
                                  "it builds the same compiled derivative Functions as gradient-newton (dense ∇²J)"),
    "embedded/ipopt": ({"furuta": 25, "scara": 12},
                       "the dense Hessian of the roll-out (SX size ∝ HL²), compiled: 4.1 MB of C at Furuta HL = 25, "
                       "9.7 MB at SCARA HL = 24, ∝ HL² beyond"),
    "embedded/sqp-osqp": ({"furuta": 25, "scara": 12}, "the same dense roll-out Hessian as embedded/ipopt"),
    "constrained/reduced-gradient": ({"furuta": 6, "scara": 12},
                                     "a solve-time limit, not a build one: the sequential Gram–Schmidt over K = nx·M "
                                     "defect columns in a Python loop, O(K²·n) ∝ HL³ per iteration, 300 iterations "
                                     "(3.7 s per solve at Furuta HL = 25, 4.4 s at SCARA HL = 12, none converged)"),
}

#: problem → (HorizonProblem at HL, its definition, the instances' start time t0)
PROBLEMS = {
    "furuta": (lambda HL: furuta.build(effort=furuta.TRADEOFF["C_F"], horizon=HL), furuta.PROBLEM,
               furuta.TRADEOFF["t0"]),
    "furuta-thesis": (lambda HL: furuta.build(horizon=HL), furuta.PROBLEM, 0.0),
    "scara": (lambda HL: scara.build(1, horizon=HL), scara.PROBLEM, 0.0),
}


def run_horizon(problem: str, HL: int, steps: int, methods: list[Method]) -> tuple[list[dict], list[dict]]:
    """One compare() run of ``methods`` at horizon HL → (rows, skipped)."""
    build, definition, t0 = PROBLEMS[problem]
    runnable, skipped = [], []
    for m in methods:
        limit = SIZE_LIMITS.get(m.name) or SIZE_LIMITS.get(f"{m.formulation}/{m.solver}")
        system = problem.split("-")[0]
        if limit is not None and HL > limit[0].get(system, HL):
            skipped.append({"problem": problem, "horizon": HL, "method": m.name,
                            "reason": f"run up to HL = {limit[0][system]} only: {limit[1]}"})
        else:
            runnable.append(m)
    scen = Scenario("default", f"{problem} at HL = {HL}", lambda: build(HL), t0=t0)
    definition = dataclasses.replace(definition, methods=runnable, scenarios={"default": scen})
    comp = wb.compare(definition, "default", steps=steps, progress=False, jit=None)
    rows = []
    rec = comp.records
    for s in comp.rows:
        d = rec[(rec["method"] == s.method) & (rec["step"] >= 1)]
        d = d if len(d) else rec[rec["method"] == s.method]
        t = d["wall_time_s"].to_numpy()
        gaps = d["cost_gap"].to_numpy()
        rows.append({
            "problem": problem, "horizon": HL, "method": s.method, "formulation": s.formulation,
            "solver": s.solver, "build_s": s.build_time_s, "median_s": float(np.median(t)),
            "p95_s": float(np.percentile(t, 95)),
            "cost_gap_median": float(np.nanmedian(gaps)) if np.isfinite(gaps).any() else float("nan"),
            "cost_gap_max": float(np.nanmax(gaps)) if np.isfinite(gaps).any() else float("nan"),
            "success_rate": float(d["success"].mean()), "iterations_median": float(d["iterations"].median()),
            "max_violation": float(d["max_violation"].max()), "steps": steps,
        })
    skipped += [{"problem": problem, "horizon": HL, **sk} for sk in comp.skipped]
    return rows, skipped


def best_of(runs: list[tuple[list[dict], list[dict]]]) -> list[dict]:
    """One row per method from repeated runs of a horizon: the first run's row (its build time is
    the cold build) with median_s/p95_s the smallest over the repeats — the time of the run the
    other sessions on a shared machine disturbed least — and every repeat's median kept."""
    out = []
    for row in runs[0][0]:
        same = [next(x for x in rs if x["method"] == row["method"]) for rs, _ in runs]
        best = min(same, key=lambda x: x["median_s"])
        out.append({**row, "median_s": best["median_s"], "p95_s": best["p95_s"],
                    "median_s_repeats": [x["median_s"] for x in same],
                    "success_rate": min(x["success_rate"] for x in same),
                    "cost_gap_max": max(x["cost_gap_max"] for x in same)})
    return out


def summarise(rows: list[dict], gap_tol: float = 1e-6) -> dict:
    """Per problem and HL: the fastest converged embedded method (success 100 %, gap ≤ gap_tol)
    and its ratio to constrained/fatrop; riccati-newton's growth between the horizons."""
    out: dict = {}
    for problem in sorted({r["problem"] for r in rows}):
        per = {}
        for HL in sorted({r["horizon"] for r in rows if r["problem"] == problem}):
            here = [r for r in rows if r["problem"] == problem and r["horizon"] == HL]
            ok = [r for r in here if r["formulation"] == "embedded" and r["success_rate"] == 1.0
                  and r["cost_gap_median"] <= gap_tol]
            fat = next((r for r in here if r["method"] == "constrained/fatrop"), None)
            best = min(ok, key=lambda r: r["median_s"]) if ok else None
            per[HL] = {"best_embedded": best and best["method"], "best_embedded_median_s": best and best["median_s"],
                       "best_embedded_build_s": best and best["build_s"],
                       "fatrop_median_s": fat and fat["median_s"], "fatrop_success_rate": fat and fat["success_rate"],
                       "ratio_fatrop_over_best": (fat["median_s"] / best["median_s"]) if (fat and best) else None}
        rn = {r["horizon"]: r["median_s"] for r in rows if r["problem"] == problem and r["method"] == "embedded/riccati-newton"}
        hs = sorted(rn)
        growth = {f"{a}->{b}": rn[b] / rn[a] for a, b in zip(hs, hs[1:])}
        if len(hs) >= 2:
            growth[f"{hs[0]}->{hs[-1]}"] = rn[hs[-1]] / rn[hs[0]]
        out[problem] = {"per_horizon": per, "riccati_newton_growth": growth}
    return out


def plot(rows: list[dict], path: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    problems = sorted({r["problem"] for r in rows})
    fig, axes = plt.subplots(2, len(problems), figsize=(6.5 * len(problems), 9), squeeze=False)
    for j, problem in enumerate(problems):
        mine = [r for r in rows if r["problem"] == problem]
        for method in dict.fromkeys(r["method"] for r in mine):
            rs = sorted((r for r in mine if r["method"] == method), key=lambda r: r["horizon"])
            hl = [r["horizon"] for r in rs]
            style = "-o" if all(r["success_rate"] == 1.0 for r in rs) else "--x"
            axes[0, j].loglog(hl, [r["median_s"] for r in rs], style, label=method)
            axes[1, j].loglog(hl, [max(r["build_s"], 1e-3) for r in rs], style, label=method)
        axes[0, j].set_title(f"{problem}: median solve time (dashed ×: success < 100 %)")
        axes[1, j].set_title(f"{problem}: build time (symbolic + compile, cold cache)")
        for ax, lab in ((axes[0, j], "solve time [s]"), (axes[1, j], "build time [s]")):
            ax.set_xlabel("horizon HL")
            ax.set_ylabel(lab)
            ax.grid(True, which="both", alpha=0.3)
        axes[0, j].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--furuta-horizons", default="6,25,50,100,200")
    ap.add_argument("--thesis-horizons", default="", help="also Furuta's 'thesis' scenario (C_F = 0, J* = 0) "
                                                          "at these HL (default none)")
    ap.add_argument("--scara-horizons", default="12,24,48", help="'' for none")
    ap.add_argument("--steps", type=int, default=20, help="replayed RHC steps per method and horizon (default 20)")
    ap.add_argument("--repeats", type=int, default=1, help="run each horizon this many times; a row's times are "
                                                          "those of its least disturbed repeat (default 1)")
    ap.add_argument("--methods", default=None, help="comma-separated method names (default: all of METHODS)")
    ap.add_argument("--no-jit", action="store_true", help="every method in CasADi's virtual machine (smoke runs)")
    ap.add_argument("--warm-cache", action="store_true", help="use the normal compile cache (build times then "
                                                             "are cache loads, not compiles)")
    ap.add_argument("--json", default=None, help="write rows, skipped, summary here")
    ap.add_argument("--plot", default=None, help="the log-log figure (default: beside --json, .png)")
    args = ap.parse_args(argv)
    if args.steps < 2:
        raise ValueError("--steps: need at least 2 (step 0 is the cold start)")
    if args.repeats < 1:
        raise ValueError("--repeats: need at least 1")
    methods = METHODS
    if args.methods:
        names = [s.strip() for s in args.methods.split(",") if s.strip()]
        unknown = [n for n in names if n not in {m.name for m in METHODS}]
        if unknown:
            raise ValueError(f"--methods: unknown {unknown}; known: {[m.name for m in METHODS]}")
        methods = [m for m in METHODS if m.name in names]
    if args.no_jit:
        methods = [dataclasses.replace(m, solver_options={**m.solver_options, "jit": False})
                   if "jit" in SOLVERS.get(m.solver).options else m for m in methods]
    tmp = None
    if not args.warm_cache:
        tmp = tempfile.TemporaryDirectory(prefix="horizon-scaling-cache-")
        os.environ["WORKBENCH_CACHE"] = tmp.name
    grid = [("furuta", int(h)) for h in args.furuta_horizons.split(",") if h.strip()]
    grid += [("furuta-thesis", int(h)) for h in args.thesis_horizons.split(",") if h.strip()]
    grid += [("scara", int(h)) for h in args.scara_horizons.split(",") if h.strip()]
    load0 = os.getloadavg()
    print(f"load average at start {load0} on {os.cpu_count()} cores", flush=True)
    rows, skipped = [], []
    for problem, HL in grid:
        t0 = time.perf_counter()
        runs = [run_horizon(problem, HL, args.steps, methods) for _ in range(args.repeats)]
        r, s = best_of(runs), runs[0][1]
        rows += r
        skipped += s
        print(f"\n{problem} HL = {HL} ({time.perf_counter() - t0:.0f} s)")
        print(f"{'method':40s} {'build s':>8s} {'median µs':>10s} {'p95 µs':>10s} {'gap_med':>8s} {'ok':>5s} {'iter':>5s}")
        for x in r:
            print(f"{x['method']:40s} {x['build_s']:8.2f} {x['median_s'] * 1e6:10.1f} {x['p95_s'] * 1e6:10.1f} "
                  f"{x['cost_gap_median']:8.1e} {x['success_rate']:5.0%} {x['iterations_median']:5.0f}", flush=True)
        for x in s:
            print(f"{x['method']:40s} skipped: {x['reason']}")
    summary = summarise(rows)
    print("\nsummary:")
    for problem, sm in summary.items():
        for HL, v in sm["per_horizon"].items():
            ratio = v["ratio_fatrop_over_best"]
            print(f"  {problem} HL {HL}: best embedded {v['best_embedded']} "
                  f"({(v['best_embedded_median_s'] or float('nan')) * 1e6:.1f} µs), fatrop "
                  f"{(v['fatrop_median_s'] or float('nan')) * 1e6:.1f} µs → {ratio and round(ratio, 1)}×")
        print(f"  {problem} riccati-newton growth: " + ", ".join(f"{k} {v:.2f}×" for k, v in sm["riccati_newton_growth"].items()))
    out = {"rows": rows, "skipped": skipped, "summary": summary, "size_limits": {k: {**v[0], "reason": v[1]} for k, v in SIZE_LIMITS.items()},
           "machine": wb.machine_info(load0),
           "cache": "warm" if args.warm_cache else "fresh temporary", "jit": not args.no_jit}
    if args.json:
        wb.write_json(args.json, out)
        print(f"\nwrote {args.json}")
    figure = args.plot or (str(Path(args.json).with_suffix(".png")) if args.json else None)
    if figure and rows:
        plot(rows, figure)
        print(f"wrote {figure}")
    if tmp is not None:
        tmp.cleanup()
    return out


if __name__ == "__main__":
    main()
