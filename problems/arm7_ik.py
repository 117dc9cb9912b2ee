"""Redundant 7-DOF arm (Fig. 2.10): inverse kinematics by the single-constraint reduced gradient
(§2.2, Table 2.2), by receding horizon (§3.4, Table 3.6) and by the Moore–Penrose pseudoinverse.

Kinematics (Tables 2.2 / 3.6): joint types r,r,r,s,r,r,r; axes E (2.15); shifts R (2.16) with
h = 1 m, S = 2 m, l = 1 m, L = 0.5 m; TCP r̃ = [1, 0, 0, 1].

Readings where the thesis gives no value (all selectable on the command line):

* start pose: the home position ξ = 0 (Figs. 2.9/2.10 define the chain there; (2.15)/(2.16)
  are home-position data; σ_min(J) = 0.69 there, not singular).
* §2.2 simple trajectory ξ^N = Ampl·t with Ampl = 0.02 rad/s (m/s for joint 4) on every joint,
  Δt = 1e-3 s (the only Δt the thesis gives for this arm, §3.4.1), 1000 steps.
* §2.2 complex trajectory ξ^N = 10·Ampl·sin(Ω t) with Ampl = 0.1 (10·Ampl = 1 > safe range 0.8,
  so the limits are approached), Ω = (0.020, 0.025, 0.030, 0.035, 0.030, 0.025, 0.020) rad/s,
  Δt = 0.05 s, 1000 steps. Why so slow: the fixed α2 = 1e-4 of Table 2.2 on the |ξ̇/0.05|^4 term
  is stable only for |ξ̇| ≲ 0.036 rad/s on the C = 8 joints (see ``ReducedGradientIK``; at
  ≈ 0.1–1 rad/s we measured divergence); reaching the safe-range bound 0.8 rad from home at
  that speed needs ≈ 30 s, hence Δt = 0.05 s for 1000 steps.
* §2.2 ``complex-limits``: a complex trajectory built from the events §2.2.3 reports, so that
  joints reach their permitted limits as the thesis describes. Joint 2 hits its lower limit at
  step 173 and its upper one at step ≈ 690: for −A·sin(φ) these are φ₁ and π + φ₁, so
  φ₁/(π + φ₁) = 173/690, φ₁ = π·173/517 = 1.0513, A = 0.8/sin φ₁ = 0.9213 (10·Ampl₂ = −0.9213)
  and Ω₂Δt = φ₁/173; joint 6 reaches its lower limit at step 665: +A·sin with Ω₆Δt = (π + φ₁)/665.
  The other joints move inside the safe range (10·Ampl = 0.5, Ω Δt = 0.0035…0.0055). Δt = 0.2 s
  keeps every rate ≤ 0.029 rad/s, below the ≈ 0.04 rad/s above which α2 = 1e-4 diverges (see
  ``ReducedGradientIK``); 1000 steps.
* §3.4 motions (Δt = 1e-3 s, 2000 steps): fast ξ^N = 0.5·sin(Ω t), Ω = (4, 5, …, 10) rad/s;
  slow the same with Ω = (1, 1.25, …, 2.5) rad/s; stopping ξ^N = 0.5·s·(1 − e^(−t/0.3 s)) with
  signs s = (1, −1, 1, 1, −1, 1, −1).
* the §2.2 per-step target ẋ: "next-pose" feedback (see :mod:`workbench.loop.ik.base`).

Measured behaviour worth knowing (details in the run folders' diagnostics.json):

* G = Σg² ≤ μ = 5e-4 lets the realised twist miss the commanded one by up to √μ ≈ 0.022 (rad/s,
  m/s) — as large as a slow motion's whole twist. With ``--target feedforward`` this error
  integrates (tens of mm over 1 s on the simple trajectory); the next-pose feedback keeps it
  below 0.1 mm.
* The (3.37) orientation measure O^A = (O − Oᵀ)/2 goes blind near a 90° tool rotation; on the
  slow motion the RHC then loses the orientation (error ≈ 1 rad). ``--orientation relative``
  (2.14) tracks the same motion to ≈ 1 mm / 2e-3.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import partial

import numpy as np

from workbench import (IKProblem, NominalTrajectory, Options, ProblemDefinition, RecedingHorizonIKExperiment,
                       ReducedGradientIKExperiment, Scenario, option)
from workbench.blocks import SerialChain

# Tables 2.2 / 3.6: kinematic robot parameters [m].
KINEMATICS = {"h": 1.0, "S": 2.0, "l": 1.0, "L": 0.5}
JOINT_TYPES = "rrrsrrr"
TCP = (1.0, 0.0, 0.0, 1.0)
# (2.15): unit vectors of the axes in the home position, one column per joint.
AXES = np.array([[0, 0, 0, 1, 1, 0, 0],
                 [0, 1, 1, 0, 0, 1, 0],
                 [1, 0, 0, 0, 0, 0, 1]], dtype=float)


def shifts(h: float = KINEMATICS["h"], S: float = KINEMATICS["S"], l: float = KINEMATICS["l"],
           L: float = KINEMATICS["L"]) -> np.ndarray:
    """(2.16): R = [[0, 0, S, l, L, 0, 0], [0]*7, [h, 0, 0, l, 0, 0, 0]]."""
    return np.array([[0, 0, S, l, L, 0, 0],
                     [0, 0, 0, 0, 0, 0, 0],
                     [h, 0, 0, l, 0, 0, 0]], dtype=float)


def make_chain(**kinematics: float) -> SerialChain:
    """The 7-DOF arm of Fig. 2.10 (defaults: Tables 2.2 / 3.6)."""
    unknown = set(kinematics) - set(KINEMATICS)
    if unknown:
        raise ValueError(f"kinematics: unknown parameter(s) {sorted(unknown)}; known: {sorted(KINEMATICS)}")
    return SerialChain(AXES, shifts(**{**KINEMATICS, **kinematics}), JOINT_TYPES, TCP, name="arm7")


HOME = (0.0,) * 7
DT_3_4 = 1e-3  # Δt of §3.4.1 (Table 3.6)
# complex-limits (module docstring): the §2.2.3 events as per-step phase rates
_PHI1 = np.pi * 173 / (690 - 173)
_A_LIMIT = 0.8 / np.sin(_PHI1)
DT_LIMITS = 0.2
_LIMIT_AMPLITUDE = (0.05, -_A_LIMIT / 10, 0.05, 0.05, 0.05, _A_LIMIT / 10, 0.05)   # Ampl (the trajectory is 10·Ampl)
_LIMIT_PHASE_RATE = (0.0035, _PHI1 / 173, 0.0045, 0.005, 0.0055, (np.pi + _PHI1) / 665, 0.004)   # Ω·Δt per step
# name -> (trajectory, dt, steps); see the module docstring for the readings.
TRAJECTORIES = {
    "simple": (NominalTrajectory("simple", (0.02,) * 7, q_start=HOME), 1e-3, 1000),
    "complex": (NominalTrajectory("complex", (0.1,) * 7, (0.020, 0.025, 0.030, 0.035, 0.030, 0.025, 0.020),
                                  q_start=HOME), 5e-2, 1000),
    "complex-limits": (NominalTrajectory("complex", tuple(float(a) for a in _LIMIT_AMPLITUDE),
                                         tuple(float(r / DT_LIMITS) for r in _LIMIT_PHASE_RATE), q_start=HOME),
                       DT_LIMITS, 1000),
    "fast": (NominalTrajectory("sine", (0.5,) * 7, tuple(float(w) for w in range(4, 11)), q_start=HOME),
             DT_3_4, 2000),
    "slow": (NominalTrajectory("sine", (0.5,) * 7, tuple(1.0 + 0.25 * j for j in range(7)), q_start=HOME),
             DT_3_4, 2000),
    "stopping": (NominalTrajectory("stopping", tuple(0.5 * s for s in (1, -1, 1, 1, -1, 1, -1)), q_start=HOME,
                                   tau=0.3), DT_3_4, 2000),
}
# the IK methods (by their registered names) this arm offers, in the order compare runs them
METHODS = ("pseudoinverse", "reduced-gradient", "receding-horizon")
ARM7 = IKProblem("arm7-ik", make_chain, TRAJECTORIES, METHODS, KINEMATICS)
trajectory = ARM7.trajectory
# §2.2.3, what the thesis reports (stored beside the run in diagnostics.json)
THESIS_2_2 = {"simple_position_error_mm": [-0.45, 0.01],
              "complex_jumps": [{"step": 173, "joint": 2}, {"step": 665, "joint": 6}]}


# ---------------------------------------------------------------------- experiment options
@dataclass(frozen=True, kw_only=True)
class IKOptions(Options):
    """Options the IK experiments share."""

    steps: int | None = option(None, "control steps (None: the trajectory's default)", low=1)
    dt: float | None = option(None, "control step (None: the trajectory's default, a reading)", unit="s", low=0.0,
                              low_open=True)
    jit: bool | None = option(None, "JIT-compile the CasADi functions (None: where a C compiler exists); changes "
                              "only the speed, never the numbers")


@dataclass(frozen=True, kw_only=True)
class ReducedGradientIKOptions(IKOptions):
    """§2.2: single-constraint reduced-gradient IK (Table 2.2) with the Moore–Penrose baseline."""

    trajectory: str = option("simple", "§2.2.3 simple (Ampl·t) or complex (10·Ampl·sin Ωt) trajectory; "
                             "complex-limits: the complex trajectory built from the thesis' limit events",
                             choices=("simple", "complex", "complex-limits"))
    target: str = option("next-pose", "per-step target ẋ: feedback to the next nominal pose, or the nominal twist",
                         choices=("next-pose", "feedforward"))
    limit_width: float | None = option(None, "δ in the joint-limit factor (1 + (|ξ|−Δ)/δ)^P (None: δ = Δ = 0.8)",
                                       low=0.0, low_open=True)
    lower_factor: str = option("symmetric", "§2.2.2 lower-limit factor: symmetric (the mirror image of the upper "
                               "one) or as-printed ((1 + (−ξ + Δξ)/Δ)^P, a jump to 3^P at the lower bound)",
                               choices=("symmetric", "as-printed"))
    stop: str = option("polish", "end of an IK step: polish (onto the surface, |d| ≤ 1e-6, once the reduced gradient "
                       "meets μ) or thesis (G ≤ μ, as §2.2.2 prints it)", choices=("polish", "thesis"))
    baseline: bool = option(True, "also run the Moore–Penrose pseudoinverse baseline")


@dataclass(frozen=True, kw_only=True)
class RHCIKOptions(IKOptions):
    """§3.4: receding-horizon IK (HL = 3, adaptive GD)."""

    motion: str = option("fast", "§3.4.1 motion", choices=("fast", "slow", "stopping"))
    relaxed: bool = option(False, "the relaxed setting Δx = 1e-2, Δq̇ = 0.4")
    orientation: str = option("absolute", "Φ^X orientation part: skew part of O (3.37, thesis) or of O^N·Oᵀ (2.14)",
                              choices=("absolute", "relative"))


_TRAJECTORY_TEXT = {"simple": "§2.2.3 simple trajectory ξ^N = 0.02·t, Δt = 1e-3 s, 1000 steps",
                    "complex": "§2.2.3 complex trajectory ξ^N = sin(Ω t), Δt = 0.05 s, 1000 steps",
                    "complex-limits": "§2.2.3 complex trajectory from the thesis' limit events (joint 2 at its lower "
                                      "limit at step 173, joint 6 at step 665), Δt = 0.2 s, 1000 steps",
                    "fast": "§3.4.1 fast motion 0.5·sin(Ω t), Ω = 4…10 rad/s, Δt = 1e-3 s, 2000 steps",
                    "slow": "§3.4.1 slow motion 0.5·sin(Ω t), Ω = 1…2.5 rad/s, Δt = 1e-3 s, 2000 steps",
                    "stopping": "§3.4.1 stopping motion 0.5·s·(1 − e^(−t/0.3 s)), Δt = 1e-3 s, 2000 steps"}

# `workbench compare arm7-ik --scenario TRAJECTORY`: the three IK methods head to head along one
# trajectory (a scenario's problem is one step of it: a §2.2 IK step or a §3.4 horizon); the
# formulation × solver comparison of one such step is the problem arm7-ik-step (arm7_ik_step.py).
PROBLEM = ProblemDefinition(
    name="arm7-ik",
    description="Redundant 7-DOF arm (r,r,r,s,r,r,r): IK by single-constraint reduced gradient (§2.2), "
                "receding horizon (§3.4) and the Moore–Penrose pseudoinverse, head to head along a trajectory",
    scenarios={name: Scenario(name, text, partial(ARM7.step_problem if name.startswith(("simple", "complex"))
                                                  else ARM7.horizon_problem, name), steps=TRAJECTORIES[name][2])
               for name, text in _TRAJECTORY_TEXT.items()},
    default_scenario="simple",
    compare=ARM7.compare,  # the three IK methods head to head on one trajectory
)

EXPERIMENTS = [
    ReducedGradientIKExperiment(
        "arm-ik-reduced-gradient", "§2.2: single-constraint reduced-gradient IK (Table 2.2), simple/complex "
        "trajectory, with the Moore–Penrose baseline", options=ReducedGradientIKOptions, section="§2.2", ik=ARM7,
        reference=THESIS_2_2),
    RecedingHorizonIKExperiment(
        "arm-ik-rhc", "§3.4: receding-horizon IK (HL = 3, Δt = 1e-3, adaptive GD), fast/slow/stopping motion, "
        "optionally relaxed", options=RHCIKOptions, section="§3.4", ik=ARM7),
]
