"""The reduction variants of one static problem side by side (thesis §2.1.1): Newton–Raphson to
the constraint surface, then the Gram–Schmidt reduced gradient, with the constraints kept
separately (sequential) or folded into one G = Σ g² or G_β — each against a reference solver's
optimum.

A problem file declares a :class:`ReductionExperiment` (its static problem, the variants, the
reduced-gradient settings, the thesis' values); the run solves each variant ``rounds`` times,
all alternating in this one process, and reports per variant the cost after the projection and
at the end, the constraint values, the iterations and the median time per iteration with its
ratio to the first variant's (ratios, not absolute times, are the result). The figure (the
set ``reduction``) is drawn from the history table and the reference optimum.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from workbench.core.problem import StaticProblem
from workbench.experiments.experiment import Experiment, RunContext
from workbench.experiments.problems import Method
from workbench.experiments.result import ExperimentResult

__all__ = ["ReductionExperiment", "run_reduction"]

#: the solver every variant runs (its preset "table-2.1" is the thesis' stopping rule as published)
SOLVER = "reduced-gradient"


@dataclass(frozen=True, kw_only=True)
class ReductionExperiment(Experiment):
    """Reduced-gradient variants of one static problem against a reference optimum.

    build() -> StaticProblem; variants: (label, formulation, formulation options), the first the
    baseline of the time ratios; solver_options: the reduced-gradient settings every variant
    shares; settings: what the summary reports as the settings; thesis: the thesis' values
    (label → text) stored beside ours; reference: the method whose optimum the gaps refer to;
    title: the figure's title. The options class needs ``rounds`` (solves per variant for the
    timing) and ``termination`` ("table-2.1": the solver's preset of that name, the thesis'
    stopping rule; "kkt": the solver's own test); an optional ``gradients`` ("exact" or
    "finite-difference", with ``fd_step``) is handed to the solver.
    """

    build: Callable[[], StaticProblem]
    variants: Sequence[tuple[str, str, Mapping[str, Any]]]
    solver_options: Mapping[str, Any] = field(default_factory=dict)
    settings: Mapping[str, Any] = field(default_factory=dict)
    thesis: Mapping[str, str] = field(default_factory=dict)
    reference: Method = field(default_factory=lambda: Method("constrained", "ipopt"))
    title: str = ""
    run: Callable[[Any, RunContext], Any] = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not self.variants:
            raise ValueError(f"experiment {self.name!r}: variants: at least one (label, formulation, options)")
        object.__setattr__(self, "run", self._run)

    def _run(self, options: Any, context: RunContext) -> ExperimentResult:
        return run_reduction(self, options, context)


def run_reduction(experiment: ReductionExperiment, opts: Any, context: RunContext) -> ExperimentResult:
    """Run ``experiment`` (see the module docstring): summary.json, history.csv and the figure."""
    import casadi as ca
    import pandas as pd

    from workbench.core.formulations import build_nlp
    from workbench.core.solvers import prepared, solve

    name, rounds = experiment.name, opts.rounds
    prob = experiment.build()
    theta = prob.parameter_values()
    ref = experiment.reference
    reference = solve(build_nlp(prob, ref.formulation, **ref.formulation_options), ref.solver, **ref.solver_options)
    settings = {**experiment.solver_options, "preset": "table-2.1"} if opts.termination == "table-2.1" \
        else dict(experiment.solver_options)
    if getattr(opts, "gradients", "exact") != "exact":
        settings.update(gradients=opts.gradients, fd_step=opts.fd_step)
    runs = {label: prepared(build_nlp(prob, f, **o), SOLVER, **settings) for label, f, o in experiment.variants}
    x_sym, theta_sym, _, g_sym = prob.symbols()
    constraints = ca.Function("constraints", [x_sym, theta_sym], [g_sym])
    per_iteration: dict[str, list[float]] = {label: [] for label in runs}
    correction_time: dict[str, list[float]] = {label: [] for label in runs}
    results = {}
    for _ in range(rounds):
        for label, run in runs.items():
            res = run(prob.x0, theta)
            per_iteration[label].append(float(np.median(res.history["iteration_time"])))
            # Figs. 2.4/2.8: the corrections' time, per reduced-gradient iteration of the run
            correction_time[label].append(float(np.sum(res.history["correction_time"]))
                                          / max(len(res.history["iteration_time"]), 1))
            results[label] = res
    baseline = experiment.variants[0][0]
    base_time = float(np.median(per_iteration[baseline]))
    base_corr = float(np.median(correction_time[baseline]))
    out = {"experiment": name, f"reference_{ref.solver}": {"cost": reference.cost, "x": reference.x.tolist()},
           "settings": dict(experiment.settings), "variants": {}}
    rows = []
    for label, res in results.items():
        t = float(np.median(per_iteration[label]))
        tc = float(np.median(correction_time[label]))
        n_it = max(len(res.history["iteration_time"]), 1)
        out["variants"][label] = {
            "success": res.success, "status": res.status, "cost_after_projection": res.extra["cost_after_projection"],
            "cost_final": res.cost, f"cost_gap_to_{ref.solver}": (res.cost - reference.cost) / max(abs(reference.cost), 1.0),
            "max_violation": res.max_violation, "g": np.asarray(constraints(res.x, theta)).ravel().tolist(),
            "iterations": res.iterations, "projection_steps": res.extra["projection_steps"],
            "corrections": res.extra["corrections"], "time_per_iteration_median_s": t,
            f"time_per_iteration_ratio_to_{baseline}": t / base_time, "total_time_s": res.wall_time,
            "corrections_per_iteration": float(np.sum(res.history["corrections"])) / n_it,
            "correction_time_per_iteration_s": tc,
            f"correction_time_ratio_to_{baseline}": tc / base_corr if base_corr > 0 else float("nan"),
            "gradients": res.extra.get("gradients", "exact")}
        for k, (c, n) in enumerate(zip(res.history["cost"], res.history["reduced_gradient_norm"])):
            rows.append({"variant": label, "iteration": k, "cost": c, "reduced_gradient_norm": n})
    out["thesis"] = dict(experiment.thesis)
    out["gradients"] = settings.get("gradients", "exact")
    config = {"experiment": name, "settings": out["settings"], "rounds": rounds, "reference_solver": ref.solver,
              "title": experiment.title}
    return ExperimentResult("experiment", out, config, ("reduction",), {"history.csv": pd.DataFrame(rows)},
                            experiment=name, options=opts,
                            lines=_lines(experiment, out, baseline, ref.solver))


def _lines(experiment: ReductionExperiment, out: dict, baseline: str, solver: str) -> list[str]:
    where = f" ({experiment.section})" if experiment.section else ""
    lines = [f"{experiment.name}{where}: {solver.upper()} optimum f* = {out[f'reference_{solver}']['cost']:.6g}"]
    for label, v in out["variants"].items():
        lines.append(f"  {label:16s} f after projection {v['cost_after_projection']:.4g}, final {v['cost_final']:.4g}, "
                     f"max|g| {v['max_violation']:.2g}, {v[f'time_per_iteration_ratio_to_{baseline}']:.2f}× the "
                     f"{baseline} time per iteration, {v['corrections_per_iteration']:.2f} corrections per iteration, "
                     f"{'converged' if v['success'] else v['status']}")
    if experiment.thesis:
        lines.append("  thesis: " + "; ".join(f"{k.replace('_', ' ')} {v}" for k, v in experiment.thesis.items()))
    return lines
