"""Toy sphere-intersection problem, thesis eq. (2.4) with Table 2.1.

minimise  f(x) = A1(x_1n − x1)² + A2(x_2n − x2)⁴ + A3(x_3n − x3)⁶
s.t.      g1 = x1² + x2² + x3² − R² = 0,   g2 = (x1 − 0.5R)² + x2² + x3² − R² = 0,
with x_n = (0.2R, 0.3R, 0.4R), R = 5, A = (1, 2, 3). Solvers start at the unconstrained
minimum x_n, as in §2.1.1. A static problem: "embedded" does not apply.
"""
from __future__ import annotations

from dataclasses import dataclass

from workbench.core.problem import StaticProblem
from workbench.experiments.experiment import Experiment, RunContext, register_experiment
from workbench.experiments.problems import Method, ProblemDefinition, Scenario
from workbench.experiments.options import Options, option
from workbench.experiments.result import ExperimentResult

TABLE_2_1 = {"R": 5.0, "delta_x": 1e-3, "eps": 1e-2, "a1": 0.5, "a2": 1e-3, "A1": 1.0, "A2": 2.0, "A3": 3.0,
             "beta": 1.1}


def build(R: float = TABLE_2_1["R"], A1: float = 1.0, A2: float = 2.0, A3: float = 3.0) -> StaticProblem:
    """The toy problem (2.4); R, A1..A3 are θ parameters of the built NLP."""
    xn = (0.2 * R, 0.3 * R, 0.4 * R)

    def objective(x, th):
        R_, a1, a2, a3 = th[0], th[1], th[2], th[3]
        return (a1 * (0.2 * R_ - x[0]) ** 2 + a2 * (0.3 * R_ - x[1]) ** 4 + a3 * (0.4 * R_ - x[2]) ** 6)

    def constraints(x, th):
        R_ = th[0]
        return [x[0] ** 2 + x[1] ** 2 + x[2] ** 2 - R_**2,
                (x[0] - 0.5 * R_) ** 2 + x[1] ** 2 + x[2] ** 2 - R_**2]

    return StaticProblem("toy", ["x1", "x2", "x3"], objective, constraints, x0=xn,
                         parameters={"R": R, "A1": A1, "A2": A2, "A3": A3},
                         description="sphere intersection, eq. (2.4), Table 2.1")


RG = {"a1": TABLE_2_1["a1"], "a2": TABLE_2_1["a2"], "eps": TABLE_2_1["eps"]}

PROBLEM = ProblemDefinition(
    name="toy",
    description="Toy sphere-intersection problem, eq. (2.4), Table 2.1 (static constrained NLP)",
    scenarios={"default": Scenario("default", "Table 2.1, start at the unconstrained minimum", build)},
    methods=[
        Method("constrained", "ipopt"),
        Method("constrained", "sqp-osqp"),
        Method("constrained", "reduced-gradient", solver_options=RG, label="constrained/reduced-gradient (sequential)"),
        Method("single-constraint", "reduced-gradient", solver_options=RG, label="single-constraint(β=2)/reduced-gradient"),
        Method("single-constraint", "reduced-gradient", {"beta": TABLE_2_1["beta"]}, RG,
               label="single-constraint(β=1.1)/reduced-gradient"),
    ],
)


# ---------------------------------------------------------------------- experiment toy-gram-schmidt
@dataclass(frozen=True, kw_only=True)
class ToyGramSchmidtOptions(Options):
    """§2.1.1: sequential vs single reduction with the Table 2.1 settings."""

    rounds: int = option(5, "repeated solves for the per-iteration timing (median over rounds)", low=1)
    termination: str = option("table-2.1", "table-2.1: the thesis' stopping rule |G| ≤ ε as published (reported as "
                              "not converged where the point is infeasible); kkt: the solver's own test on the true "
                              "reduced gradient and violation", choices=("table-2.1", "kkt"))


