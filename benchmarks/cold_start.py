"""Cold starts: success rate from zero and from random controls at long horizons, one process.

Not a test. Run:  python benchmarks/cold_start.py --json results/cold_start.json

A warm-started receding horizon starts every solve next to its optimum; a first solve, a
restart after a fault or a new reference does not. Here each method solves, from a cold start,
the same instances of

* ``furuta`` — the Furuta pendulum's default "tradeoff" scenario (``furuta.build(effort=1e-2,
  horizon=HL)``, Δt = 1e-3 s, t0 = 0.3 s), and
* ``cartpole`` — the cart-pole balancing upright (θ = 0 is unstable: a roll-out from wrong
  controls falls away exponentially; |F| ≤ 2 N, ``cartpole.build(horizon=HL, dt=0.02)``),

at HL ∈ {25, 100, 200}, 10 seeds each. Seed s draws the instance — x(1) = the reference state
at t0 plus N(0, σ_q²) on q and N(0, σ_q̇²) on q̇ (:data:`PERTURBATION`) — and, for the start
"random", the initial controls, uniform in ±u_scale (:data:`PERTURBATION`; the cart-pole's is
its force bound); start "zeros" is U = 0. Every formulation maps the same controls to its
start (the constrained one rolls the states out from them), so every method starts from the
same trajectory.

Methods: constrained/ipopt (multiple shooting, IPOPT's defaults as the workbench sets them,
max_iter 3000), constrained/fatrop, and embedded/riccati-newton with max_iter =
:data:`NEWTON_BUDGET` (``--budget``; a cold start needs more than the RHC's 20 steps; the budget is part of
the row's method) in four settings: its defaults (``shooting="auto"``: single shooting, and
where that fails the gap-tolerant multiple-shooting phase from the same start — both attempts
counted), ``shooting="single"`` (single shooting alone, with the Levenberg–Marquardt shift of
an indefinite Q_uu), ``shooting="multiple"`` (the gap-tolerant phase first) and single shooting
without the shift (``regularize=False``: the Cauchy step there). A solve succeeds when its own
test held and it is feasible (the project's rule). The cost gap is against the best feasible
cost any method found for the instance (a non-convex problem: a converged method may sit in
another local minimum, which the gap shows).

JSON: {"rows": [{"problem", "horizon", "method", "start", "seeds", "success_rate",
"iterations_median", "solve_time_median_s", "cost_gap_median", "cost_gap_max"}],
"summary": [...best embedded vs constrained/ipopt per problem/horizon/start...], "machine": {...}}
"""
from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import workbench as wb  # noqa: E402
from workbench import SOLVERS, Method, build_nlp, prepared  # noqa: E402
from workbench_problems import furuta  # noqa: E402
from workbench_problems.examples import cartpole  # noqa: E402

NEWTON_BUDGET = 100
CARTPOLE_DT = 0.01

#: problem → (HL -> HorizonProblem, t0, σ_q, σ_q̇, u_scale)
PROBLEMS = {
    "furuta": (lambda HL: furuta.build(effort=furuta.TRADEOFF["C_F"], horizon=HL), furuta.TRADEOFF["t0"],
               0.02, 0.1, 0.5),
    "cartpole": (lambda HL: cartpole.build(None, horizon=HL, dt=CARTPOLE_DT), 0.0, 0.1, 0.3, cartpole.F_MAX),
    "cartpole-bounded": (lambda HL: cartpole.build(horizon=HL, dt=CARTPOLE_DT), 0.0, 0.1, 0.3, cartpole.F_MAX),
}
PERTURBATION = {k: {"sigma_q": v[2], "sigma_qd": v[3], "u_scale": v[4]} for k, v in PROBLEMS.items()}

