"""4-DOF SCARA robot (q1 prismatic [m], q2..q4 revolute [rad]), eqs. (3.33)–(3.36), Table 3.4
(exact / heavy / approximate), controller Table 3.5; experiment ``scara-heavy-rhc`` (thesis §3.3.2).

Cost (3.31): Φ^q_j = C_qj·|e_j/δ|^(p+1) / (1 + |e_j/Δ|^p) with δ = 1e-5, Δ = 2000δ, p = 1.1,
C_q = (1, 2e6, 1, 1); force penalty Φ^F_j = C_u·max(|F_j| − Δ_u, 0)^p_u with C_u = 1e4,
p_u = 1.5 when ``delta_u`` is given (495 or 500 in the thesis), none (C_u = 0) otherwise.

``scara-heavy-rhc``: embedded-dynamics RHC on the heavy model with the gradient→Newton solver
(α_min = 1e-2, ``alpha_min=0.1``), hypothetical-model mode; the optimized trajectory q^O is
smoothed by the third-order filter (3.32, Λ_filt = 800) and the smoothed (q^Os, q̇^Os, q̈^Os)
is tracked on the exact plant by the abstract-rotation FPI (Algorithm 1; R_a = 1e6, λ_a = 1,
q̈_max,a = 1e4) with a PID kinematic block (Λ = 36, output moderated by q̈_max,k = 1e7) and the
approximate model. Set 1: {Δt = 1e-4, 4000 steps, HL = 12}; set 2: {Δt/2, 8000 steps, HL = 24}.

Readings (the thesis does not give them):
* nominal trajectory: "some sinusoidal motion" — here q^N = (0.05 sin 4t, 0.1 sin 3t, 0.1 sin 4t,
  0.2 sin 5t) [m, rad, rad, rad];
* α_min: in the thesis the stopping limit of the minimum seeking; the core's gradient-newton
  solver uses α_min as the floor of the gradient step and stops on ‖∇J‖∞ ≤ gtol or a tiny Newton
  step — so α_min changes only the gradient phase here (see the report);
* (3.33) is printed with −g(M + m1 + m2 + M_load): the prismatic joint then carries a constant
  load of ≈ 1080 N (heavy model), larger than Δ_u = 495/500, so joint 1 is always in the
  penalized region of the force cost.
* ``nominal="threshold"`` (for the Δ_u claim of §3.3.2 III): the sinusoidal nominal needs
  ≈ 600–1170 N, so a 5 N change of Δ_u cannot matter there. This nominal's heavy-model forces
  peak at 497.5 N (N·m) on every joint, between the two thresholds: joint j gets one rest-to-rest
  force pulse F = c_j·sin(2π(t − t_j)/T) over [t_j, t_j + T] (T = 0.08 s, t_j = 0.02, 0.11, 0.20,
  0.29 s), the motion q̈ = M⁻¹(0)·F of the heavy model's mass matrix at q = 0, and c_j
  (:data:`THRESHOLD_PULSES`) set so that the exact inverse dynamics (3.33)–(3.36) peak at 497.5 ± 0.01
  over the 0.4 s of set 1. Joint 1 falls freely outside its pulse (q̈1 = g of the heavy model),
  the only way (3.33)'s −g·m load lets its force stay below 500 N.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from workbench import (ClosedLoopExperiment, ClosedLoopRun, HorizonProblem, Method, Model, ProblemDefinition, RHCLoop,
                       RHCOptions, Scenario, costs, option)
from workbench.blocks import AbstractRotation, AdaptiveTracker, ComputedTorque, KinematicBlock, Plant, ThirdOrderLowPass

TABLE_3_4 = {
    "M": (10.0, "component's mass [kg]"),
    "m1": (20.0, "component's mass [kg]"),
    "m2": (10.0, "component's mass [kg]"),
    "M_load": (50.0, "load's mass [kg]"),
    "g": (9.81, "gravitational acceleration [m·s⁻²]"),
    "Theta_load": (45.0, "load's inertia moment [kg·m²]"),
    "L1": (2.0, "arm length [m]"),
    "L2": (1.0, "arm length [m]"),
}
HEAVY = {"M": 15.0, "m1": 25.0, "m2": 13.0, "M_load": 55.0, "g": 10.0, "Theta_load": 50.0}
APPROXIMATE = {"M": 12.0, "m1": 21.0, "m2": 12.0, "M_load": 52.0, "g": 9.0, "Theta_load": 42.0}
TABLE_3_5 = {"dt": 1e-4, "Lambda": 36.0, "Lambda_filt": 800.0, "C_q": (1.0, 2e6, 1.0, 1.0), "delta": 1e-5,
             "Delta": 2000 * 1e-5, "C_u": 1e4, "p": 1.1, "p_u": 1.5, "R_a": 1e6, "horizon": 12,
             "qdd_max_a": 1e4, "qdd_max_k": 1e7, "alpha_min": 1e-2, "lambda_a": 1.0}
SETS = {1: {"dt": 1e-4, "steps": 4000, "horizon": 12}, 2: {"dt": 0.5e-4, "steps": 8000, "horizon": 24}}
# the RHC solver of each set: the thesis' GD→Newton for set 1; for set 2 (HL = 24) the Riccati
# recursion, which takes the same exact Newton step in O(HL) where the dense HL = 24 Newton
# cannot be compiled
SET_SOLVERS = {1: "gradient-newton", 2: "riccati-newton"}


def inverse_dynamics(q, qd, qdd, p):
    """(3.33)–(3.36) as printed."""
    M, m1, m2, Ml, g, Th, L1, L2 = (p[k] for k in ("M", "m1", "m2", "M_load", "g", "Theta_load", "L1", "L2"))
    c3, s3 = ca.cos(q[2]), ca.sin(q[2])
    F1 = (m1 + m2 + M + Ml) * qdd[0] - g * (M + m1 + m2 + Ml)
    F2 = ((m1 * L1**2 / 4 + m2 * L1**2 + m2 * L2**2 / 2 + m2 * L1 * L2 * c3 + Ml * (L1**2 + L2**2 + 2 * L1 * L2) + Th) * qdd[1]
          + (m2 * L2**2 / 2 + m2 * L1 * L2 * c3 / 2 + Ml * (L2**2 + L1 * L2 * c3) + Th) * qdd[2] + Th * qdd[3]
          - qd[1] * (m2 * L1 * L2 * s3 + Ml * 2 * L1 * L2 * s3) * qd[2] - qd[2] ** 2 * (m2 * L1 * L2 * s3 + Ml * L1 * L2 * s3))
    F3 = ((m2 * L2**2 / 2 + m2 * L1 * L2 * c3 / 2 + Ml * (L2**2 + L1 * L2 * c3) + Th) * qdd[1]
          + (m2 * L2**2 / 4 + Ml * L2**2 + Th) * qdd[2] + Th * qdd[3] + qd[1] ** 2 * L1 * L2 * s3 * (m2 / 2 + Ml))
    F4 = Th * qdd[1] + Th * qdd[2] + Th * qdd[3]
    return [F1, F2, F3, F4]


def make_model() -> Model:
    """SCARA (3.33)–(3.36) with variants exact / heavy / approximate (Table 3.4)."""
    return Model.from_inverse_dynamics("scara", ["q1", "q2", "q3", "q4"], TABLE_3_4, inverse_dynamics,
                                       controls=["F1", "F2", "F3", "F4"],
                                       variants={"heavy": HEAVY, "approximate": APPROXIMATE})


def nominal(t: float) -> np.ndarray:
    """q^N(t) (a reading: the thesis only says "some sinusoidal motion")."""
    return np.array([0.05 * np.sin(4 * t), 0.1 * np.sin(3 * t), 0.1 * np.sin(4 * t), 0.2 * np.sin(5 * t)])


#: the force pulses of the threshold nominal (module docstring): start t_j [s], length T [s],
#: amplitude c_j [N or N·m], and M⁻¹ of the heavy model at q = 0 (its columns map a pulse to q̈)
THRESHOLD_PULSES = {"start": (0.02, 0.11, 0.20, 0.29), "length": 0.08, "amplitude": (497.5, 479.86, 434.58, 497.5),
                    "peak": 497.5}
_HEAVY_MINV = np.array([[1 / 108.0, 0.0, 0.0, 0.0],
                        [0.0, 0.04970666666666667, -0.15744, 0.10773333333333333],
                        [0.0, -0.15744, 0.51584, -0.3584],
                        [0.0, 0.10773333333333333, -0.3584, 0.27066666666666667]])


def threshold_nominal(t: float) -> np.ndarray:
    """q^N(t) of the threshold nominal: free fall of joint 1 (q1 = g_heavy·t²/2) plus the
    double integral of M⁻¹·(force pulses), see :data:`THRESHOLD_PULSES`."""
    T = THRESHOLD_PULSES["length"]
    q = np.array([0.5 * HEAVY["g"] * t * t, 0.0, 0.0, 0.0])
    for j, (t0, c) in enumerate(zip(THRESHOLD_PULSES["start"], THRESHOLD_PULSES["amplitude"])):
        tau = min(max((t - t0) / T, 0.0), 1.0)
        q = q + _HEAVY_MINV[:, j] * c * (tau - np.sin(2 * np.pi * tau) / (2 * np.pi)) * T * T / (2 * np.pi)
    return q


NOMINALS = {"sinusoid": (nominal, "(0.05 sin 4t, 0.1 sin 3t, 0.1 sin 4t, 0.2 sin 5t)"),
            "threshold": (threshold_nominal, "force pulses peaking at 497.5 on every joint (heavy model)")}


def build(set_id: int = 1, delta_u: float | None = None, horizon: int | None = None, dt: float | None = None,
          variant: str = "heavy", force_limit: float | None = None, reference=nominal) -> HorizonProblem:
    """The §3.3.2 horizon problem: cost (3.31) on the heavy model; ``delta_u`` = Δ_u switches the
    force penalty (C_u = 1e4, p_u = 1.5) on; ``force_limit`` makes |F_j| ≤ limit a hard control
    bound instead (the constraint the penalty stands for)."""
    if set_id not in SETS:
        raise ValueError(f"set: expected 1 or 2, got {set_id!r}")
    s = SETS[set_id]
    c = TABLE_3_5
    model = make_model()

    def state_cost(q, q_ref):
        e = q_ref - q
        return sum(costs.tolerant(e[j], c["delta"], c["Delta"], c["p"], c["C_q"][j]) for j in range(4))

    control_cost = None
    if delta_u is not None:
        def control_cost(u):
            return costs.dead_zone(u, float(delta_u), c["p_u"], c["C_u"])

    bounds = None if force_limit is None else (-float(force_limit), float(force_limit))
    return HorizonProblem(model, horizon or s["horizon"], dt or s["dt"], state_cost, control_cost, variant=variant,
                          reference=reference, control_bounds=bounds,
                          name=f"scara-set{set_id}" + (f"-du{delta_u:g}" if delta_u is not None else "")
                          + (f"-limit{force_limit:g}" if force_limit is not None else ""))


@dataclass(frozen=True, kw_only=True)
class ScaraRHCOptions(RHCOptions):
    """§3.3.2: GD→Newton RHC on the heavy SCARA, third-order smoothing, abstract-rotation FPI tracking."""

    set: int = option(1, "parameter set: 1 {dt 1e-4, 4000 steps, HL 12} or 2 {dt/2, 2× the steps, 2× HL}",
                      choices=(1, 2))
    solver: str | None = option(None, "RHC solver (None: the set's: gradient-newton, the thesis' GD→Newton, for set 1; "
                                "riccati-newton for set 2, whose dense HL = 24 Newton cannot be compiled — the Riccati "
                                "recursion takes the same exact Newton step in O(HL))")
    loop: str = option("auto", "python: the blocks as Python objects; compiled: the whole control cycle as one compiled "
                       "Function (solvers with a whole-solve Function: newton-compiled, riccati-newton); auto: compiled "
                       "where the solver allows it", choices=("python", "compiled", "auto"))
    alpha_min: float = option(TABLE_3_5["alpha_min"], "α_min, Table 3.5's 'stopping limit in minimum seeking' (1e-2; "
                              "1e-1 in §3.3.2 II/III), read as gradient-newton's step_stop, the smallest accepted "
                              "damped Newton step", low=0.0, low_open=True)
    seeking: str = option("armijo", "minimum seeking of gradient-newton: armijo (Newton steps with backtracking, "
                          "converged on its gradient/step tests; α_min then only limits the damped step) or thesis "
                          "(one step factor α kept across iterations, ×1.2 / ÷1.2, stopped when α < α_min — "
                          "Table 3.5's 'stopping limit in minimum seeking')", choices=("armijo", "thesis"))
    gradients: str = option("exact", "derivatives of the RHC cost: exact (CasADi AD) or finite-difference (forward "
                            "differences of step 1e-3, the thesis' estimate; gradient-newton only)",
                            choices=("exact", "finite-difference"))
    delta_u: float | None = option(None, "Δ_u of the force penalty (495 or 500; None: no penalty)", unit="N",
                                   low=0.0)
    nominal: str = option("sinusoid", "nominal trajectory: sinusoid (a reading of 'some sinusoidal motion') or "
                          "threshold (heavy-model forces peaking at 497.5 on every joint, between Δ_u = 495 and 500)",
                          choices=tuple(NOMINALS))
    jit: str = option("auto", "JIT-compile the solver's functions (auto: where the build stays small — gradient-newton "
                      "up to HL = 12, i.e. on for set 1, off for set 2, whose HL = 24 Hessian is ~15 MB of C that gcc "
                      "needs more than ten minutes for)", choices=("auto", "on", "off"),
                      const_flags={"--no-jit": "off"})
    Lambda: float = option(TABLE_3_5["Lambda"], "Λ of the PID kinematic block (Table 3.5)", unit="1/s", low=0.0,
                           low_open=True)
    Lambda_filt: float = option(TABLE_3_5["Lambda_filt"], "Λ_filt of the smoother (3.32)", unit="1/s", low=0.0,
                                low_open=True)
    R_a: float = option(TABLE_3_5["R_a"], "R_a of the abstract rotation (Algorithm 1)", low=0.0, low_open=True)
    lambda_a: float = option(TABLE_3_5["lambda_a"], "λ_a of the abstract rotation (Algorithm 1)")
    start: str = option("rest", "initial state of RHC, plant and smoother: at rest at q^N(0) (the zero initial "
                        "conditions of 3.32) or on the reference with its velocity", choices=("rest", "on-reference"))
    perp: str = option("orthogonal", "reading of A⊥B in Algorithm 1", choices=("orthogonal", "as-printed"))


def make_run(opts: ScaraRHCOptions, adaptive: bool) -> ClosedLoopRun:
    c = TABLE_3_5
    s = SETS[opts.set]
    steps = opts.steps or s["steps"]
    nominal_fn, nominal_text = NOMINALS[opts.nominal]
    problem = build(opts.set, opts.delta_u, reference=nominal_fn)
    model, dt = problem.model, problem.dt
    kin = KinematicBlock(opts.Lambda, dt, 4, "PID", qdd_max=c["qdd_max_k"])
    deformation = AbstractRotation(opts.R_a, opts.lambda_a, qdd_max=c["qdd_max_a"], perp=opts.perp) if adaptive else None
    tracker = AdaptiveTracker(kin, ComputedTorque(model, "approximate"), deformation)
    smoother = ThirdOrderLowPass(opts.Lambda_filt, dt, 4)
    x0 = problem.start_state(0.0, nominal_fn)
    if opts.start == "rest":
        x0[4:] = 0.0
    smoother.initial, smoother.initial_rate = x0[:4].copy(), x0[4:].copy()
    plant = Plant(model, dt, "exact")
    scenario = f"set{opts.set}-alpha_min{opts.alpha_min:g}" + (f"-delta_u{opts.delta_u:g}" if opts.delta_u is not None else "") \
        + ("" if opts.nominal == "sinusoid" else f"-{opts.nominal}")
    # α_min is read as step_stop, an option of gradient-newton (other solvers do not take it), as are
    # seeking and gradients
    controller = RHCLoop(problem, tracker, x0, smoother=smoother, nominal=nominal_fn,
                         solver=opts.solver or SET_SOLVERS[opts.set],
                         solver_defaults={"step_stop": opts.alpha_min,
                                          **({"seeking": opts.seeking} if opts.seeking != "armijo" else {}),
                                          **({"gradients": opts.gradients} if opts.gradients != "exact" else {})},
                         jit={"on": True, "off": False, "auto": "auto"}[opts.jit])
    return ClosedLoopRun(scenario, plant, controller, x0, steps,
                         {"set": s, "nominal": nominal_text})


PROBLEM = ProblemDefinition(
    name="scara",
    description="4-DOF SCARA (3.33)-(3.36), heavy model for the RHC, cost (3.31), set 1: HL 12, dt 1e-4",
    scenarios={
        "default": Scenario("default", "set 1 without force limitation (C_u = 0)", lambda: build(1)),
        "set2": Scenario("set2", "set 2 (dt/2, HL 24) without force limitation", lambda: build(2)),
        "delta-u-495": Scenario("delta-u-495", "set 1 with force penalty Δ_u = 495", lambda: build(1, 495.0)),
        "delta-u-500": Scenario("delta-u-500", "set 1 with force penalty Δ_u = 500", lambda: build(1, 500.0)),
        "limit-500": Scenario("limit-500", "set 1 with |F_j| ≤ Δ_u = 500 as a hard bound (no penalty)",
                              lambda: build(1, force_limit=500.0),
                              notes="Joint 1 carries ≈ 1080 N of load (heavy model), so the bound is active on F1 "
                                    "at every step: the prismatic joint sinks as fast as 500 N allows."),
    },
    methods=[Method("embedded", "gradient-newton", solver_options={"step_stop": 1e-2}, label="embedded/gradient-newton α_min 1e-2"),
             Method("embedded", "gradient-newton", solver_options={"step_stop": 1e-1}, label="embedded/gradient-newton α_min 1e-1"),
             Method("embedded", "ipopt"), Method("constrained", "ipopt"), Method("constrained", "fatrop"),
             Method("embedded", "riccati-newton")],
)

EXPERIMENTS = [ClosedLoopExperiment(
    "scara-heavy-rhc",
    "§3.3.2: heavy-model embedded RHC (GD→Newton), 3rd-order smoothing Λ_filt 800, abstract-rotation FPI tracking "
    "(Table 3.5); set 1|2, alpha_min, delta_u 495|500",
    options=ScaraRHCOptions, section="§3.3.2", make_run=make_run)]
