"""Thesis against workbench, claim by claim (``workbench reproduce``).

:func:`reproduce` makes each run the selected claims need once (:data:`~.runs.RUNS`), judges
every claim under each of its readings (:data:`~.claims.CLAIMS`) and returns one row per
reading with the command that reproduces it. Nothing is tabulated by hand: the numbers come
from the runs made now. A row's verdict is its reading's Verdict outcome (:data:`ROW_VERDICT`:
a reading whose runs failed or could not be judged — missing, inconclusive — is a row that
fails, its reason in "ours"); a claim's verdict over its rows is :func:`claim_verdicts`.

Sizes: ``full`` runs the thesis' setups (steps, durations, seeds); ``quick`` shortened runs
(≤ 10 minutes on 2 cores); ``tiny`` the smallest that still exercises every judge (the tests).
"""
from __future__ import annotations

import time
import traceback
from typing import Any, Sequence

from workbench.experiments.result import Result
from workbench.experiments.thesis.claims import CLAIMS, RUNS, SIZES, Claim, Run, claim_outcome
from workbench.experiments.thesis.readings import Reading
from workbench.experiments.verdicts import DEPENDS, FAILS, HOLDS, MISSING, NOT_TESTABLE, Verdict

__all__ = ["Claim", "RUNS", "CLAIMS", "SIZES", "VERDICTS", "ROW_VERDICT", "reproduce", "claim_verdicts", "judge"]

#: a Verdict's outcome → the verdict of its row (the strings of the reproduce JSON); a reading's
#: own row is never DEPENDS (that is a claim's verdict over its rows)
ROW_VERDICT = {HOLDS: "holds", FAILS: "fails", DEPENDS: "depends on reading", MISSING: "fails",
               NOT_TESTABLE: NOT_TESTABLE}
#: the verdicts a row (or a claim over its rows) can have
VERDICTS = tuple(dict.fromkeys(ROW_VERDICT.values()))
MARKS = {HOLDS: "✓", FAILS: "✗", DEPENDS: "~", NOT_TESTABLE: "–"}


def claim_verdicts(rows: Sequence[dict]) -> list[tuple[str, str, str]]:
    """(experiment, claim, verdict over its readings) per claim of ``rows``, in order."""
    groups: dict[tuple[str, str], dict[str, str]] = {}
    for r in rows:
        groups.setdefault((r["experiment"], r["claim"]), {})[r["reading"]] = r["verdict"]
    return [(e, c, claim_outcome(v)) for (e, c), v in groups.items()]


def _run(run: Run, size: str, progress: bool):
    from workbench.experiments.run import run_named_experiment as run_experiment, run_named_study as run_study
    import tempfile

    if run.kind == "study":
        with tempfile.TemporaryDirectory() as tmp:
            return run_study(run.name, out=tmp, progress=False, **run.options(size))
    return run_experiment(run.name, progress=False, figures=False, **run.options(size))


def judge(reading: Reading, results: dict[str, Any], errors: dict[str, str]) -> Verdict:
    """The reading's verdict on its runs' results; missing where a run failed or the judge could
    not read its numbers (the reason says which)."""
    failed = [k for k in reading.runs if k in errors]
    if failed:
        return Verdict.missing(f"run failed: {errors[failed[0]]}")
    try:
        verdict = reading.evaluate({k: results[k] for k in reading.runs})
    except Exception as exc:
        return Verdict.missing(f"could not judge: {type(exc).__name__}: {exc}")
    if not isinstance(verdict, Verdict) or verdict.outcome == DEPENDS:
        raise AssertionError(f"{reading.name}: a reading's verdict must be a Verdict that holds, fails or is not "
                             f"testable as set up, got {verdict!r}")
    return verdict


def reproduce(size: str = "quick", only: Sequence[str] | None = None, progress: bool = True) -> Result:
    """Run what the claims need (each run once) and judge every claim under each reading; see the
    module docstring. only: experiment names (None: all eleven). Returns a Result whose summary
    is ``{"size", "rows": [{"experiment", "claim", "thesis", "ours", "verdict", "reading",
    "command"}]}``, one row per reading (a claim's rows share experiment, claim and thesis)."""
    if size not in SIZES:
        raise ValueError(f"size: expected one of {', '.join(SIZES)}, got {size!r}")
    names = sorted({c.experiment for c in CLAIMS})
    if only is not None:
        only = [only] if isinstance(only, str) else list(only)
        unknown = [n for n in only if n not in names]
        if unknown or not only:
            raise ValueError(f"only: unknown experiment(s) {unknown}; known: {', '.join(names)}")
    claims = [c for c in CLAIMS if only is None or c.experiment in only]
    needed = list(dict.fromkeys(k for c in claims for k in c.runs))
    from workbench.experiments.compare.comparison import machine_info
    machine = machine_info()  # load average at the start: the timing claims are ratios on this machine
    results: dict[str, Any] = {}
    errors: dict[str, str] = {}
    times: dict[str, float] = {}
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=len(needed), desc=f"reproduce ({size})", unit="run")
    for key in needed:
        if bar is not None:
            bar.set_postfix_str(key)
        tic = time.perf_counter()
        try:
            results[key] = _run(RUNS[key], size, progress)
        except Exception as exc:  # a run that raises is a row that fails, with the reason
            errors[key] = f"{type(exc).__name__}: {exc}"
            errors[key + ":traceback"] = traceback.format_exc()
        times[key] = time.perf_counter() - tic
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    rows = []
    for c in claims:
        for reading in c.readings:
            command = " && ".join(RUNS[k].command(size) for k in reading.runs)
            verdict = judge(reading, results, errors)
            rows.append({"experiment": c.experiment, "claim": c.claim, "thesis": c.thesis, "ours": verdict.reason,
                         "verdict": ROW_VERDICT[verdict.outcome], "reading": reading.text(), "command": command})
    per_claim = claim_verdicts(rows)
    counts = {v: sum(pc[2] == v for pc in per_claim) for v in VERDICTS}
    lines = [f"reproduce ({size}): {len(per_claim)} claims ({len(rows)} readings) of "
             f"{len({r['experiment'] for r in rows})} experiments — {counts['holds']} hold, {counts['fails']} fail, "
             f"{counts[DEPENDS]} depend on the reading, {counts[NOT_TESTABLE]} not testable as set up"]
    for name in dict.fromkeys(r["experiment"] for r in rows):
        marks = " ".join(MARKS[v] for e, _, v in per_claim if e == name)
        lines.append(f"  {name:26s} {marks}")
    summary = {"size": size, "rows": rows}
    config = {"size": size, "only": only, "run_times_s": times,
              "runs": {k: {"kind": RUNS[k].kind, "name": RUNS[k].name, "options": RUNS[k].options(size)}
                       for k in needed},
              "errors": {k: v for k, v in errors.items() if not k.endswith(":traceback")},
              "machine": machine}
    return Result("reproduce", summary, config, lines=lines)