def run_toy_gram_schmidt(opts: ToyGramSchmidtOptions, context: RunContext) -> ExperimentResult:
    """§2.1.1: Newton–Raphson to the surface, then the reduced gradient — sequential (two columns)
    vs single G = g1² + g2² vs G_β (β = 1.1), Table 2.1 settings; IPOPT as the reference optimum.

    Writes summary.json, history.csv and Figs. 2.1/2.2/2.6-like plots (cost, reduced-gradient norm,
    individual constraints per iteration). Per-iteration times are medians over ``--rounds``
    solves, all variants alternating in this one process (ratios, not absolute times, are the result).
    """
    import numpy as np
    import pandas as pd

    from workbench.core.formulations import build_nlp
    from workbench.core.solvers import prepared, solve

    rounds = opts.rounds
    prob = build()
    theta = prob.parameter_values()
    reference = solve(build_nlp(prob, "constrained"), "ipopt")
    variants = [("sequential", "constrained", {}), ("single", "single-constraint", {}),
                ("single-beta-1.1", "single-constraint", {"beta": TABLE_2_1["beta"]})]
    settings = {**RG, "preset": "table-2.1"} if opts.termination == "table-2.1" else dict(RG)
    runs = {label: prepared(build_nlp(prob, f, **o), "reduced-gradient", **settings) for label, f, o in variants}
    per_iteration: dict[str, list[float]] = {label: [] for label in runs}
    results = {}
    for _ in range(rounds):
        for label, run in runs.items():
            res = run(prob.x0, theta)
            per_iteration[label].append(float(np.median(res.history["iteration_time"])))
            results[label] = res
    seq_time = float(np.median(per_iteration["sequential"]))
    out = {"experiment": "toy-gram-schmidt", "reference_ipopt": {"cost": reference.cost, "x": reference.x.tolist()},
           "settings": {**RG, "beta": TABLE_2_1["beta"], "R": TABLE_2_1["R"]}, "variants": {}}
    rows = []
    for label, res in results.items():
        t = float(np.median(per_iteration[label]))
        x = res.x
        g = [float(x @ x - prob.parameters["R"] ** 2), float((x[0] - 0.5 * prob.parameters["R"]) ** 2 + x[1] ** 2 + x[2] ** 2
                                                             - prob.parameters["R"] ** 2)]
        out["variants"][label] = {
            "success": res.success, "status": res.status, "cost_after_projection": res.extra["cost_after_projection"],
            "cost_final": res.cost, "cost_gap_to_ipopt": (res.cost - reference.cost) / max(abs(reference.cost), 1.0),
            "max_violation": res.max_violation, "g": g, "iterations": res.iterations,
            "projection_steps": res.extra["projection_steps"], "corrections": res.extra["corrections"],
            "time_per_iteration_median_s": t, "time_per_iteration_ratio_to_sequential": t / seq_time,
            "total_time_s": res.wall_time}
        for k, (c, n) in enumerate(zip(res.history["cost"], res.history["reduced_gradient_norm"])):
            rows.append({"variant": label, "iteration": k, "cost": c, "reduced_gradient_norm": n})
    out["thesis"] = {"cost_after_projection": "≈ 140", "cost_final": "≈ 50",
                     "time_per_iteration": "single 18–32 µs vs sequential 75–100 µs; G_β considerably costlier"}
    history = pd.DataFrame(rows)
    figures = {}
    if context.figures:
        from workbench.report.figures import new_figure
        fig, axes = new_figure(1, 2, figsize=(11, 4))
        for label, d in history.groupby("variant", sort=False):
            axes[0].plot(d["iteration"], d["cost"], label=label)
            axes[1].semilogy(d["iteration"], d["reduced_gradient_norm"], label=label)
        axes[0].axhline(reference.cost, color="k", lw=0.8, ls="--", label="IPOPT optimum")
        axes[0].set_xlabel("reduced-gradient iteration"), axes[0].set_ylabel("f")
        axes[1].set_xlabel("reduced-gradient iteration"), axes[1].set_ylabel("‖reduced gradient‖")
        axes[0].legend(fontsize=8), axes[1].legend(fontsize=8)
        fig.suptitle("Toy problem (2.4): cost and reduced-gradient norm (cf. Figs. 2.1, 2.2, 2.5)")
        fig.tight_layout()
        figures["toy_gram_schmidt"] = fig
    lines = [f"toy-gram-schmidt (§2.1.1, Table 2.1): IPOPT optimum f* = {reference.cost:.6g}"]
    for label, v in out["variants"].items():
        lines.append(f"  {label:16s} f after projection {v['cost_after_projection']:.4g}, final {v['cost_final']:.4g}, "
                     f"max|g| {v['max_violation']:.2g}, {v['time_per_iteration_ratio_to_sequential']:.2f}× the "
                     f"sequential time per iteration, {'converged' if v['success'] else v['status']}")
    lines.append("  thesis: f ≈ 140 after the projection, ≈ 50 at the end")
    return ExperimentResult("experiment", out, {"experiment": "toy-gram-schmidt", "settings": out["settings"],
                                                "rounds": rounds}, figures, {"history.csv": history},
                            experiment="toy-gram-schmidt", options=opts, lines=lines)


register_experiment(Experiment(
    "toy-gram-schmidt",
    "§2.1.1: Newton–Raphson projection + Gram–Schmidt reduced gradient, sequential vs single G vs G_β (Table 2.1)",
    ToyGramSchmidtOptions, run_toy_gram_schmidt, section="§2.1.1"))
