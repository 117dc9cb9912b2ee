"""Thesis against workbench, claim by claim (``workbench reproduce``).

:func:`reproduce` makes each run the selected claims need once (:data:`~.runs.RUNS`), judges
every claim (:data:`~.claims.CLAIMS`) and returns one row per claim with the command that
reproduces it. Nothing is tabulated by hand: the numbers come from the runs made now. A row's
verdict is its Verdict's outcome (:data:`ROW_VERDICT`: a claim whose runs failed or could not be
judged — inconclusive — is a row that fails, its reason in "ours").

Sizes: ``full`` runs the thesis' setups (steps, durations, seeds); ``quick`` shortened runs
(≤ 10 minutes on 2 cores); ``tiny`` the smallest that still exercises every judge (the tests).
"""
from __future__ import annotations

import time
import traceback
from typing import Any, Sequence

from workbench.experiments.result import Result
from workbench.experiments.thesis.claims import CLAIMS, Claim
from workbench.experiments.thesis.runs import RUNS, SIZES, Run
from workbench.experiments.verdicts import DEPENDS, FAILS, HOLDS, MISSING, NOT_TESTABLE, Verdict

__all__ = ["Claim", "RUNS", "CLAIMS", "SIZES", "VERDICTS", "ROW_VERDICT", "reproduce"]

#: a Verdict's outcome → the verdict of its row (the strings of the reproduce JSON)
ROW_VERDICT = {HOLDS: "holds", FAILS: "fails", DEPENDS: "depends on reading", MISSING: "fails",
               NOT_TESTABLE: NOT_TESTABLE}
#: the verdicts a row can have
VERDICTS = tuple(dict.fromkeys(ROW_VERDICT.values()))


def _run(run: Run, size: str, progress: bool):
    from workbench.experiments.run import run_named_experiment as run_experiment, run_named_study as run_study
    import tempfile

    if run.kind == "study":
        with tempfile.TemporaryDirectory() as tmp:
            return run_study(run.name, out=tmp, progress=False, **run.options(size))
    return run_experiment(run.name, progress=False, figures=False, **run.options(size))


def judge(claim: Claim, results: dict[str, Any], errors: dict[str, str]) -> Verdict:
    """The claim's verdict on its runs' results; missing where a run failed or the judge could not
    read its numbers (the reason says which)."""
    failed = [k for k in claim.runs if k in errors]
    if failed:
        return Verdict.missing(f"run failed: {errors[failed[0]]}")
    try:
        return claim.verdict({k: results[k] for k in claim.runs})
    except Exception as exc:
        return Verdict.missing(f"could not judge: {type(exc).__name__}: {exc}")


def reproduce(size: str = "quick", only: Sequence[str] | None = None, progress: bool = True) -> Result:
    """Run what the claims need (each run once) and judge every claim; see the module docstring.
    only: experiment names (None: all eleven). Returns a Result whose summary is
    ``{"size", "rows": [{"experiment", "claim", "thesis", "ours", "verdict", "reading", "command"}]}``."""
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
        command = " && ".join(RUNS[k].command(size) for k in c.runs)
        verdict = judge(c, results, errors)
        rows.append({"experiment": c.experiment, "claim": c.claim, "thesis": c.thesis, "ours": verdict.reason,
                     "verdict": ROW_VERDICT[verdict.outcome], "reading": verdict.reading, "command": command})
    counts = {v: sum(r["verdict"] == v for r in rows) for v in VERDICTS}
    untestable = f", {counts[NOT_TESTABLE]} not testable as set up" if counts[NOT_TESTABLE] else ""
    lines = [f"reproduce ({size}): {len(rows)} claims of {len({r['experiment'] for r in rows})} experiments — "
             f"{counts['holds']} hold, {counts['fails']} fail, {counts['depends on reading']} depend on the reading"
             + untestable]
    for name in dict.fromkeys(r["experiment"] for r in rows):
        marks = " ".join({"holds": "✓", "fails": "✗", "depends on reading": "~", NOT_TESTABLE: "?"}[r["verdict"]]
                         for r in rows if r["experiment"] == name)
        lines.append(f"  {name:26s} {marks}")
    summary = {"size": size, "rows": rows}
    config = {"size": size, "only": only, "run_times_s": times,
              "runs": {k: {"kind": RUNS[k].kind, "name": RUNS[k].name, "options": RUNS[k].options(size)}
                       for k in needed},
              "errors": {k: v for k, v in errors.items() if not k.endswith(":traceback")},
              "machine": machine}
    return Result("reproduce", summary, config, lines=lines)