def methods_with_budget(budget: int) -> list[Method]:
    """The benchmark's methods with riccati-newton's iteration budget ``budget`` (its max_iter)."""
    return [
        Method("constrained", "ipopt"),
        Method("constrained", "fatrop"),
        Method("embedded", "riccati-newton", solver_options={"max_iter": budget},
               label=f"embedded/riccati-newton (max_iter {budget})"),
        Method("embedded", "riccati-newton", solver_options={"max_iter": budget, "shooting": "single"},
               label=f"embedded/riccati-newton single shooting (max_iter {budget})"),
        Method("embedded", "riccati-newton", solver_options={"max_iter": budget, "shooting": "multiple"},
               label=f"embedded/riccati-newton multiple shooting (max_iter {budget})"),
        Method("embedded", "riccati-newton",
               solver_options={"max_iter": budget, "regularize": False, "shooting": "single"},
               label=f"embedded/riccati-newton unregularised single shooting (max_iter {budget})"),
    ]


METHODS = methods_with_budget(NEWTON_BUDGET)
STARTS = ("zeros", "random")


def instances(problem: str, HL: int, seeds: int):
    """The HorizonProblem and, per seed, (p, U_random): the NLP parameters of the seeded instance
    and its random controls."""
    build, t0, sq, sqd, us = PROBLEMS[problem]
    prob = build(HL)
    nq, nu, M = prob.model.nq, prob.model.nu, prob.n_controls
    out = []
    for s in range(seeds):
        rng = np.random.default_rng(s)
        x1 = prob.start_state(t0)
        x1[:nq] += rng.normal(0.0, sq, nq)
        x1[nq:] += rng.normal(0.0, sqd, nq)
        U = rng.uniform(-us, us, (nu, M))
        out.append((prob.pack(x1, prob.reference_window(None, t0)), U))
    return prob, out


def run_horizon(problem: str, HL: int, seeds: int, methods: list[Method], jit: bool) -> list[dict]:
    """Every method × start × seed at one horizon → rows (one per method and start)."""
    prob, inst = instances(problem, HL, seeds)
    results = {}  # (method, start) -> list of (success, iterations, time, cost, violation)
    for m in methods:
        nlp = build_nlp(prob, m.formulation)
        ok, why = SOLVERS.get(m.solver).applies_to(nlp)
        if not ok:
            print(f"  {m.name}: not applicable ({why})")
            continue
        opts = dict(m.solver_options)
        if "jit" in SOLVERS.get(m.solver).options:
            opts["jit"] = jit
        t_build = time.perf_counter()
        run = prepared(nlp, m.solver, **opts)
        t_build = time.perf_counter() - t_build
        for start in STARTS:
            res = []
            for p, U in inst:
                U0 = np.zeros_like(U) if start == "zeros" else U
                r = run(nlp.guess_from_controls(U0, p), p)
                res.append((bool(r.success), int(r.iterations), float(r.wall_time), float(r.cost),
                            float(r.max_violation), r.status))
            results[(m.name, start)] = res
        print(f"  {m.name}: built in {t_build:.1f} s", flush=True)
    rows = []
    for start in STARTS:
        best = []
        for s in range(seeds):  # the best feasible cost any method found for instance s
            costs = [v[s][3] for (name, st), v in results.items() if st == start and v[s][4] <= prob.feasibility_tol
                     and np.isfinite(v[s][3])]
            best.append(min(costs) if costs else np.nan)
        for m in methods:
            res = results.get((m.name, start))
            if res is None:
                continue
            succ = np.array([r[0] for r in res])
            gaps = np.array([(r[3] - b) / max(abs(b), 1.0) if r[0] else np.nan for r, b in zip(res, best)])
            rows.append({
                "problem": problem, "horizon": HL, "method": m.name, "start": start, "seeds": seeds,
                "success_rate": float(succ.mean()),
                "iterations_median": float(np.median([r[1] for r in res])),
                "solve_time_median_s": float(np.median([r[2] for r in res])),
                "cost_gap_median": float(np.nanmedian(gaps)) if np.isfinite(gaps).any() else None,
                "cost_gap_max": float(np.nanmax(gaps)) if np.isfinite(gaps).any() else None,
                "statuses": sorted({r[5] for r in res}),
            })
    return rows


