"""From the stored runs of a benchmark (one record per problem, :mod:`.protocol`) to its summary:
the (problem, method) rows, the performance profiles over all problems and per kind, the solved
counts and shifted geometric means, the speed ratios with their bootstrap intervals, the noise
estimate and the verdict. Everything here is a function of the records alone, so a resumed run
(records read back from ``runs/``) gives the same summary as an uninterrupted one.
"""
from __future__ import annotations

import math
from collections import Counter
from typing import Any, Mapping, Sequence

import numpy as np
import pandas as pd

from workbench.experiments.compare.comparison import FEASIBILITY_TOL
from workbench.experiments.compare.profiles import bootstrap_ratio, performance_profile, shifted_geometric_mean
from workbench.report.benchmark_text import EMBEDDED, FLOORS, METRICS, PAIRS, SHIFTS, SOLVED_RULE, BenchmarkRow

__all__ = ["solves_frame", "benchmark_rows", "profiles_of", "speed_ratios", "noise_estimate", "summarise_benchmark",
           "KINDS"]

KINDS = ("horizon", "static")


def solves_frame(name: str, record: Mapping[str, Any]) -> pd.DataFrame:
    """Every solve of one problem's record as a DataFrame (with the problem's name)."""
    df = pd.DataFrame(record["records"])
    df.insert(0, "problem", name)
    return df


def _gaps(timed: pd.DataFrame, tol: float) -> pd.Series:
    """(J − J_best)/max(|J_best|, 1) against the lowest feasible cost of the same (round, instance)."""
    feasible = (timed["max_violation"] <= tol) & np.isfinite(timed["cost"].astype(float))
    best = timed[feasible].groupby(["round", "instance"])["cost"].min()
    jb = pd.Series([best.get((r, i), np.nan) for r, i in zip(timed["round"], timed["instance"])], index=timed.index)
    return (timed["cost"] - jb) / np.maximum(np.abs(jb), 1.0)


def _stat(values: pd.Series, how: str) -> float:
    v = values.astype(float)
    v = v[np.isfinite(v)]
    if not len(v):
        return math.nan
    return float({"median": v.median, "max": v.max}[how]()) if how != "p95" else float(v.quantile(0.95))


def benchmark_rows(name: str, record: Mapping[str, Any], tol: float = FEASIBILITY_TOL) -> list[BenchmarkRow]:
    """One row per method that ran on the problem, from its timed solves."""
    df = solves_frame(name, record)
    timed = df[df["phase"] == "timed"].copy()
    timed["cost_gap"] = _gaps(timed, tol) if len(timed) else []
    rows = []
    for m in record["methods"]:
        d = timed[timed["method"] == m["method"]]
        rows.append(BenchmarkRow(
            problem=name, method=m["method"], formulation=m.get("formulation_label", m["formulation"]),
            solver=m["solver"], success_rate=float(d["success"].astype(bool).mean()) if len(d) else 0.0,
            solve_time_median_s=_stat(d["wall_time_s"], "median"), solve_time_p95_s=_stat(d["wall_time_s"], "p95"),
            iterations_median=_stat(d["iterations"], "median"), cost_gap_median=_stat(d["cost_gap"], "median"),
            max_violation=_stat(d["max_violation"], "max"), build_s=float(m["build_s"]),
            status_counts=dict(sorted(Counter(map(str, d["status"])).items()))))
    return rows


def _values(rows: Sequence[BenchmarkRow], metric: str) -> dict[str, dict[str, float | None]]:
    """values[problem][method] = the row's metric where the method solved the problem."""
    out: dict[str, dict[str, float | None]] = {}
    for r in rows:
        out.setdefault(r.problem, {})[r.method] = getattr(r, metric) if r.solved else None
    return out


def profiles_of(rows: Sequence[BenchmarkRow], problems: Sequence[str], methods: Sequence[str]) -> dict[str, Any]:
    """{metric: {method: [[τ, ρ], …]}} over ``problems`` for every metric of :data:`METRICS`."""
    return {metric: performance_profile(_values(rows, metric), problems, methods, FLOORS[metric]) for metric in METRICS}


def _per_instance(df: pd.DataFrame, method: str) -> pd.Series:
    """The timed solve time of each instance (median over the rounds) of one method."""
    d = df[(df["phase"] == "timed") & (df["method"] == method)]
    return d.groupby("instance")["wall_time_s"].median()


def speed_ratios(problems: Sequence[Mapping[str, Any]], rows: Sequence[BenchmarkRow], frames: Mapping[str, pd.DataFrame],
                 resamples: int, seed: int = 0) -> list[dict[str, Any]]:
    """For every horizon problem and baseline of :data:`PAIRS`: the fastest embedded method that
    solved it against the baseline, median(baseline)/median(embedded) over the per-instance
    times with a bootstrap 95 % interval (instances resampled, pairs kept); a reason instead
    where either did not solve the problem."""
    by = {(r.problem, r.method): r for r in rows}
    out = []
    for p in problems:
        if p["kind"] != "horizon":
            continue
        name = p["name"]
        solved = [r for r in rows if r.problem == name and r.solved and r.method.split("/")[0] == EMBEDDED]
        best = min(solved, key=lambda r: r.solve_time_median_s) if solved else None
        for baseline in PAIRS:
            entry = {"problem": name, "faster": best.method if best else None, "baseline": baseline, "ratio": None,
                     "ci95": None, "instances": 0, "resamples": resamples}
            base = by.get((name, baseline))
            if best is None:
                entry["reason"] = "no embedded method solved it"
            elif base is None:
                entry["reason"] = f"{baseline} did not run (not applicable or not selected)"
            elif not base.solved:
                entry["reason"] = f"{baseline} did not solve it (success {base.success_rate:.0%})"
            else:
                a, b = _per_instance(frames[name], baseline), _per_instance(frames[name], best.method)
                common = a.index.intersection(b.index)
                ratio, lo, hi = bootstrap_ratio(a[common].to_numpy(), b[common].to_numpy(), resamples, seed=seed)
                entry.update(ratio=ratio, ci95=[lo, hi], instances=int(len(common)))
            out.append(entry)
    return out


