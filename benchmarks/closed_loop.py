"""Closed-loop real-time factor of the RHC experiments, and where each control cycle's time goes.

Not a test. Run:  python benchmarks/closed_loop.py [--solver newton-compiled] [--json PATH]

Each case runs a named experiment (``workbench simulate NAME``) exactly as the CLI does — same
parser, same defaults, no figures, no saved logs — with the RHC solver chosen here:

* ``furuta-adaptive-rhc`` (4000 steps, dt = 1e-3): C_F = 0 and C_F = 1000;
* ``scara-heavy-rhc`` set 1 (4000 steps, dt = 1e-4): without and with the force limitation
  (Δ_u = 500), once ``problems/scara.py`` provides the experiment.

Real-time factor = simulated time (steps·dt) / wall time of the closed loop
(:attr:`RunLog.wall_time`: the loop only; building the NLP and compiling happen before it and
are reported apart as ``build_time_s``). The first cycle (cold start) is reported apart from
the median cycle.

A second, instrumented run of each case times the parts of every cycle — RHC solve
(``rhc._solve``), the rest of the RHC step (packing p, reference window, warm-start shift,
decode, q̈^O), smoothing, the adaptive tracker (FPI + CTC), the plant step, and the loop itself
(sensor, finiteness checks, logging) — by wrapping those methods with perf_counter timers in
this process only (≈0.3 µs per wrapper; the uninstrumented run is the one that gives the
real-time factor). The shares answer whether the per-cycle work outside
the solver dominates.

Both runs go through the one closed-loop driver :func:`workbench.loop.simulate.simulate`; the
first with the Python stepper (``loop`` = "python"), a third run (``loop`` = "compiled") with
``--loop compiled``, the compiled stepper (:mod:`workbench.loop.steppers`,
:mod:`workbench.loop.compiled`): the whole control cycle — RHC solve, x(2), q̈^O, smoothing,
FPI tracking, CTC — is one compiled call, the reference window slides, the log is preallocated;
Python does the plant step and one row copy. Its breakdown splits the cycle into the compiled
call ("solve" column: solve *and* smoothing and tracking), the plant step and the loop. It is
checked against the Python-stepper run (max |Δq|, |ΔQ|; in a loop that amplifies rounding —
e.g. the C_F = 1000 Furuta run — the step where the two part is reported).

Solvers (``--solvers``, comma-separated; ``NAME+rti`` is NAME with ``rti=True``, the real-time
iteration: one Newton step per cycle from the shifted previous solution) run side by side, each
with both loops; ``--repeats R`` repeats the whole set R times, interleaved, so every row's
real-time factor is a median over R runs made in the same minutes (the load average is
recorded at the start and the end). ``--reference`` adds, for the SCARA set-1 case without force
penalty, the reference design of ``benchmarks/reference_loop.py`` (one compiled Function per
cycle: ONE full Newton step, dense Hessian, the same smoother and tracker; plant and loop in
plain NumPy), measured in the same run: the summary gives the best project loop's real-time
factor over the reference's. Each row also has the tracking errors (RMS q^N − q per joint), so
RTI can be read against the converged solve.

JSON (``--json``): {"runs": [{"scenario", "loop", "solver", "variant", "repeat", "steps",
"wall_time_s", "simulated_time_s", "real_time_factor", "cycle_median_s", "cycle_p95_s",
"first_cycle_s", "solve_median_s", "build_time_s", "rms_error_nominal", ...breakdown...}],
"summary": [{"scenario", "measure", "rows": {variant/loop: median real-time factor}, "best",
"reference_real_time_factor", "best_over_reference", "compiled_over_python": {variant: ratio}}]
(once for the wall-time factor, once for the median cycle's), "machine": {...}}
"""
from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import workbench as wb  # noqa: E402
from reference_loop import errors, reference_row, summarise  # noqa: E402  (benchmarks/ is on sys.path)

