"""A comparison's per-method rows and their text, written once.

:class:`MethodRow` is one method's row of a head-to-head comparison — what
``Comparison.rows`` holds in memory and what ``summary.json`` stores under ``"summary"`` (its
fields are exactly those keys, in that order); the ``--json`` ``"results"`` entries are made
from it (:meth:`MethodRow.result`, keys :data:`RESULT_KEYS`). Everything that turns the rows
into text lives here — the ranking table, the verdict line and the not-applicable lines of the
terminal (``workbench compare``), and the per-method summary table, the speed ratios, the
verdict and the not-applicable list of the report (``report.md``/``report.html``) — so the
terminal and a report regenerated from disk (:func:`rows_of`) say the same thing.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

from workbench.report.document import duration, fmt, speed_ratio, us

__all__ = ["MethodRow", "C_KEYS", "C_NOTE", "RESULT_KEYS", "REFERENCE_METHOD", "rows_of", "ranking_table", "not_applicable",
           "not_applicable_lines", "verdict_line", "tolerance_lines", "headline", "comparison_text",
           "summary_table", "speed_ratios", "failure_lines"]

#: The method every speed-up is stated against.
REFERENCE_METHOD = "constrained/ipopt"

#: The optional keys of a row timed in C (``compare(..., c_timing=True)``).
C_KEYS = ("c_time_median_s", "c_time_p95_s", "c_max_control_difference")

#: The keys of a ``--json`` "results" entry, in their order (a contract: scripts read them).
RESULT_KEYS = ("formulation", "solver", "success_rate", "solve_time_median_s", "solve_time_p95_s",
               "iterations_median", "cost_median", "cost_gap_median", "max_violation", "method",
               "solver_time_median_s", "build_time_s", "gap_reference_relaxed_steps", "failure")


@dataclass
class MethodRow:
    """One method's row of a comparison, over all its replayed steps (times in seconds).

    method: its label ('formulation/solver' unless the problem names it); formulation: the
    NLP's label (with its options, e.g. ``single-constraint(β=2)``); solver: the solver's name;
    success_rate: share of steps the solver reported success (converged and feasible);
    solve_time_median_s / _p95_s / _min_s: the end-to-end solve call; solver_time_median_s: the
    solver's own time where it reports one (else the end-to-end time); iterations_median;
    cost_median (over the steps with a finite cost); cost_gap_median / cost_gap_max:
    (J − J_ref)/max(|J_ref|, 1) against each step's reference, the best cost among the methods
    that succeeded there at a violation ≤ 1e-9 (:mod:`workbench.experiments.compare.records`);
    gap_reference_relaxed_steps: the steps where no successful method was that feasible and the
    reference was the best successful cost instead (the table marks such gaps with †);
    max_violation: the method's own largest true constraint violation; build_time_s: symbolic
    derivation, solver creation and compilation, apart from the solves; max_abs_control_median:
    the median over steps of max |u|; failure: the most common status (with its message) of the
    failed steps and how many, "" when none failed. A number that does not exist (a method
    without a successful step has no gap) is NaN in memory and null in the JSON.

    c_timing: only where the comparison was asked for it (``compare(..., c_timing=True)``), the
    method exported as standalone C and timed in C on the same instances: {"c_time_median_s",
    "c_time_p95_s", "c_max_control_difference"} (None values for a method that cannot be
    exported); None otherwise, and then the row's dicts carry no C keys at all.
    """

    method: str
    formulation: str
    solver: str
    success_rate: float
    solve_time_median_s: float
    solve_time_p95_s: float
    solve_time_min_s: float
    solver_time_median_s: float
    iterations_median: float
    cost_median: float
    cost_gap_median: float
    cost_gap_max: float
    max_violation: float
    build_time_s: float
    max_abs_control_median: float
    c_timing: dict[str, float | None] | None = None
    gap_reference_relaxed_steps: float = 0.0
    failure: str = ""

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "MethodRow":
        """A row from its dict (``summary.json``'s "summary" entries, or a "results" entry): null
        and absent numbers become NaN (folders saved before a field existed lack it); a missing
        method, formulation or solver is a ValueError naming it."""
        missing = [k for k in ("method", "formulation", "solver") if not isinstance(d.get(k), str)]
        if missing:
            raise ValueError(f"comparison row: {', '.join(missing)} missing or not text in {dict(d)!r}")
        values: dict[str, Any] = {}
        if any(k in d for k in C_KEYS):
            values["c_timing"] = {k: None if d.get(k) is None else float(d[k]) for k in C_KEYS}
        for f in dataclasses.fields(cls):
            v = d.get(f.name)
            if f.name == "c_timing":
                continue
            if f.name == "failure":
                values[f.name] = "" if v is None else str(v)
            elif f.name == "gap_reference_relaxed_steps" and v is None:
                values[f.name] = 0.0
            elif f.name in ("method", "formulation", "solver"):
                values[f.name] = v
            else:
                try:
                    values[f.name] = math.nan if v is None else float(v)
                except (TypeError, ValueError):
                    raise ValueError(f"comparison row {d['method']!r}: {f.name} is not a number: {v!r}") from None
        return cls(**values)

    def as_dict(self) -> dict[str, Any]:
        """Every field, in order (``summary.json``'s "summary" entry), the C timing's keys last
        where there is one."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "c_timing"}
        return out | (dict(self.c_timing) if self.c_timing is not None else {})

    def result(self) -> dict[str, Any]:
        """The ``--json`` "results" entry: :data:`RESULT_KEYS`, in that order (then the C times,
        where the comparison measured them)."""
        out = {k: getattr(self, k) for k in RESULT_KEYS}
        if self.c_timing is not None:
            out |= {k: self.c_timing.get(k) for k in ("c_time_median_s", "c_time_p95_s")}
        return out

    @property
    def c_time_median_s(self) -> float | None:
        """The median time per solve measured in C (None: not measured or not exportable)."""
        return None if self.c_timing is None else self.c_timing.get("c_time_median_s")


def rows_of(entries: Sequence[Mapping[str, Any]]) -> list[MethodRow]:
    """Rows from saved dicts (see :meth:`MethodRow.from_dict`)."""
    return [MethodRow.from_dict(e) for e in entries]


# ----------------------------------------------------------------------------- terminal
_COLUMNS = [("method", "{}", 46), ("success", "{:.0%}", 8), ("t_med [µs]", "{:.1f}", 11), ("t_p95 [µs]", "{:.1f}", 11),
            ("iter", "{:.0f}", 6), ("cost_med", "{:.4g}", 11), ("gap_med", "{:.2g}", 9), ("max_viol", "{:.2g}", 9)]


def ranking_table(rows: Sequence[MethodRow]) -> list[str]:
    """The ranking table ``workbench compare`` prints: a header, a rule, one line per method (with
    a ``t_C`` column of the time measured in C where the comparison measured it)."""
    with_c = any(s.c_timing is not None for s in rows)
    columns = _COLUMNS[:4] + [("t_C [µs]", "{:.1f}", 9)] + _COLUMNS[4:] if with_c else _COLUMNS
    head = " ".join(f"{c[0]:>{c[2]}}" if i else f"{c[0]:<{c[2]}}" for i, c in enumerate(columns))
    lines = [head, "-" * len(head)]
    for s in rows:
        vals = [s.method, s.success_rate, s.solve_time_median_s * 1e6, s.solve_time_p95_s * 1e6,
                s.iterations_median, s.cost_median, s.cost_gap_median, s.max_violation]
        if with_c:
            vals.insert(4, None if s.c_time_median_s is None else s.c_time_median_s * 1e6)
        cells = []
        for i, ((title, form, w), v) in enumerate(zip(columns, vals)):
            txt = "—" if v is None or (isinstance(v, float) and not math.isfinite(v)) else form.format(v)
            if title == "gap_med" and s.gap_reference_relaxed_steps and txt != "—":
                txt += "†"
            cells.append(f"{txt:<{w}}" if i == 0 else f"{txt:>{w}}")
        lines.append(" ".join(cells))
    return lines + failure_lines(rows)


def failure_lines(rows: Sequence[MethodRow]) -> list[str]:
    """What went wrong where a method failed (its most common status and message), and the note
    for gaps measured against a relaxed reference."""
    lines = [f"  {s.method}: {s.failure}" for s in rows if s.failure]
    lines = ["failures:", *lines] if lines else []
    if any(s.gap_reference_relaxed_steps for s in rows):
        lines.append("† some steps had no successful method at violation ≤ 1e-9: the gap there is against the best "
                     "successful cost")
    return lines


def not_applicable(skipped: Sequence[Mapping[str, str]]) -> tuple[str, list[str]]:
    """(title, one item per reason) of the pairs ``applies_to`` ruled out (``{"method", "reason"}``
    dicts); a problem without a method list tries every pair, and most fall for one of a few
    reasons. ("", []) when none was ruled out."""
    by_reason: dict[str, list[str]] = {}
    for sk in skipped:
        by_reason.setdefault(sk["reason"], []).append(sk["method"])
    if not by_reason:
        return "", []
    title = f"not applicable ({len(skipped)} {'pair' if len(skipped) == 1 else 'pairs'}):"
    return title, [f"{', '.join(methods)} — {reason}" for reason, methods in by_reason.items()]


def not_applicable_lines(skipped: Sequence[Mapping[str, str]]) -> list[str]:
    """:func:`not_applicable` as terminal lines (the items indented under the title)."""
    title, items = not_applicable(skipped)
    return [title, *(f"  {item}" for item in items)] if items else []


def verdict_line(verdict: Mapping[str, Any] | None, rows: Sequence[MethodRow]) -> str:
    """One line from the summary's ``"verdict"``: the fastest converged method, its speed-up over
    constrained/IPOPT, its cost gap, and the methods that failed ("" without a verdict)."""
    if not verdict:
        return ""
    if verdict["fastest"] is None:
        head = "verdict: no method converged on every step"
    else:
        t = {r.method: r.solve_time_median_s for r in rows}
        ref = t.get(REFERENCE_METHOD)
        if not ref:
            ratio = f"{REFERENCE_METHOD} did not run"
        elif verdict["ratio_vs_constrained_ipopt"] is None:  # a speed-up over a failed reference means nothing
            ratio = f"{REFERENCE_METHOD} did not converge: no speed-up stated"
        else:
            ratio = speed_ratio(t[verdict["fastest"]], ref)
            if ratio not in ("as fast", "n/a"):
                ratio = f"{ratio} than {REFERENCE_METHOD}"
        gap = "n/a" if verdict["cost_gap"] is None else f"{verdict['cost_gap']:.1e}"
        head = (f"verdict: fastest converged method {verdict['fastest']} ({duration(t[verdict['fastest']])} per "
                f"solve, {ratio}, cost gap {gap})")
    failed = f"; failed: {', '.join(verdict['failed'])}" if verdict["failed"] else "; every method converged"
    return head + failed


def tolerance_lines(config: Mapping[str, Any]) -> list[str]:
    """Each method's tolerances and iteration limits (from the comparison's configuration)."""
    lines = [f"tolerances (feasible: max violation <= {config['feasibility_tol']:g}):"]
    for m in config["methods"]:
        tol = {k: v for k, v in m["effective_solver_options"].items()
               if any(t in k for t in ("tol", "eps", "max_iter")) and isinstance(v, (int, float))}
        lines.append(f"  {m['name']}: " + ", ".join(f"{k}={v:g}" for k, v in tol.items()))
    return lines


def headline(config: Mapping[str, Any]) -> str:
    """problem / scenario, steps, how the methods were built (JIT on / off for every method, or
    auto: how many were compiled) and where the compile cache is."""
    jit, cache = config.get("jit"), config.get("compile_cache")
    where = f"; compile cache {cache}" if cache and jit is not False else ""
    base = f"{config['problem']} / {config['scenario']}: {config['steps']} steps"
    if jit == "auto":
        methods = config.get("methods", [])
        compiled = [m for m in methods if str(m.get("jit", "")).startswith("compiled")]
        return base + f", JIT auto ({len(compiled)} of {len(methods)} methods compiled where their solves pay for it{where})"
    return base + f", JIT {'on' if jit else 'off'} for every method" + (f" ({where[2:]})" if where else "")


def comparison_text(config: Mapping[str, Any], rows: Sequence[MethodRow], skipped: Sequence[Mapping[str, str]],
                    verdict: Mapping[str, Any] | None) -> str:
    """What ``workbench compare`` prints: the headline, the ranking, the ruled-out pairs, the verdict."""
    lines = [headline(config), "", *ranking_table(rows), *not_applicable_lines(skipped)]
    line = verdict_line(verdict, rows)
    return "\n".join(lines + ([line] if line else []))


# ----------------------------------------------------------------------------- report
SUMMARY_HEADER = ["method", "success", "median [µs]", "p95 [µs]", "min [µs]", "solver's own median [µs]", "iterations",
                  "cost median", "gap median", "gap max", "max violation", "build [s]"]


#: The report's note under a summary with a C column.
C_NOTE = ("C median: the same method exported as standalone C (workbench export), run on the same instances and warm "
          "starts and timed in C around its entry point — the end-to-end median minus it is the Python-side call "
          "overhead.")


def summary_table(rows: Sequence[MethodRow], own_time: Mapping[str, bool]) -> tuple[list[str], list[list[str]]]:
    """(header, cells) of the report's per-method summary; ``own_time``: method → whether its
    solver reports a time of its own (else that column says so instead of repeating the
    end-to-end time); a "C median" column where the comparison timed the methods in C."""
    with_c = any(s.c_timing is not None for s in rows)
    cells = []
    for s in rows:
        row = [s.method, fmt(s.success_rate, "{:.0%}"), us(s.solve_time_median_s), us(s.solve_time_p95_s),
               us(s.solve_time_min_s), us(s.solver_time_median_s) if own_time.get(s.method, True) else "= end-to-end*"]
        if with_c:
            row.append(us(s.c_time_median_s) if s.c_time_median_s is not None else "not exportable")
        cells.append(row + [fmt(s.iterations_median, "{:.0f}"), fmt(s.cost_median, "{:.6g}"),
                            fmt(s.cost_gap_median, "{:.2g}"), fmt(s.cost_gap_max, "{:.2g}"),
                            fmt(s.max_violation, "{:.2g}"), fmt(s.build_time_s, "{:.2f}")])
    header = SUMMARY_HEADER[:6] + (["C median [µs]"] if with_c else []) + SUMMARY_HEADER[6:]
    return header, cells


def speed_ratios(rows: Sequence[MethodRow]) -> list[str]:
    """"method: 7.04× faster" against constrained/IPOPT's median, one per other method ([] when
    IPOPT did not run or has no positive median)."""
    ref = next((s for s in rows if s.method == REFERENCE_METHOD), None)
    t_ref = ref.solve_time_median_s if ref is not None else math.nan
    if not (math.isfinite(t_ref) and t_ref > 0):
        return []
    return [f"{s.method}: {speed_ratio(s.solve_time_median_s, t_ref)}" for s in rows if s.method != REFERENCE_METHOD]