def noise_estimate(names: Sequence[str], frames: Mapping[str, pd.DataFrame], methods: Mapping[str, str | None]) -> dict:
    """Per problem: the noise method's median time at the start and at the end and their ratio
    (drift); over the problems, the median and the largest |drift − 1|."""
    per = []
    for name in names:
        df = frames[name]
        start = df[df["phase"] == "noise-start"]["wall_time_s"].astype(float)
        end = df[df["phase"] == "noise-end"]["wall_time_s"].astype(float)
        if not (len(start) and len(end)):
            continue
        s, e = float(start.median()), float(end.median())  # NaN where the method hit its time limit
        per.append({"problem": name, "method": methods.get(name), "start_median_s": s, "end_median_s": e,
                    "drift": e / s if s > 0 and math.isfinite(e) else math.nan})
    changes = [abs(p["drift"] - 1.0) for p in per if math.isfinite(p["drift"])]
    return {"per_problem": per, "median_abs_change": float(np.median(changes)) if changes else None,
            "max_abs_change": float(max(changes)) if changes else None,
            "rule": "the noise method (constrained/ipopt where it applies, else the first method) timed over the "
                    "same instances before the first and after the last timed round; drift = end median / start median"}


def _verdict(summary: dict[str, Any]) -> dict[str, Any]:
    counts, n = summary["solved_counts"]["all"], summary["problem_counts"]["all"]
    if not counts or max(counts.values(), default=0) == 0:
        return {"most_solved": [], "solved": 0, "of": n}
    top = max(counts.values())
    prof = summary["profiles"]["solve_time_median_s"]
    rho1 = {s: pts[0][1] for s, pts in prof.items()}
    best_rho = max(rho1.values())
    out = {"most_solved": [s for s, c in counts.items() if c == top], "solved": top, "of": n,
           "fastest_most_often": [s for s, r in rho1.items() if r == best_rho] if best_rho > 0 else [],
           "rho_1": best_rho, "pairs": []}
    for baseline in PAIRS:
        ratios = [r["ratio"] for r in summary["speed_ratios"] if r["baseline"] == baseline and r["ratio"] is not None]
        if ratios:
            out["pairs"].append({"baseline": baseline, "problems": len(ratios), "median": float(np.median(ratios)),
                                 "low": float(min(ratios)), "high": float(max(ratios))})
    return out


def summarise_benchmark(problems: Sequence[Mapping[str, Any]], records: Mapping[str, Mapping[str, Any]],
                        resamples: int) -> dict[str, Any]:
    """The summary's computed part from the problems (name, kind, …, in collection order) and
    their stored records (name → record with status "ok")."""
    frames = {p["name"]: solves_frame(p["name"], records[p["name"]]) for p in problems}
    rows = [row for p in problems for row in benchmark_rows(p["name"], records[p["name"]])]
    methods = list(dict.fromkeys(r.method for r in rows))
    names = [p["name"] for p in problems]
    kinds = {k: [p["name"] for p in problems if p["kind"] == k] for k in KINDS}
    out: dict[str, Any] = {"methods": methods, "rows": [r.as_dict() for r in rows], "solved_rule": SOLVED_RULE,
                           "profiles": profiles_of(rows, names, methods), "profiles_by_kind": {},
                           "problem_counts": {"all": len(names), **{k: len(v) for k, v in kinds.items()}},
                           "solved_counts": {}, "shifted_geometric_means": {"shift": dict(SHIFTS),
                                                                            "over": "the problems each method solved"}}
    for kind, (subset, ran) in {"all": (names, methods), **{
            k: (v, list(dict.fromkeys(r.method for r in rows if r.problem in v))) for k, v in kinds.items()}}.items():
        if kind != "all" and subset:
            out["profiles_by_kind"][kind] = profiles_of(rows, subset, ran)
        sub = [r for r in rows if r.problem in subset]
        out["solved_counts"][kind] = {s: sum(r.solved for r in sub if r.method == s) for s in ran}
        out["shifted_geometric_means"][kind] = {
            metric: {s: shifted_geometric_mean([getattr(r, metric) for r in sub if r.method == s and r.solved],
                                               SHIFTS[metric]) for s in ran} for metric in METRICS}
    out["speed_ratios"] = speed_ratios(problems, rows, frames, resamples)
    out["noise"] = noise_estimate(names, frames, {p["name"]: records[p["name"]].get("noise_method") for p in problems})
    out["verdict"] = _verdict(out)
    return out