def summarise(rows: list[dict]) -> list[dict]:
    """Per problem, horizon and start: the best embedded success rate against constrained/ipopt's."""
    out = []
    keys = sorted({(r["problem"], r["horizon"], r["start"]) for r in rows})
    for problem, HL, start in keys:
        here = [r for r in rows if (r["problem"], r["horizon"], r["start"]) == (problem, HL, start)]
        ipopt = next((r for r in here if r["method"] == "constrained/ipopt"), None)
        emb = [r for r in here if r["method"].startswith("embedded/")]
        best = max(emb, key=lambda r: (r["success_rate"], -r["solve_time_median_s"])) if emb else None
        out.append({"problem": problem, "horizon": HL, "start": start,
                    "best_embedded": best and best["method"], "best_embedded_success_rate": best and best["success_rate"],
                    "ipopt_success_rate": ipopt and ipopt["success_rate"],
                    "embedded_at_least_ipopt": bool(best and ipopt and best["success_rate"] >= ipopt["success_rate"])})
    return out


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", default="furuta,cartpole")
    ap.add_argument("--horizons", default="25,100,200")
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--methods", default=None, help="comma-separated method names (default: all of METHODS)")
    ap.add_argument("--no-jit", action="store_true", help="riccati-newton in CasADi's virtual machine")
    ap.add_argument("--budget", type=int, default=NEWTON_BUDGET,
                    help=f"riccati-newton's max_iter (default {NEWTON_BUDGET}; constrained/ipopt has 3000)")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    if args.seeds < 1:
        raise ValueError("--seeds: need at least 1")
    problems = [s.strip() for s in args.problems.split(",") if s.strip()]
    unknown = [p for p in problems if p not in PROBLEMS]
    if unknown:
        raise ValueError(f"--problems: unknown {unknown}; known: {sorted(PROBLEMS)}")
    if args.budget < 1:
        raise ValueError("--budget: need at least 1 iteration")
    methods = all_methods = methods_with_budget(args.budget)
    if args.methods:
        names = [s.strip() for s in args.methods.split(",") if s.strip()]
        methods = [m for m in all_methods if m.name in names]
        if len(methods) != len(names):
            raise ValueError(f"--methods: known are {[m.name for m in all_methods]}")
    load0 = os.getloadavg()
    print(f"load average at start {load0} on {os.cpu_count()} cores", flush=True)
    rows = []
    for problem in problems:
        for HL in (int(h) for h in args.horizons.split(",") if h.strip()):
            t0 = time.perf_counter()
            print(f"\n{problem} HL = {HL}", flush=True)
            r = run_horizon(problem, HL, args.seeds, methods, not args.no_jit)
            rows += r
            print(f"{'method':58s} {'start':>6s} {'success':>8s} {'iter':>5s} {'t_med ms':>9s} {'gap_med':>8s}  "
                  f"({time.perf_counter() - t0:.0f} s)")
            for x in r:
                gap = x["cost_gap_median"]
                print(f"{x['method']:58s} {x['start']:>6s} {x['success_rate']:8.0%} {x['iterations_median']:5.0f} "
                      f"{x['solve_time_median_s'] * 1e3:9.2f} {gap if gap is not None else float('nan'):8.1e}  "
                      f"{','.join(x['statuses'])}", flush=True)
    summary = summarise(rows)
    print("\nsummary (best embedded success rate vs constrained/ipopt):")
    for s in summary:
        print(f"  {s['problem']} HL {s['horizon']} {s['start']}: {s['best_embedded']} {s['best_embedded_success_rate']:.0%}"
              f" vs ipopt {s['ipopt_success_rate'] if s['ipopt_success_rate'] is None else format(s['ipopt_success_rate'], '.0%')}"
              f" → {'≥' if s['embedded_at_least_ipopt'] else '<'}")
    out = {"rows": rows, "summary": summary, "perturbation": PERTURBATION, "newton_budget": args.budget,
           "cartpole_dt": CARTPOLE_DT, "methods": [dataclasses.asdict(m) for m in methods],
           "machine": wb.machine_info(load0),
           "jit": not args.no_jit}
    if args.json:
        wb.write_json(args.json, out)
        print(f"\nwrote {args.json}")
    return out


if __name__ == "__main__":
    main()
