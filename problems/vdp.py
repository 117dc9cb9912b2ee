"""Modified van der Pol oscillator with quadratic drag, eq. (3.38), Table 3.7, and its
approximate model (3.39); experiment ``vdp-saturation`` (thesis §3.5).

    exact (3.38):        m q̈ = −k q − b (q² − d) q̇ − c sign(q̇) q̇² + Q
    approximate (3.39):  m_a q̈ = −k_a q − b_a q̇ + Q         (m_a = 6, k_a = 200, b_a = 15)

Both are one model with an extra viscous coefficient ``b_v`` (0 in the exact system): the
``approximate`` variant sets m = 6, k = 200, b = 0, c = 0, b_v = 15, so the same symbolic
equations serve plant and controller.

``vdp-saturation``: RFPT-adaptive PID tracking (Λ = 2.5, K_c = 2e3, B_c = −1, A_c = 0.125/K_c,
σ₁ = tanh in (3.14)) with the force limit Q_max = 300 N; the anti-windup scheme of §3.5
(e_int,max = 0.05, q̈_max = 1e3, PID/PD interpolation λ, σ(x) = x/(1 + |x|) in the limits) is on
by default, ``antiwindup=False`` switches it off, ``deformed_state`` names the reading of step 3
("free": the limited q̈̄^Def is only the approximate model's input, as printed; "clip": the
iteration's q̈^Def is also clipped to ±q̈_max while it exceeds it) (the drive then simply saturates at ±Q_max);
``amplitude`` small|big (0.25 / 1.0); ``lugre`` adds LuGre friction (Table 3.8) to the plant
with A_c = 5/K_c; ``limit=False`` removes the force limit.

Reading: the thesis gives no frequency or duration for §3.5; the nominal motion here is
q^N = a·sin(ω t) with ω = 5 rad/s (``omega``) over 10 s (10 000 steps of Δt = 1e-3 s), a
frequency at which the big amplitude needs more than Q_max and the small one does not.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from workbench import ClosedLoopExperiment, ClosedLoopOptions, ClosedLoopRun, Model, option
from workbench.blocks import (DEFORMED_STATES, TABLE_3_8, AdaptiveTracker, AntiWindup, ComputedTorque, KinematicBlock,
                              LuGreFriction, Plant, ReferenceTracking, RFPT)

TABLE_3_7 = {
    "m": (20.0, "mass [kg]"),
    "k": (100.0, "spring stiffness [N/m]"),
    "b": (3.0, "van der Pol damping coefficient [N·s·m⁻³]"),
    "c": (6.0, "turbulent (quadratic) drag coefficient [N·s²·m⁻²]"),
    "d": (0.5, "excitation/damping separator [m²]"),
    "b_v": (0.0, "viscous damping [N·s/m] (0 in the exact model; b_a of the approximate model 3.39)"),
}
APPROXIMATE_3_39 = {"m": 6.0, "k": 200.0, "b": 0.0, "c": 0.0, "b_v": 15.0}
CONTROL_3_5 = {"Lambda": 2.5, "K_c": 2e3, "B_c": -1.0, "A_c_K_c": 0.125, "A_c_K_c_lugre": 5.0, "Q_max": 300.0,
               "e_int_max": 0.05, "qdd_max": 1e3}
AMPLITUDES = {"small": 0.25, "big": 1.0}
OMEGA, DT, STEPS = 5.0, 1e-3, 10000


def inverse_dynamics(q, qd, qdd, p):
    """Q = m q̈ + k q + b (q² − d) q̇ + c sign(q̇) q̇² + b_v q̇  (3.38; 3.39 with b = c = 0)."""
    return [p["m"] * qdd[0] + p["k"] * q[0] + p["b"] * (q[0] ** 2 - p["d"]) * qd[0]
            + p["c"] * ca.sign(qd[0]) * qd[0] ** 2 + p["b_v"] * qd[0]]


def make_model() -> Model:
    """The modified van der Pol oscillator with variants exact (Table 3.7) and approximate (3.39)."""
    return Model.from_inverse_dynamics("vdp-drag", ["q"], TABLE_3_7, inverse_dynamics, controls=["Q"],
                                       variants={"approximate": APPROXIMATE_3_39})


def nominal(amplitude: float, omega: float = OMEGA):
    """(q^N, q̇^N, q̈^N)(t) of q^N = a sin(ω t)."""
    def ref(t: float):
        s, c = np.sin(omega * t), np.cos(omega * t)
        return np.array([amplitude * s]), np.array([amplitude * omega * c]), np.array([-amplitude * omega**2 * s])
    return ref


@dataclass(frozen=True, kw_only=True)
class SaturationOptions(ClosedLoopOptions):
    """§3.5: RFPT-adaptive PID with the force limit and the anti-windup scheme."""

    steps: int = option(STEPS, "number of control steps", low=1)
    amplitude: str = option("big", "nominal amplitude: small (0.25), big (1.0) or a number", unit="m")
    omega: float = option(OMEGA, "nominal frequency ω (a reading)", unit="rad/s", low=0.0)
    dt: float = option(DT, "time step Δt", unit="s", low=0.0, low_open=True)
    antiwindup: bool = option(True, "the §3.5 anti-windup scheme (off: the drive simply saturates at ±Q_max)")
    limit: bool = option(True, "the force limit Q_max (off: no limit at all, Figs. 3.40-3.43)")
    lugre: bool = option(False, "LuGre friction (Table 3.8) in the plant, A_c = 5/K_c")
    Q_max: float = option(CONTROL_3_5["Q_max"], "force limit Q_max", unit="N", low=0.0, low_open=True)
    e_int_max: float = option(CONTROL_3_5["e_int_max"], "integral clamp e_int,max", unit="m·s", low=0.0, low_open=True)
    qdd_max: float = option(CONTROL_3_5["qdd_max"], "deformed-value limit q̈_max", unit="m/s²", low=0.0, low_open=True)
    deformed_state: str = option("free", "§3.5 step 3 reading: free (the limited value is only the model's input, "
                                 "as printed) or clip (the iteration's q̈^Def also clipped to ±q̈_max while above it)",
                                 choices=DEFORMED_STATES)
    Lambda: float = option(CONTROL_3_5["Lambda"], "Λ of the PID kinematic block (3.3)", unit="1/s", low=0.0,
                           low_open=True)
    K_c: float = option(CONTROL_3_5["K_c"], "K_c of the RFPT (3.14)")
    B_c: float = option(CONTROL_3_5["B_c"], "B_c of the RFPT (3.14)")
    A_c: float | None = option(None, "A_c of the RFPT (None: 0.125/K_c, 5/K_c with lugre)")

    def check(self) -> None:
        super().check()
        _amplitude(self.amplitude)
        if self.K_c == 0:
            raise ValueError("K_c: must be non-zero (A_c defaults to a multiple of 1/K_c)")


def _amplitude(value) -> float:
    if str(value) in AMPLITUDES:
        return AMPLITUDES[str(value)]
    try:
        return float(value)
    except ValueError:
        raise ValueError(f"amplitude: expected small, big or a number, got {value!r}") from None


def make_run(opts: SaturationOptions, adaptive: bool) -> ClosedLoopRun:
    model = make_model()
    amp = _amplitude(opts.amplitude)
    ref = nominal(amp, opts.omega)
    A_c = opts.A_c if opts.A_c is not None else (
        (CONTROL_3_5["A_c_K_c_lugre"] if opts.lugre else CONTROL_3_5["A_c_K_c"]) / opts.K_c)
    antiwindup = opts.antiwindup and opts.limit
    aw = AntiWindup(opts.Q_max, opts.qdd_max, opts.e_int_max, sigmoid="algebraic",
                    deformed_state=opts.deformed_state) if antiwindup else None
    kin = KinematicBlock(opts.Lambda, opts.dt, 1, "PID")
    deformation = RFPT(opts.K_c, opts.B_c, A_c, sigmoid="tanh") if adaptive else None
    tracker = AdaptiveTracker(kin, ComputedTorque(model, "approximate"), deformation, aw)
    disturbances = [LuGreFriction.from_table(TABLE_3_8)] if opts.lugre else []
    plant = Plant(model, opts.dt, "exact", disturbances=disturbances,
                  actuator_limit=opts.Q_max if opts.limit else None)
    q0, qd0, _ = ref(0.0)
    x0 = np.concatenate([q0, qd0])
    size = "big" if amp >= 0.5 else "small"
    scenario = f"{size}-amplitude{'-lugre' if opts.lugre else ''}" + (
        "-no-limit" if not opts.limit else ("-antiwindup" if antiwindup else "-no-antiwindup"))
    return ClosedLoopRun(scenario, plant, ReferenceTracking(tracker, ref), x0, opts.steps,
                         {"nominal": f"q^N = {amp:g} sin({opts.omega:g} t)", "A_c": A_c})


EXPERIMENTS = [ClosedLoopExperiment(
    "vdp-saturation",
    "§3.5: RFPT adaptive PID on the modified van der Pol (3.38) with the approximate model (3.39), Q_max = 300, "
    "anti-windup scheme (antiwindup off to see the windup), small/big amplitude, lugre",
    options=SaturationOptions, section="§3.5", make_run=make_run)]
