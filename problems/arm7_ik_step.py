"""One step of the 7-DOF arm's inverse kinematics (:mod:`arm7_ik`) as an optimisation problem of
its own, compared formulation × solver (`workbench compare arm7-ik-step`): the §2.2 reduced-
gradient step (a static NLP: min C(ξ, ξ̇) (§2.2.2) s.t. J(ξ)ξ̇ = ẋ) and one §3.4 RHC horizon
(HL = 3, Δt = 1e-3 s) in its basic and relaxed setting."""
from __future__ import annotations

from functools import partial

from workbench import ProblemDefinition, Scenario

from workbench_problems.arm7_ik import ARM7

PROBLEM = ProblemDefinition(
    name="arm7-ik-step",
    description="One IK step of the redundant 7-DOF arm: the §2.2 reduced-gradient step (static NLP) and one §3.4 "
                "receding-horizon window, formulation × solver",
    scenarios={
        "ik-step": Scenario("ik-step", "one §2.2 step: min C(ξ, ξ̇) (§2.2.2) s.t. J(ξ)ξ̇ = ẋ, at home, simple trajectory",
                            partial(ARM7.step_problem, "simple")),
        "rhc-horizon": Scenario("rhc-horizon", "one §3.4 horizon (HL = 3, Δt = 1e-3) on the fast motion, basic setting",
                                partial(ARM7.horizon_problem, "fast")),
        "rhc-horizon-relaxed": Scenario("rhc-horizon-relaxed", "as rhc-horizon with Δx = 1e-2, Δq̇ = 0.4",
                                        partial(ARM7.horizon_problem, "fast", relaxed=True)),
    },
    default_scenario="ik-step",
)
