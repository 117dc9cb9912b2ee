"""Toy sphere-intersection problem, thesis eq. (2.4) with Table 2.1.

minimise  f(x) = A1(x_1n − x1)² + A2(x_2n − x2)⁴ + A3(x_3n − x3)⁶
s.t.      g1 = x1² + x2² + x3² − R² = 0,   g2 = (x1 − 0.5R)² + x2² + x3² − R² = 0,
with x_n = (0.2R, 0.3R, 0.4R), R = 5, A = (1, 2, 3). Solvers start at the unconstrained
minimum x_n, as in §2.1.1. A static problem: "embedded" does not apply.

Experiment ``toy-gram-schmidt`` (§2.1.1), declared below as a
:class:`workbench.ReductionExperiment`: the sequential reduction (two constraints) against the
single G = g1² + g2² and G_β (β = 1.1), Table 2.1 settings, IPOPT's optimum as the reference.
"""
from __future__ import annotations

from dataclasses import dataclass

from workbench import Method, Options, ProblemDefinition, ReductionExperiment, Scenario, StaticProblem, option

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
    gradients: str = option("exact", "exact (CasADi AD) or finite-difference: forward differences of step fd_step, "
                            "the thesis' gradient estimate (Table 2.1 δx, Appendix A)",
                            choices=("exact", "finite-difference"))
    fd_step: float = option(TABLE_2_1["delta_x"], "finite-difference step δx (Table 2.1)", low=0.0, low_open=True)


EXPERIMENTS = [ReductionExperiment(
    "toy-gram-schmidt",
    "§2.1.1: Newton–Raphson projection + Gram–Schmidt reduced gradient, sequential vs single G vs G_β (Table 2.1)",
    options=ToyGramSchmidtOptions, section="§2.1.1", build=build,
    # (label, formulation, its options); the first is the baseline of the time ratios
    variants=(("sequential", "constrained", {}), ("single", "single-constraint", {}),
              ("single-beta-1.1", "single-constraint", {"beta": TABLE_2_1["beta"]})),
    solver_options=RG, settings={**RG, "beta": TABLE_2_1["beta"], "R": TABLE_2_1["R"]},
    thesis={"cost_after_projection": "≈ 140", "cost_final": "≈ 50",
            "time_per_iteration": "single 18–32 µs vs sequential 75–100 µs; G_β considerably costlier"},
    title="Toy problem (2.4): cost and reduced-gradient norm (cf. Figs. 2.1, 2.2, 2.5)")]