#: (label, experiment, extra options of the experiment).
CASES = [
    ("furuta-adaptive-rhc C_F=0", "furuta-adaptive-rhc", {}),
    ("furuta-adaptive-rhc C_F=1000", "furuta-adaptive-rhc", {"penalty": 1000.0}),
    ("scara-heavy-rhc set 1", "scara-heavy-rhc", {"set": 1}),
    ("scara-heavy-rhc set 1, Δu=500", "scara-heavy-rhc", {"set": 1, "delta_u": 500.0}),
]

PARTS = ("solve", "rhc_other", "smoother", "tracker", "controller_other", "plant", "loop")


class _Clock:
    """Per-step accumulators for the instrumented run."""

    def __init__(self) -> None:
        self.t = {k: [] for k in ("solve", "rhc", "smoother", "tracker", "controller", "plant")}

    def wrap(self, obj, attr: str, key: str) -> None:
        if obj is None or not hasattr(obj, attr):
            return
        inner = getattr(obj, attr)
        bucket = self.t[key]
        perf = time.perf_counter

        def timed(*a, **k):
            t0 = perf()
            try:
                return inner(*a, **k)
            finally:
                bucket.append(perf() - t0)
        setattr(obj, attr, timed)


@contextlib.contextmanager
def capture_simulations(instrument: bool = False):
    """Every closed loop the experiment runs (:func:`workbench.observe_closed_loops`, this process
    only) as (RunLog, clock, controller); with ``instrument`` time the parts of every cycle (with
    the compiled stepper only the plant step: the rest is one compiled call)."""
    clocks: list[_Clock | None] = []

    def before(call) -> None:
        clock = _Clock() if instrument else None
        if clock is not None:
            controller = call.controller
            if call.stepper != "compiled":
                rhc = getattr(controller, "rhc", None)
                clock.wrap(rhc, "_solve", "solve")
                clock.wrap(rhc, "step", "rhc")
                clock.wrap(getattr(controller, "smoother", None), "step", "smoother")
                clock.wrap(getattr(controller, "tracker", None), "step", "tracker")
                clock.wrap(controller, "step", "controller")
            clock.wrap(call.plant, "step", "plant")
        clocks.append(clock)

    captured: list[tuple] = []
    with wb.observe_closed_loops(before) as calls:
        yield captured
        captured.extend((call.log, clock, call.controller) for call, clock in zip(calls, clocks))


def _options(experiment: str, extra: dict, solver: str, steps: int | None, solver_options: str | None):
    """The experiment and its typed options for one case (the user's solver, steps, solver options)."""
    exp = wb.list_experiments()[experiment]
    fields = {f.name for f in exp.options.fields()}
    opts = dict(extra)
    if "solver" in fields:
        opts["solver"] = solver
    if steps is not None:
        opts["steps"] = steps
    if solver_options is not None and "solver_options" in fields:
        opts["solver_options"] = json.loads(solver_options)
    if "loop" in fields:  # the row says which stepper ran: never the experiment's "auto" default
        opts.setdefault("loop", "python")
    return exp, exp.options.create(opts)


def _median(values) -> float:
    return float(np.median(values)) if len(values) else float("nan")


def _run_experiment(experiment, extra, solver, steps, solver_options, **capture):
    exp, opts = _options(experiment, extra, solver, steps, solver_options)
    t0 = time.perf_counter()
    with capture_simulations(**capture) as logs, contextlib.redirect_stdout(io.StringIO()):
        wb.run_experiment(exp.name, opts, progress=False, figures=False)
    return logs[-1], time.perf_counter() - t0


