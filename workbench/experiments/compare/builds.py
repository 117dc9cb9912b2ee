"""Building a comparison's methods: each formulation's NLP once, each method's prepared solve, and
the JIT decision — on for every method, off for every method, or ``"auto"``.

``jit="auto"`` compiles a method only where its expected solves make up for its compile time:
the method is built in CasADi's virtual machine first and solves the first instance there (a
*probe*, not counted in the comparison); its n solves would then save about
n · t_probe · (1 − 1/s), with s the solver's ``jit_speedup`` (how many times faster its compiled
build runs, an estimate per solver class), and every Function of its compiled build is compiled
only while its estimated compile time (:func:`workbench.core.compile.estimate_compile_time`) fits
in that saving; a library already in the persistent compile cache is always loaded. A method whose
options set ``jit`` itself keeps it. The methods are built in parallel threads, as many as the
machine has cores (the compiler runs as a separate process, so its builds overlap), with one
progress line; the comparison's timed solves run afterwards, one method at a time.
"""
from __future__ import annotations

import math
import os
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np
from tqdm.auto import tqdm

from workbench.core.compile import compile_budget
from workbench.core.formulations import FORMULATIONS, build_nlp
from workbench.core.solvers import SOLVERS, prepared
from workbench.experiments.problems import Method

__all__ = ["AUTO", "Runner", "build_runners", "check_jit"]

AUTO = "auto"
#: below this saving [s] the auto mode does not even generate C
MIN_SAVING = 0.2


def check_jit(jit: Any) -> "bool | str | None":
    """True, False, None (each method's own options) or "auto"; a ValueError otherwise."""
    if jit is None or isinstance(jit, bool) or jit == AUTO:
        return jit
    raise ValueError(f"jit: expected True, False, 'auto' or None, got {jit!r}")


@dataclass
class Runner:
    """One method ready to solve: its Method, NLP and prepared solve, the build time (its
    formulation's NLP, solver creation, compilation — never a probe or a solve), its last controls
    U (the next warm start), for a comparison timed in C its ((p, w0), result) solves, and how it
    was built (``jit``: "compiled …", "vm …" or "own options")."""

    method: Method
    nlp: Any
    run: Callable[[np.ndarray, np.ndarray], Any]
    build_time: float
    U: np.ndarray | None = None
    solves: list = field(default_factory=list)
    jit: str = ""


def _describe(log: Sequence[Any], prefix: str = "", jit: bool = False) -> str:
    """How a build's Functions were made ("compiled", "cached", "vm: reason"), in a few words."""
    modes = [i.mode for i in log]
    if not modes:  # nothing was made: the Functions came from another method's build on the same NLP
        return f"{prefix}{'shared' if jit else 'vm'}" + (" (the Functions another method on the same NLP built)"
                                                         if jit else "")
    done = [m for m in modes if m != "vm"]
    if done:
        kinds = sorted(set(done))
        return f"{prefix}compiled ({', '.join(kinds)}; {len(done)} of {len(modes)} Functions)"
    reasons = sorted({i.reason for i in log if i.reason})
    return f"{prefix}vm" + (f" ({reasons[0]})" if reasons else "")


def _build_one(m: Method, nlp, nlp_time: float, jit: "bool | str | None", ps: Sequence[np.ndarray],
               n_steps: int) -> Runner:
    cls = SOLVERS.get(m.solver)
    opts = dict(m.solver_options)
    t0 = time.perf_counter()
    if "jit" not in cls.options or jit is None or (jit == AUTO and "jit" in opts):
        with compile_budget() as log:
            run = prepared(nlp, m.solver, **opts)
        how = "no JIT option" if "jit" not in cls.options else _describe(log, "own options: ", bool(opts.get("jit")))
        return Runner(m, nlp, run, nlp_time + time.perf_counter() - t0, jit=how)
    if jit is not AUTO:
        with compile_budget() as log:
            run = prepared(nlp, m.solver, **{**opts, "jit": bool(jit)})
        return Runner(m, nlp, run, nlp_time + time.perf_counter() - t0, jit=_describe(log, jit=bool(jit)))
    vm = prepared(nlp, m.solver, **{**opts, "jit": False})
    built = time.perf_counter() - t0
    probe = vm(nlp.default_guess(ps[0]), ps[0])
    saving = n_steps * float(probe.wall_time) * (1.0 - 1.0 / float(cls.jit_speedup))
    why = f"{n_steps} solves of ≈ {probe.wall_time:.2g} s in the VM would save ≈ {saving:.2g} s"
    if not math.isfinite(saving) or saving < MIN_SAVING:
        return Runner(m, nlp, vm, nlp_time + built, jit=f"vm (auto: {why})")
    t1 = time.perf_counter()
    with compile_budget(saving) as log:
        compiled = prepared(nlp, m.solver, **{**opts, "jit": True})
    built += time.perf_counter() - t1
    how = _describe(log, jit=True)
    if how.startswith(("compiled", "shared")):
        return Runner(m, nlp, compiled, nlp_time + built, jit=f"{how} (auto: {why})")
    return Runner(m, nlp, vm, nlp_time + built, jit=f"{how} (auto: {why})" if "(" not in how else f"auto: {how}")


def build_runners(problem, candidates: Sequence[Method], ps: Sequence[np.ndarray], jit: "bool | str | None",
                  progress: bool = True, name: str = "") -> tuple[list[Runner], list[dict[str, str]]]:
    """The runners of the applicable candidates, in their order, and the pairs ruled out (with the
    reason). Every formulation's NLP is built once and shared by its methods (its build time counts
    in each); the methods are built in parallel (see the module docstring)."""
    skipped, nlps, jobs = [], {}, []
    for m in candidates:
        ok, why = FORMULATIONS.get(m.formulation).applies_to(problem)
        if not ok:
            skipped.append({"method": m.name, "reason": why})
            continue
        key = (m.formulation, tuple(sorted(m.formulation_options.items())))
        if key not in nlps:
            t0 = time.perf_counter()
            nlps[key] = (build_nlp(problem, m.formulation, **m.formulation_options), time.perf_counter() - t0)
        nlp, nlp_time = nlps[key]
        ok, why = SOLVERS.get(m.solver).applies_to(nlp)
        if not ok:
            skipped.append({"method": m.name, "reason": why})
            continue
        jobs.append((m, nlp, nlp_time))
    runners: list[Runner | None] = [None] * len(jobs)
    workers = max(1, min(len(jobs), os.cpu_count() or 1))
    bar = tqdm(total=len(jobs), desc=f"build {name}".strip(), unit="method", disable=not progress or not jobs)
    with ThreadPoolExecutor(max_workers=workers) as pool:
        futures = {pool.submit(_build_one, m, nlp, t, jit, ps, len(ps)): i for i, (m, nlp, t) in enumerate(jobs)}
        for fut in as_completed(futures):
            i = futures[fut]
            runners[i] = fut.result()
            bar.set_postfix_str(f"{runners[i].method.name}: {runners[i].jit.split(' (')[0]}", refresh=False)
            bar.update()
    bar.close()
    return [r for r in runners if r is not None], skipped
