"""Building a comparison's methods: each formulation's NLP once, each method's prepared solve, and
the JIT decision — on for every method, off for every method, or ``"auto"``.

``jit="auto"`` compiles a method only where its expected solves make up for its compile time:
the method is built in CasADi's virtual machine first and solves the first instance there (its
*probe*, run one method at a time after the builds, from the step's own start, so it *is* the
method's step 0 if it stays in the VM); its n solves would save about n · t_probe · (1 − 1/s), s
the solver's ``jit_speedup`` (how many times faster its compiled build runs, an estimate per
solver class), and each Function of its compiled build is compiled only while its estimated
compile time (:func:`workbench.core.compile.estimate_compile_time`, from the Function's size
before any C is generated) fits in that saving; a library already in the persistent compile
cache is always loaded. A method whose options set ``jit`` itself keeps it. The builds run in
parallel threads, as many as the machine has cores, but build their CasADi expressions one at a
time (CasADi's symbolics are not thread-safe): what overlaps is the compiler, a separate
process, each phase with one progress line; the comparison's timed solves run
afterwards, one method at a time.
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

from workbench.core.compile import SYMBOLIC_LOCK, compile_budget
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
    U (the next warm start), for a comparison timed in C its ((p, w0), result) solves, how it was
    built (``jit``: "compiled …", "vm …" or "own options") and, for a method the auto mode probed
    and kept in the VM, its probe — the solve of step 0, from the same start — as ``first``."""

    method: Method
    nlp: Any
    run: Callable[[np.ndarray, np.ndarray], Any]
    build_time: float
    U: np.ndarray | None = None
    solves: list = field(default_factory=list)
    jit: str = ""
    first: tuple | None = None  # (w0, result) of step 0 when the probe solve is kept as the step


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


def _needs_probe(m: Method, jit) -> bool:
    return jit == AUTO and "jit" in SOLVERS.get(m.solver).options and "jit" not in m.solver_options


def _build_first(m: Method, nlp, nlp_time: float, jit: "bool | str | None") -> Runner:
    """The build every method starts with: its final one (jit forced, its own options, no JIT
    option), or — auto — the VM build its probe runs on."""
    cls = SOLVERS.get(m.solver)
    opts = dict(m.solver_options)
    t0 = time.perf_counter()
    if _needs_probe(m, jit):
        run = prepared(nlp, m.solver, **{**opts, "jit": False})
        return Runner(m, nlp, run, nlp_time + time.perf_counter() - t0, jit="vm")
    if "jit" not in cls.options or jit is None or jit == AUTO:
        with compile_budget() as log:
            run = prepared(nlp, m.solver, **opts)
        how = "no JIT option" if "jit" not in cls.options else _describe(log, "own options: ", bool(opts.get("jit")))
        return Runner(m, nlp, run, nlp_time + time.perf_counter() - t0, jit=how)
    with compile_budget() as log:
        run = prepared(nlp, m.solver, **{**opts, "jit": bool(jit)})
    return Runner(m, nlp, run, nlp_time + time.perf_counter() - t0, jit=_describe(log, jit=bool(jit)))


def _probe(r: Runner, p: np.ndarray, n_steps: int) -> float:
    """Solve the first instance in the VM (the comparison keeps it as its step 0 unless the method is
    then compiled) and return what compiling would save over ``n_steps`` solves."""
    w0 = r.nlp.default_guess(p)
    res = r.run(w0, p)
    r.first = (w0, res)
    saving = n_steps * float(res.wall_time) * (1.0 - 1.0 / float(SOLVERS.get(r.method.solver).jit_speedup))
    r.jit = f"{n_steps} solves of ≈ {res.wall_time:.2g} s in the VM would save ≈ {saving:.2g} s"
    return saving


def _compile_if_it_pays(r: Runner, saving: float) -> None:
    """Auto: the compiled build where it fits in ``saving`` (a cached library always loads)."""
    why = r.jit
    if not math.isfinite(saving) or saving < MIN_SAVING:
        r.jit = f"vm (auto: {why})"
        return
    t0 = time.perf_counter()
    with compile_budget(saving) as log:
        compiled = prepared(r.nlp, r.method.solver, **{**r.method.solver_options, "jit": True})
    r.build_time += time.perf_counter() - t0
    how = _describe(log, jit=True)
    if how.startswith(("compiled", "shared")):
        r.run, r.first = compiled, None  # step 0 is solved again, compiled
        r.jit = f"{how} (auto: {why})"
    else:
        r.jit = f"auto: {how}" if "(" in how else f"{how} (auto: {why})"


def _one_at_a_time(task: Callable[[], Any]) -> Any:
    """``task`` holding the symbolic lock: CasADi's symbolics are not thread-safe; only the compiler
    subprocesses of the builds overlap (:data:`workbench.core.compile.SYMBOLIC_LOCK`)."""
    with SYMBOLIC_LOCK.held():
        return task()


def _parallel(tasks: Sequence[Callable[[], Any]], desc: str, label: Callable[[Any], str], progress: bool) -> list:
    """Run ``tasks`` in threads (as many as there are cores), with one progress line; results in order."""
    out: list[Any] = [None] * len(tasks)
    workers = max(1, min(len(tasks), os.cpu_count() or 1))
    bar = tqdm(total=len(tasks), desc=desc, unit="method", disable=not progress or not tasks)
    with ThreadPoolExecutor(max_workers=workers) as pool:
        futures = {pool.submit(_one_at_a_time, task): i for i, task in enumerate(tasks)}
        for fut in as_completed(futures):
            out[futures[fut]] = fut.result()
            bar.set_postfix_str(label(out[futures[fut]]), refresh=False)
            bar.update()
    bar.close()
    return out


def build_runners(problem, candidates: Sequence[Method], ps: Sequence[np.ndarray], jit: "bool | str | None",
                  progress: bool = True, name: str = "") -> tuple[list[Runner], list[dict[str, str]]]:
    """The runners of the applicable candidates, in their order, and the pairs ruled out (with the
    reason). Every formulation's NLP is built once and shared by its methods (its build time counts
    in each). The builds run in parallel threads; with ``jit="auto"`` the probes then run one at a
    time (so their times are not disturbed by the other builds) and the compiled builds that pay
    in parallel again (see the module docstring)."""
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
    title = f"build {name}".strip()
    runners = _parallel([lambda j=j: _build_first(*j, jit) for j in jobs], title,
                        lambda r: f"{r.method.name}: {r.jit.split(' (')[0]}", progress)
    auto = [r for r in runners if _needs_probe(r.method, jit)]
    savings = [_probe(r, ps[0], len(ps)) for r in auto]
    _parallel([lambda r=r, s=s: _compile_if_it_pays(r, s) or r for r, s in zip(auto, savings)],
              f"{title}: compile where it pays", lambda r: f"{r.method.name}: {r.jit.split(' (')[0]}", progress)
    return runners, skipped