def _row(label: str, experiment: str, extra: dict, solver: str, loop: str, log, total: float) -> dict:
    n = log.steps
    cycles = np.asarray(log.step_time, float)
    solve = np.asarray(log.signals.get("solve_time", np.full(n, np.nan)), float)
    wall = float(log.wall_time)
    sim_time = n * float(log.dt)
    warm = cycles[1:] if n > 1 else cycles
    return {
        "scenario": label, "loop": loop, "experiment": experiment, "arguments": extra, "solver": solver,
        "status": log.status, "stop": log.stop,
        "steps": n, "dt": float(log.dt), "wall_time_s": wall, "simulated_time_s": sim_time,
        "real_time_factor": sim_time / wall if wall > 0 else float("nan"),
        "cycle_median_s": _median(warm),
        "cycle_p95_s": float(np.percentile(warm, 95)) if n else float("nan"),
        "cycle_max_s": float(np.max(cycles)) if n else float("nan"),
        "first_cycle_s": float(cycles[0]) if n else float("nan"),
        "real_time_factor_from_median_cycle": float(log.dt) / _median(warm) if n else float("nan"),
        "solve_median_s": _median(solve[1:]),
        "solve_p95_s": float(np.nanpercentile(solve[1:], 95)) if n > 1 else float("nan"),
        "solve_share_of_wall": float(np.nansum(solve) / wall) if wall > 0 else float("nan"),
        "failed_solves": int(np.nansum(log.signals.get("solve_failed", [0]))),
        "not_converged_solves": int(n - np.nansum(log.signals.get("solve_converged", np.ones(n)))),
        "solve_iterations_median": _median(log.signals.get("solve_iterations", [])),
        "build_time_s": total - wall,
        **(errors(log["q"], log["q_nominal"]) if n and "q_nominal" in log.signals else {}),
    }


def run_case(label: str, experiment: str, extra: dict, solver: str, steps: int | None,
             solver_options: str | None, breakdown: bool, compiled: bool) -> list[dict]:
    """The case with the Python stepper (+ an instrumented run for the breakdown) and, where it
    applies, with ``--loop compiled``, with the largest deviation between the two."""
    (log, _, _), total = _run_experiment(experiment, extra, solver, steps, solver_options)
    row = _row(label, experiment, extra, solver, "python", log, total)
    if breakdown:
        (log2, clock, _), _ = _run_experiment(experiment, extra, solver, steps, solver_options, instrument=True)
        row["breakdown_median_s"] = _breakdown(log2, clock)
    rows = [row]
    cextra = {**extra, "loop": "compiled"}
    why = None
    if compiled:
        try:  # the compiled loop says at once (before running) when it does not apply to the case
            (lg, _, _), total = _run_experiment(experiment, cextra, solver, steps, solver_options)
        except ValueError as exc:
            why = str(exc)
    if compiled and why is None:
        lrow = _row(label, experiment, cextra, solver, "compiled", lg, total)
        n = min(lg.steps, log.steps)
        lrow["max_abs_deviation_q_vs_simulate"] = float(np.max(np.abs(lg["q"][:n] - log["q"][:n]))) if n else None
        lrow["max_abs_deviation_force_vs_simulate"] = (
            float(np.max(np.abs(lg["force_applied"][:n] - log["force_applied"][:n]))) if n else None)
        dev = np.max(np.abs(lg["q"][:n] - log["q"][:n]), axis=1) if n else np.zeros(0)
        lrow["first_step_deviation_above_1e-9"] = int(np.argmax(dev > 1e-9)) if np.any(dev > 1e-9) else None
        if breakdown:
            (lg2, clock, _), _ = _run_experiment(experiment, cextra, solver, steps, solver_options, instrument=True)
            lrow["breakdown_median_s"] = _breakdown(lg2, clock, compiled=True)
        rows.append(lrow)
    elif compiled:
        print(f"  ({label}: compiled loop not run — {why})")
    return rows


def _breakdown(log, clock: _Clock, compiled: bool = False) -> dict:
    """Median seconds per cycle of each part (warm cycles k ≥ 1) and the parts' shares of the
    summed cycle time. In the compiled loop "solve" is the logged compiled call (solve,
    smoothing and tracking together) and everything but it and the plant step is "loop"."""
    n = log.steps
    arr = {k: np.asarray(v[:n], float) for k, v in clock.t.items()}

    def col(k):
        a = arr.get(k, np.zeros(0))
        return a if a.size == n else np.zeros(n)
    cycle = np.asarray(log.step_time, float)
    if compiled:
        solve = np.asarray(log["solve_time"], float)
        parts = {"solve": solve, "rhc_other": np.zeros(n), "smoother": np.zeros(n), "tracker": np.zeros(n),
                 "controller_other": np.zeros(n), "plant": col("plant")}
        parts["loop"] = cycle - solve - col("plant")
    else:
        parts = {
            "solve": col("solve"),
            "rhc_other": col("rhc") - col("solve"),
            "smoother": col("smoother"),
            "tracker": col("tracker"),
            "controller_other": col("controller") - col("rhc") - col("smoother") - col("tracker"),
            "plant": col("plant"),
        }
        parts["loop"] = cycle - col("controller") - col("plant")
    sl = slice(1, None) if n > 1 else slice(None)
    med = {k: float(np.median(v[sl])) for k, v in parts.items()}
    total = float(np.sum(cycle[sl]))
    share = {k: float(np.sum(v[sl]) / total) if total > 0 else float("nan") for k, v in parts.items()}
    return {"median_s": med, "share": share, "cycle_median_s": float(np.median(cycle[sl])),
            "outside_solver_share": 1.0 - share["solve"]}


