"""A benchmark's rows and its text, written once: the terminal (``workbench benchmark``) and the
report regenerated from ``benchmark.json`` say the same thing.

:class:`BenchmarkRow` is one (problem, method) row; its fields are exactly the keys of the
JSON's "rows" entries, in order (a contract: scripts read them). The profile metrics, their
units and the shifts of their geometric means are stated here too.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

from workbench.report.document import duration, fmt

__all__ = ["BenchmarkRow", "ROW_KEYS", "METRICS", "SHIFTS", "FLOORS", "SOLVED_RULE", "PAIRS", "EMBEDDED",
           "rows_from", "solved_table", "ratio_lines", "ratio_words", "verdict_line", "benchmark_text", "value_text"]

#: profile metric (a row field) → (what it is, unit)
METRICS = {"solve_time_median_s": ("solve time (median per problem)", "s"),
           "iterations_median": ("iterations (median per problem)", ""),
           "build_s": ("build time", "s")}
#: σ of the shifted geometric mean (Π(t + σ))^{1/n} − σ, per metric
SHIFTS = {"solve_time_median_s": 1e-6, "iterations_median": 1.0, "build_s": 0.1}
#: values below the floor count as the floor in the ratios (an iteration count of 0 — a warm start already optimal)
FLOORS = {"solve_time_median_s": 1e-9, "iterations_median": 1.0, "build_s": 1e-6}
SOLVED_RULE = ("a method solves a problem when it succeeded on every timed solve of every replayed instance "
               "(success_rate = 1; success = its own stopping test held and the point is feasible, violation ≤ "
               "the problem's feasibility tolerance); a failure, or a method that does not apply to the problem, "
               "has ratio ∞ there")
#: the formulation whose best method each speed ratio takes, and the baselines it is set against
EMBEDDED = "embedded"
PAIRS = ("constrained/fatrop", "constrained/ipopt")


@dataclass
class BenchmarkRow:
    """One method on one problem of a benchmark, over its timed solves (times in seconds).

    problem: the collection's problem name (``problem:scenario@HL…``); method:
    'formulation/solver'; formulation: the NLP's label; solver; success_rate: share of the
    timed solves that succeeded (converged and feasible); solve_time_median_s / _p95_s: the
    end-to-end solve call; iterations_median; cost_gap_median: (J − J_best)/max(|J_best|, 1)
    against the best feasible cost of the same instance (NaN where no method was feasible);
    max_violation: the largest true violation; build_s: symbolic derivation, solver creation
    and compilation; status_counts: status → number of timed solves.
    """

    problem: str
    method: str
    formulation: str
    solver: str
    success_rate: float
    solve_time_median_s: float
    solve_time_p95_s: float
    iterations_median: float
    cost_gap_median: float
    max_violation: float
    build_s: float
    status_counts: dict[str, int]

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "BenchmarkRow":
        missing = [k for k in ROW_KEYS if k not in d]
        if missing:
            raise ValueError(f"benchmark row: missing {', '.join(missing)}")
        values = {k: d[k] for k in ROW_KEYS}
        for k in ROW_KEYS[4:-1]:
            values[k] = math.nan if values[k] is None else float(values[k])
        values["status_counts"] = {str(k): int(v) for k, v in dict(d["status_counts"]).items()}
        return cls(**values)

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @property
    def solved(self) -> bool:
        """The solved rule (:data:`SOLVED_RULE`)."""
        return self.success_rate == 1.0


ROW_KEYS = tuple(f.name for f in dataclasses.fields(BenchmarkRow))


def rows_from(items: Sequence[Mapping[str, Any]]) -> list[BenchmarkRow]:
    return [BenchmarkRow.from_dict(d) for d in items]


def value_text(metric: str, v: float | None) -> str:
    if v is None or not math.isfinite(v):
        return "n/a"
    return duration(v) if METRICS[metric][1] == "s" else f"{v:.3g}"


def solved_table(summary: Mapping[str, Any], kind: str = "all") -> tuple[list[str], list[list[str]]]:
    """Per method: problems solved, ρ(1) of the solve-time profile (share of problems where it was
    the fastest) and the shifted geometric mean of each metric over the problems it solved."""
    counts = summary["solved_counts"][kind]
    n = summary["problem_counts"][kind]
    sgm = summary["shifted_geometric_means"][kind]
    prof = summary["profiles"] if kind == "all" else summary["profiles_by_kind"].get(kind, {})
    header = ["method", f"solved (of {n})", "fastest on (ρ(1))"] + [
        f"sgm {METRICS[m][0].split(' (')[0]} (σ = {value_text(m, SHIFTS[m]) if METRICS[m][1] else f'{SHIFTS[m]:g}'})"
        for m in METRICS]
    order = sorted(counts, key=lambda s: (-counts[s], sgm["solve_time_median_s"].get(s) or math.inf))
    rows = []
    for s in order:
        points = prof.get("solve_time_median_s", {}).get(s, [[1.0, 0.0]])
        rows.append([s, str(counts[s]), fmt(points[0][1], "{:.0%}")] + [value_text(m, sgm[m].get(s)) for m in METRICS])
    return header, rows


def ratio_words(ratio: float) -> str:
    """"12.3× faster than" for a ratio above 1, "3.66× slower than" below (never "0.27× faster")."""
    return f"{ratio:.3g}× faster than" if ratio >= 1 else f"{1 / ratio:.3g}× slower than"


def ratio_lines(summary: Mapping[str, Any]) -> list[str]:
    """One line per speed ratio: problem, faster method, baseline, ratio with its 95 % interval."""
    out = []
    for r in summary.get("speed_ratios", []):
        if r.get("ratio") is None:
            out.append(f"{r['problem']}: {r['faster'] or 'no embedded method'} vs {r['baseline']}: {r['reason']}")
            continue
        out.append(f"{r['problem']}: {r['faster']} {ratio_words(r['ratio'])} {r['baseline']} "
                   f"(ratio {r['ratio']:.3g}, 95 % CI {r['ci95'][0]:.3g}–{r['ci95'][1]:.3g}, {r['instances']} instances)")
    return out


def verdict_line(summary: Mapping[str, Any]) -> str:
    v = summary.get("verdict") or {}
    if not v.get("most_solved"):
        return "verdict: no method solved any problem"
    parts = [f"{', '.join(v['most_solved'])} solved the most problems ({v['solved']} of {v['of']})"]
    if v.get("fastest_most_often"):
        parts.append(f"{', '.join(v['fastest_most_often'])} {'was' if len(v['fastest_most_often']) == 1 else 'were'} "
                     "the fastest on the most problems "
                     f"(ρ(1) = {v['rho_1']:.0%})")
    for pair in v.get("pairs", []):
        parts.append(f"the best embedded method's speed ratio over {pair['baseline']} was {pair['median']:.3g} "
                     f"(median over {pair['problems']} problems, range {pair['low']:.3g}–{pair['high']:.3g})")
    return "verdict: " + "; ".join(parts)


def benchmark_text(summary: Mapping[str, Any]) -> str:
    """The terminal's summary: the solved/shifted-geometric-mean table, the ratios, the verdict."""
    header, rows = solved_table(summary)
    widths = [max(len(str(x)) for x in col) for col in zip(header, *rows)]
    line = lambda cells: "  ".join(str(c).ljust(w) if i == 0 else str(c).rjust(w)  # noqa: E731
                                   for i, (c, w) in enumerate(zip(cells, widths)))
    n = summary["problem_counts"]
    out = [f"benchmark {summary['collection']} ({summary['size']}): {n['all']} problems ({n['horizon']} horizon, "
           f"{n['static']} static), {len(summary['methods'])} methods", "", line(header), "-" * len(line(header))]
    out += [line(r) for r in rows]
    out += ["", f"shifted geometric means over the problems each method solved; {summary['solved_rule']}"]
    ratios = ratio_lines(summary)
    if ratios:
        out += ["", "speed ratios (median over instances, bootstrap 95 % interval):"] + [f"  {r}" for r in ratios]
    noise = summary.get("noise", {})
    if noise.get("max_abs_change") is not None:
        out += ["", f"noise: the same method timed at the start and at the end of each problem changed by "
                    f"{noise['median_abs_change']:.0%} (median) / {noise['max_abs_change']:.0%} (max)"]
    out += ["", verdict_line(summary)]
    return "\n".join(out)
