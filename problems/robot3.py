"""3-DOF robot arm of thesis §5.2.1, eqs. (5.6)–(5.8), with the parameters of Table 5.1.

Experiment ``robot3-pso-offline`` (§5.2): the abstract-rotation FPI controller (Algorithm 1)
tracks a teaching trajectory with the *approximate* model of Table 5.1; the thesis' PSO (5.2)
identifies (Θ1, L2, L3, m2, m3) from the log; the identified model then serves a
non-adaptive CTC and an adaptive (FPI) CTC on the same trajectory.

Readings of (5.6)–(5.8)
-----------------------
As printed, every L2·L3 cross term carries half the coefficient of the textbook uniform-rod
arm (H11: 0.5·m3·L2·L3·c23·c2, H22: 0.5·m3·L3·L2·c3, H23: 0.25·m3·L3·L2·c3, and the Coriolis /
centrifugal terms accordingly). The printed equations are nevertheless *self-consistent*: the
velocity terms are exactly the Christoffel terms of the printed H, so they are the
Lagrange equations of a valid kinetic energy. ``reading="as-printed"`` (default) keeps them;
``reading="textbook"`` doubles every L2·L3 cross term (uniform rods, centre of mass at L/2).
Gravity terms are the same in both readings.

Where the thesis is silent (named readings, selectable in the experiment)
------------------------------------------------------------------------
* The teaching trajectory is shown only in figures. Default ``teaching``: per joint a sum of
  two sines with incommensurate frequencies, so that the phase space of each joint is visited
  "more or less well balanced" (§5.2.3 I), see :func:`teaching_trajectory`.
* Kinematic block: PID (3.3) with Λ = 6 s⁻¹ (the value of §5.1; none is given for §5.2).
* Algorithm 1: R_a, λ_a, q̈_max are not given in §5.2; the values of Table 3.5 (the thesis'
  other use of Algorithm 1) are taken: R_a = 1e6, λ_a = 1, q̈_max = 1e4; ε and the A⊥B
  reading are the control package's defaults (1e-10, orthogonal component).
* Every run starts on the nominal trajectory (``--start rest`` selectable), lasts 10 s, and
  the error ranges are over the whole run.
* PSO: search box [0.5, 2]× the approximate model (``IDENTIFICATION``), the Fig. 5.23 vertex
  initialisation with relative half-widths uniform in (0, 0.5), 2000 iterations on 500
  evenly spaced log samples, c4 = 2 — see :mod:`workbench.blocks.identification.offline`
  (the experiment kind: :class:`workbench.OfflinePSOExperiment`).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import casadi as ca
import numpy as np

from workbench import Identifiable, Model, OfflinePSOExperiment, OfflineSystem, Options, option
from workbench.blocks import AbstractRotation

# Table 5.1: exact model and the approximate model of the adaptive controller.
TABLE_5_1 = {
    "Theta1": (50.0, "1st link's inertia moment [kg·m²]"),
    "m2": (10.0, "2nd link mass [kg]"),
    "m3": (20.0, "3rd link mass [kg]"),
    "L2": (2.0, "2nd link length [m]"),
    "L3": (1.0, "3rd link length [m]"),
    "g": (9.81, "gravitational acceleration [m·s⁻²]"),
}
APPROXIMATE_5_1 = {"Theta1": 55.0, "m2": 8.0, "m3": 18.0, "L2": 2.0, "L3": 1.0, "g": 9.81}
# §5.2.2: the five identified parameters, in the thesis' order.
IDENTIFIED = ("Theta1", "L2", "L3", "m2", "m3")
READINGS = ("as-printed", "textbook")

# Identification defaults read by workbench.blocks.identification and `workbench identify robot3`.
IDENTIFICATION = {
    "aliases": ("robot3",),
    "identified": IDENTIFIED,
    "initial_variant": "approximate",
    # Reading (thesis silent): box of admissible values, factors of the approximate model.
    "bounds_factors": (0.5, 2.0),
}


def inverse_dynamics(reading: str = "as-printed") -> Callable:
    """Q = H(q)q̈ + h(q, q̇), eqs. (5.6)–(5.8); ``reading`` selects the L2·L3 cross-term factor."""
    if reading not in READINGS:
        raise ValueError(f"reading: expected one of {READINGS}, got {reading!r}")
    kappa = 1.0 if reading == "as-printed" else 2.0  # factor on every L2·L3 cross term

    def forces(q, qd, qdd, p):
        T1, m2, m3, L2, L3, g = p["Theta1"], p["m2"], p["m3"], p["L2"], p["L3"], p["g"]
        c2, s2, c3, s3 = ca.cos(q[1]), ca.sin(q[1]), ca.cos(q[2]), ca.sin(q[2])
        c23, s23 = ca.cos(q[1] + q[2]), ca.sin(q[1] + q[2])
        d1, d2, d3 = qd[0], qd[1], qd[2]
        x = kappa * m3 * L2 * L3  # the cross-term coefficient (0.5·x etc. as printed for κ = 1)
        Q1 = ((T1 + 0.25 * m2 * L2**2 * c2**2 + 0.25 * m3 * L3**2 * c23**2 + m3 * L2**2 * c2**2
               + 0.5 * x * c23 * c2) * qdd[0]
              + (-0.5 * m2 * L2**2 * c2 * s2 * d2 - m3 * L3**2 * c23 * s23 * (d2 + d3) / 2
                 - 2 * m3 * L2**2 * c2 * s2 * d2 - 0.5 * x * s23 * c2 * (d2 + d3)
                 - 0.5 * x * c23 * s2 * d2) * d1)
        Q2 = ((0.25 * m2 * L2**2 + 0.25 * m3 * L3**2 + m3 * L2**2 + 0.5 * x * c3) * qdd[1]
              + (0.25 * m3 * L3**2 + 0.25 * x * c3) * qdd[2]
              - 0.5 * x * s3 * d3 * d2 - 0.25 * x * s3 * d3**2
              + (0.25 * m2 * L2**2 * c2 * s2 + 0.25 * m3 * L3**2 * c23 * s23 + m3 * L2**2 * c2 * s2
                 + 0.25 * x * s23 * c2 + 0.25 * x * c23 * s2) * d1**2
              + 0.5 * m2 * L2 * g * c2 + m3 * g * L2 * c2 + 0.5 * m3 * L3 * g * c23)
        Q3 = ((0.25 * m3 * L3**2 + 0.25 * x * c3) * qdd[1] + 0.25 * m3 * L3**2 * qdd[2]
              + 0.25 * (m3 * L3**2 * c23 * s23 + x * s23 * c2) * d1**2
              + 0.25 * x * s3 * d2**2 + 0.5 * m3 * g * L3 * c23)
        return [Q1, Q2, Q3]

    return forces


def build_model(reading: str = "as-printed") -> Model:
    """The 3-DOF robot (5.6)–(5.8) with variants ``exact`` and ``approximate`` (Table 5.1)."""
    return Model.from_inverse_dynamics(
        "robot3" if reading == "as-printed" else "robot3-textbook", ["q1", "q2", "q3"], TABLE_5_1,
        inverse_dynamics(reading), controls=["Q1", "Q2", "Q3"], variants={"approximate": APPROXIMATE_5_1})


def teaching_trajectory(kind: str = "two-sines", duration: float = 10.0) -> Callable[[float], tuple]:
    """Nominal teaching trajectory q^N(t) with its first two derivatives (thesis: figures only).

    ``two-sines`` (default reading): q_i^N = c_i + a_i sin(ω_i t) + b_i sin(ν_i t + φ_i) with
    incommensurate frequencies (rad, rad/s); ``sine``: one sine per joint (a poorer teaching set).
    """
    if kind == "two-sines":
        centre = np.array([0.0, 0.3, -0.4])
        amp1, w1 = np.array([0.8, 0.5, 0.6]), np.array([1.3, 1.7, 2.3])
        amp2, w2, ph = np.array([0.3, 0.25, 0.3]), np.array([3.1, 4.3, 3.7]), np.array([0.4, 1.1, 2.0])
    elif kind == "sine":
        centre = np.array([0.0, 0.3, -0.4])
        amp1, w1 = np.array([0.8, 0.5, 0.6]), np.array([1.3, 1.7, 2.3])
        amp2, w2, ph = np.zeros(3), np.ones(3), np.zeros(3)
    else:
        raise ValueError(f"trajectory: expected 'two-sines' or 'sine', got {kind!r}")

    def nominal(t: float):
        q = centre + amp1 * np.sin(w1 * t) + amp2 * np.sin(w2 * t + ph)
        qd = amp1 * w1 * np.cos(w1 * t) + amp2 * w2 * np.cos(w2 * t + ph)
        qdd = -amp1 * w1**2 * np.sin(w1 * t) - amp2 * w2**2 * np.sin(w2 * t + ph)
        return q, qd, qdd

    return nominal


# ---------------------------------------------------------------------------------------------
# Experiment robot3-pso-offline (§5.2)
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class PSOOfflineOptions(Options):
    """§5.2: teaching run with Algorithm 1, offline PSO on its log, then CTC runs with the identified model."""

    reading: str = option("as-printed", "(5.6)-(5.8) reading (module docstring)", choices=READINGS)
    trajectory: str = option("two-sines", "teaching trajectory", choices=("two-sines", "sine"))
    duration: float = option(10.0, "length of each run (a reading)", unit="s", low=0.0, low_open=True)
    dt: float = option(1e-3, "time resolution δt (§5.2.1: 1e-3)", unit="s", low=0.0, low_open=True)
    start: str = option("nominal", "initial state: on the nominal trajectory, or at rest at q^N(0) (a reading)",
                        choices=("nominal", "rest"))
    Lambda: float = option(6.0, "Λ of (3.3) (a reading: §5.1's value)", unit="1/s", low=0.0, low_open=True)
    R_a: float = option(1e6, "R_a of Algorithm 1 (Table 3.5)", low=0.0, low_open=True)
    lambda_a: float = option(1.0, "λ_a of Algorithm 1 (Table 3.5)")
    qdd_max: float = option(1e4, "q̈_max of Algorithm 1 (Table 3.5)", unit="rad/s²", low=0.0, low_open=True)
    particles: int = option(32, "swarm size (§5.2.2: 32 = 2^5)", low=1)
    iterations: int = option(2000, "PSO iterations (a reading)", low=1)
    samples: int = option(500, "evenly spaced log samples in the cost (a reading)", low=1)
    c1: float = option(1.0, "c1 of the PSO update (5.2)")
    c2: float = option(0.2, "c2 of the PSO update (5.2)")
    c3: float = option(2.1, "c3 of the PSO update (5.2)")
    c4: float = option(2.0, "random term c4 of (5.2) (a reading: 2; 0 switches it off)")
    init: str = option("vertices", "initial swarm: Fig. 5.23 vertices or uniform", choices=("vertices", "uniform"))
    spread: float = option(0.5, "relative half-width limit of the Fig. 5.23 box", low=0.0)
    rand: str = option("per-particle", "random numbers of (5.2) drawn per particle or per component",
                       choices=("per-particle", "per-component"))
    boundary: str = option("clip", "what a particle leaving the box does", choices=("clip", "reflect"))
    bounds: tuple[float, float] = option(tuple(IDENTIFICATION["bounds_factors"]),
                                         "search box as factors (LOW, HIGH) of the approximate model",
                                         metavar=("LOW", "HIGH"))
    seed: int = option(0, "random seed of the swarm", low=0)
    baselines: bool = option(True, "also run pyswarms / differential_evolution / least_squares")

    def check(self) -> None:
        lo, hi = self.bounds
        if not 0 < lo < 1 < hi:
            raise ValueError(f"bounds: expected 0 < LOW < 1 < HIGH, got {self.bounds}")


def offline_system(opts: PSOOfflineOptions) -> OfflineSystem:
    """§5.2's system for these options: the model, the teaching trajectory, Algorithm 1's deformation."""
    reference = teaching_trajectory(opts.trajectory)
    q0, qd0, _ = reference(0.0)
    return OfflineSystem(
        "robot3-pso-offline", build_model(opts.reading), reference,
        np.concatenate([q0, qd0 if opts.start == "nominal" else np.zeros_like(qd0)]),
        lambda: AbstractRotation(opts.R_a, opts.lambda_a, qdd_max=opts.qdd_max), IDENTIFIED,
        scenario=f"robot3-pso-offline: {opts.trajectory} teaching trajectory, {opts.duration:g} s, "
                 f"reading {opts.reading}, c4 = {opts.c4:g}, seed {opts.seed}",
        title=f"robot3-pso-offline ({opts.trajectory}, {opts.duration:g} s, reading {opts.reading})")


EXPERIMENTS = [OfflinePSOExperiment(
    "robot3-pso-offline", "§5.2: abstract-rotation FPI teaching run, offline PSO (5.2) of Θ1, L2, L3, m2, m3, then "
    "non-adaptive vs adaptive CTC with the identified model", options=PSOOfflineOptions, section="§5.2",
    system=offline_system)]
IDENTIFIABLES = [Identifiable("robot3", build_model, IDENTIFIED, "approximate", IDENTIFICATION["bounds_factors"])]