def print_row(r: dict) -> None:
    print(f"\n{r['scenario']} — {r['loop']}  ({r['steps']} steps, dt = {r['dt']:g} s, solver {r['solver']}, "
          f"{r['status']})")
    print(f"  wall {r['wall_time_s']:.3f} s for {r['simulated_time_s']:.3f} s simulated → real-time factor "
          f"{r['real_time_factor']:.2f} (from the median cycle: {r['real_time_factor_from_median_cycle']:.2f})")
    print(f"  cycle median {r['cycle_median_s'] * 1e6:.1f} µs, p95 {r['cycle_p95_s'] * 1e6:.1f} µs, max "
          f"{r['cycle_max_s'] * 1e6:.1f} µs, first (cold) {r['first_cycle_s'] * 1e6:.1f} µs; build/compile "
          f"{r['build_time_s']:.2f} s (not in the loop)")
    print(f"  RHC solve median {r['solve_median_s'] * 1e6:.1f} µs (p95 {r['solve_p95_s'] * 1e6:.1f}), "
          f"{r['solve_share_of_wall']:.0%} of the wall time; failed {r['failed_solves']}, "
          f"not converged {r['not_converged_solves']}, iterations median {r['solve_iterations_median']:.0f}")
    b = r.get("breakdown_median_s")
    if b:
        print("  per-cycle breakdown (instrumented run; median µs / share of cycle time):")
        for k in PARTS:
            print(f"    {k:17s} {b['median_s'][k] * 1e6:8.1f} µs  {b['share'][k]:6.1%}")
        print(f"    outside the solver: {b['outside_solver_share']:.0%} of the cycle time")
    if "max_abs_deviation_q_vs_simulate" in r:
        first = r["first_step_deviation_above_1e-9"]
        print(f"  same run as the Python stepper: max |Δq| = {r['max_abs_deviation_q_vs_simulate']:.2e}, "
              f"max |ΔQ| = {r['max_abs_deviation_force_vs_simulate']:.2e}"
              + (f" (|Δq| > 1e-9 from step {first} on: rounding differences grow where the loop is sensitive)"
                 if first is not None else ""))


#: the case the reference loop runs beside the project's (SCARA set 1, no force penalty)
REFERENCE_CASE = "scara-heavy-rhc set 1"


def solver_variants(solvers: str, solver_options: str | None) -> list[tuple[str, str, str]]:
    """(label, solver, solver-options JSON) per ``--solvers`` item; ``NAME+rti`` adds rti=True."""
    base = json.loads(solver_options) if solver_options is not None else {}
    out = []
    for item in (x.strip() for x in solvers.split(",") if x.strip()):
        solver, _, tag = item.partition("+")
        if tag not in ("", "rti"):
            raise ValueError(f"--solvers: {item!r}: the only suffix is '+rti'")
        opts = {**base, **({"rti": True} if tag == "rti" else {})}
        out.append((item, solver, json.dumps(opts) if opts else None))
    return out


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--solver", default="newton-compiled", help="RHC solver of every case (default newton-compiled)")
    ap.add_argument("--solvers", default=None, help="comma-separated solvers side by side, NAME+rti for rti=True "
                                                    "(default: --solver)")
    ap.add_argument("--solver-options", default=None, help="JSON dict passed to the experiments' --solver-options")
    ap.add_argument("--steps", type=int, default=None, help="override the experiments' step counts (default: theirs)")
    ap.add_argument("--repeats", type=int, default=1, help="run the whole set this many times, interleaved")
    ap.add_argument("--reference", action="store_true", help=f"run the reference loop beside {REFERENCE_CASE!r}")
    ap.add_argument("--cases", default=None, help="comma-separated experiment names to run (default: all present)")
    ap.add_argument("--only", default=None, help="run only the cases whose label contains this text")
    ap.add_argument("--exact", action="store_true", help="--only matches the whole label")
    ap.add_argument("--no-breakdown", action="store_true", help="skip the instrumented second run")
    ap.add_argument("--no-compiled", action="store_true", help="skip the --loop compiled run")
    ap.add_argument("--json", default=None, help="write the runs as JSON here")
    args = ap.parse_args(argv)
    if args.solver_options is not None:
        json.loads(args.solver_options)  # fail early on bad JSON
    if args.repeats < 1:
        raise ValueError("--repeats: must be >= 1")
    variants = solver_variants(args.solvers or args.solver, args.solver_options)
    present = set(wb.list_experiments())
    wanted = set(c.strip() for c in args.cases.split(",")) if args.cases else None
    load0 = os.getloadavg()
    print(f"load average at start {load0} on {os.cpu_count()} cores")
    runs, cycles = [], {}
    cases = [c for c in CASES if not ((wanted is not None and c[1] not in wanted) or
                                      (args.only and (args.only != c[0] if args.exact else args.only not in c[0])))]
    for rep in range(args.repeats):
        for label, experiment, extra in cases:
            if experiment not in present:
                print(f"\n{label}: experiment {experiment!r} not present — skipped")
                continue
            for name, solver, sopts in variants:
                try:
                    rows = run_case(label, experiment, extra, solver, args.steps, sopts,
                                    not args.no_breakdown and rep == 0, not args.no_compiled)
                except ValueError as exc:  # the experiment's options rejected the case: say so, go on
                    print(f"\n{label}: options {extra} rejected by {experiment} ({exc}) — skipped")
                    continue
                for row in rows:
                    row.update(variant=name, repeat=rep, load_average=list(os.getloadavg()))
                    print_row(row)
                runs.extend(rows)
            if args.reference and label == REFERENCE_CASE:
                jit = json.loads(args.solver_options or "{}").get("jit", True)
                exp, opts = _options(experiment, extra, "newton-compiled", args.steps, None)
                # the controller the experiment builds from its run's declaration (one cheap cycle)
                (_, _, built), _ = _run_experiment(experiment, extra, "riccati-newton", 1, '{"jit": false}')
                row = reference_row(label, exp, opts, extra, cycles, bool(jit), built)
                row.update(repeat=rep, load_average=list(os.getloadavg()))
                print(f"\n{label} — reference loop (one full Newton step per cycle): real-time factor "
                      f"{row['real_time_factor']:.2f}, RMS q^N − q {np.round(row['rms_error_nominal'], 6).tolist()}")
                runs.append(row)
    summary = summarise(runs) + summarise(runs, "real_time_factor_from_median_cycle")
    for sm in summary:
        print(f"\nsummary ({'wall-time' if sm['measure'] == 'real_time_factor' else 'median-cycle'} real-time "
              "factor, median over the repeats):")
        rows = ", ".join(f"{k} {v:.2f}" for k, v in sm["rows"].items())
        ref = sm["reference_real_time_factor"]
        print(f"  {sm['scenario']}: {rows}" + (f"; reference {ref:.2f}, best {sm['best']} at "
                                               f"{sm['best_over_reference']:.2f}× the reference" if ref else ""))
        for v, ratio in sm["compiled_over_python"].items():
            print(f"    {v}: compiled loop {ratio:.2f}× the Python loop's real-time factor")
    out = {"runs": runs, "summary": summary,
           "machine": wb.machine_info(load0)}
    if args.json:
        wb.write_json(args.json, out)
        print(f"\nwrote {args.json}")
    return out


if __name__ == "__main__":
    main()
