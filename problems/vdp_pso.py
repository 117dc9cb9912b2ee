"""Van der Pol oscillator of thesis §5.1.1, eq. (5.1), with PSO identification online (§5.1.2).

    q̈ = −(k/m) q − (b/m)(q² − a²) q̇ + u/m          (5.1a)
    u  = m q̈ + k q + b (q² − a²) q̇                  (5.1b)

Exact k = 250 N/m, m = 10 kg, b = 4 N·s/m³, a = 2.5 m; the controller's initial approximate
model k̂ = 120, m̂ = 20, b̂ = 2, â = 1.5. The output depends on the parameters only through
k/m, b/m, a²b/m and 1/m (§5.1.1) — see ``workbench.blocks.identification.identifiability``.

Experiment ``vdp-pso-online``: RFPT control (3.14) (Λ = 6 s⁻¹, K_c = 1e6, B_c = −1,
A_c = 0.1/K_c, δt = 1e-3 s) while the thesis' PSO (5.2) (c1 = 1, c2 = 0.2, c3 = 2.1,
c4 = 0 or 2) fits the last 12 visited points; every 30 steps the controller's approximate
model is replaced by the swarm's best.

Where the thesis is silent (named readings, all selectable)
-----------------------------------------------------------
* ``sinusoid``: "amplitude and frequency similar to the free oscillation": q^N = shift +
  2 sin(5 t) [m] — ω = √(k/m) = 5 rad/s, amplitude 2 m from the ranges quoted in §5.1.2.1
  (q ∈ [−2.5, 1.5] for shift −0.5).
* ``growing``: "amplitude and frequency linearly increased in time": q^N = shift +
  A(t) sin(φ(t)), A = A0(1 + α t), φ = ω0 (t + β t²/2) (so the instantaneous frequency is
  ω0(1 + β t)), A0 = 1 m, ω0 = 2.5 rad/s, α = β = 0.1 s⁻¹.
* Duration 10 s; swarm size 16 (= 2⁴, the vertex rule of Fig. 5.23 for n = 4); one PSO
  iteration per control step; bounds [p̂/5, 5 p̂]; a stored best keeps the cost it was found
  with (``--rescore`` re-evaluates on each window); see :mod:`workbench.blocks.identification.online`
  (the experiment kind: :class:`workbench.OnlinePSOExperiment`).
* The error ranges of the summary are taken after ``--settle`` = 2 s (the thesis: "following
  the greater transient error, the tracking error was stabilized approximately in [−0.05,
  0.05]"); the whole-run range is in details.json.
* ``ctc_identified`` / ``adaptive_ctc_identified``: the same trajectory tracked by the
  non-adaptive CTC and by the RFPT controller with the *final* online model (the thesis runs
  these only in §5.2; here for the same JSON keys).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from workbench import Identifiable, Model, OnlinePSOExperiment, OnlineSystem, Options, option
from workbench.blocks import RFPT

EXACT_5_1_1 = {
    "k": (250.0, "spring constant [N·m⁻¹]"),
    "m": (10.0, "inertia of the mass point [kg]"),
    "b": (4.0, "excitation/damping parameter [N·s·m⁻³]"),
    "a": (2.5, "boundary of the excitation region [m]"),
}
APPROXIMATE_5_1_1 = {"k": 120.0, "m": 20.0, "b": 2.0, "a": 1.5}
IDENTIFIED = ("k", "m", "b", "a")
SHIFTS = (-0.5, 0.0, 0.5)

IDENTIFICATION = {
    "aliases": ("vdp", "vdp-pso", "van-der-pol"),
    "identified": IDENTIFIED,
    "initial_variant": "approximate",
    "bounds_factors": (0.2, 5.0),
    # (5.1a) is linear in these combinations (§5.1.1): name -> exponents of (k, m, b, a)
    "combinations": {"k/m": (1, -1, 0, 0), "b/m": (0, -1, 1, 0), "a²b/m": (0, -1, 1, 2), "1/m": (0, -1, 0, 0)},
}


def inverse_dynamics(q, qd, qdd, p):
    """u = m q̈ + k q + b(q² − a²) q̇, eq. (5.1b)."""
    return [p["m"] * qdd[0] + p["k"] * q[0] + p["b"] * (q[0] ** 2 - p["a"] ** 2) * qd[0]]


def build_model() -> Model:
    """The van der Pol oscillator (5.1) with variants ``exact`` and ``approximate`` (§5.1.1)."""
    return Model.from_inverse_dynamics("vdp", ["q"], EXACT_5_1_1, inverse_dynamics, controls=["u"],
                                       variants={"approximate": APPROXIMATE_5_1_1})


def nominal_trajectory(kind: str = "sinusoid", shift: float = 0.0, amplitude: float | None = None,
                       omega: float | None = None, alpha: float = 0.1, beta: float = 0.1) -> Callable[[float], tuple]:
    """q^N(t), q̇^N, q̈^N for ``sinusoid`` or ``growing`` (readings in the module docstring)."""
    if kind == "sinusoid":
        A = 2.0 if amplitude is None else float(amplitude)
        w = 5.0 if omega is None else float(omega)

        def nominal(t: float):
            return (np.array([shift + A * np.sin(w * t)]), np.array([A * w * np.cos(w * t)]),
                    np.array([-A * w * w * np.sin(w * t)]))
    elif kind == "growing":
        A0 = 1.0 if amplitude is None else float(amplitude)
        w0 = 2.5 if omega is None else float(omega)

        def nominal(t: float):
            A, dA = A0 * (1 + alpha * t), A0 * alpha
            phi, dphi, ddphi = w0 * (t + 0.5 * beta * t * t), w0 * (1 + beta * t), w0 * beta
            s, c = np.sin(phi), np.cos(phi)
            q = shift + A * s
            qd = dA * s + A * c * dphi
            qdd = 2 * dA * c * dphi + A * (-s * dphi**2 + c * ddphi)
            return np.array([q]), np.array([qd]), np.array([qdd])
    else:
        raise ValueError(f"trajectory: expected 'sinusoid' or 'growing', got {kind!r}")
    return nominal


def combinations(theta: "np.ndarray | dict") -> dict[str, float]:
    """The parameter combinations (5.1a) depends on: k/m, b/m, a²b/m, 1/m (§5.1.1)."""
    k, m, b, a = (theta[n] for n in IDENTIFIED) if isinstance(theta, dict) else theta
    return {"k/m": k / m, "b/m": b / m, "a²b/m": a * a * b / m, "1/m": 1.0 / m}


# ---------------------------------------------------------------------------------------------
# Experiment vdp-pso-online (§5.1.2)
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class PSOOnlineOptions(Options):
    """§5.1.2: RFPT control of the van der Pol oscillator with online PSO identification."""

    shift: float = option(0.0, "trajectory shift (§5.1.2.1: −0.5, 0, +0.5)", unit="m")
    trajectory: str = option("sinusoid", "sinusoid (§5.1.2.1) or growing amplitude and frequency (§5.1.2.2)",
                             choices=("sinusoid", "growing"))
    duration: float = option(10.0, "run length (a reading)", unit="s", low=0.0, low_open=True)
    dt: float = option(1e-3, "δt (§5.1.2: 1e-3)", unit="s", low=0.0, low_open=True)
    start: str = option("rest", "initial state: at rest at q = 0 (a reading; the thesis shows an initial transient) "
                        "or on the nominal trajectory", choices=("rest", "nominal"))
    settle: float = option(2.0, "the error ranges are taken for t ≥ settle (a reading: after the initial transient)",
                           unit="s", low=0.0)
    Lambda: float = option(6.0, "Λ of the kinematic block (§5.1.2: 6)", unit="1/s", low=0.0, low_open=True)
    K_c: float = option(1e6, "K_c of the RFPT (3.14) (§5.1.2: 1e6)")
    B_c: float = option(-1.0, "B_c of the RFPT (3.14) (§5.1.2: −1)")
    A_c_K_c: float = option(0.1, "A_c·K_c of the RFPT (3.14) (§5.1.2: 0.1)", flag="--A-c-times-K-c")
    c1: float = option(1.0, "c1 of the PSO update (5.2)")
    c2: float = option(0.2, "c2 of the PSO update (5.2)")
    c3: float = option(2.1, "c3 of the PSO update (5.2)")
    c4: float | None = option(None, "random term c4 of (5.2) (None: 0 for sinusoid, 2 for growing, the thesis' pairing)")
    window: int = option(12, "last visited points in the cost (§5.1.2: 12)", low=1)
    period: int = option(30, "model replaced every N steps (§5.1.2: 30)", low=1)
    iterations_per_step: int = option(1, "PSO iterations per control cycle (a reading)", low=1)
    particles: int = option(16, "swarm size (a reading: 2^4, Fig. 5.23)", low=1)
    init: str = option("vertices", "initial swarm: the box's vertices (Fig. 5.23) or uniform",
                       choices=("vertices", "uniform"))
    spread: float = option(0.5, "relative half-width limit of the Fig. 5.23 box", low=0.0)
    rand: str = option("per-particle", "random numbers of (5.2) drawn per particle or per component",
                       choices=("per-particle", "per-component"))
    boundary: str = option("clip", "what a particle leaving the box does", choices=("clip", "reflect"))
    bounds: tuple[float, float] = option(tuple(IDENTIFICATION["bounds_factors"]),
                                         "search box as factors (LOW, HIGH) of the initial approximate model",
                                         metavar=("LOW", "HIGH"))
    rescore: bool = option(False, "re-evaluate the stored bests on every new window (default: keep the cost stored "
                           "with each best, the thesis' [k_bl, m_bl, b_bl, a_bl, cost_bl] rows)")
    replace: str = option("always", "replace the controller's model every period, or only if the swarm's best is "
                          "better on the current window", choices=("always", "if-better"))
    seed: int = option(0, "random seed of the swarm", low=0)
    baselines: bool = option(True, "also fit the whole log offline (thesis PSO, pyswarms, DE, least squares)")

    def check(self) -> None:
        if not self.settle < self.duration:
            raise ValueError(f"settle, duration: the error ranges start at settle = {self.settle:g} s, which must be "
                             f"before the end of the run (duration = {self.duration:g} s)")
        lo, hi = self.bounds
        if not 0 < lo < 1 < hi:
            raise ValueError(f"bounds: expected 0 < LOW < 1 < HIGH, got {self.bounds}")
        if self.K_c == 0:
            raise ValueError("K_c: must be non-zero (A_c = A_c_K_c / K_c)")


def online_system(opts: PSOOnlineOptions) -> OnlineSystem:
    """§5.1.2's system for these options: the model, the nominal trajectory, the RFPT deformation, c4."""
    c4 = (0.0 if opts.trajectory == "sinusoid" else 2.0) if opts.c4 is None else float(opts.c4)
    reference = nominal_trajectory(opts.trajectory, opts.shift)
    q0, qd0, _ = reference(0.0)
    x0 = np.concatenate([q0, qd0]) if opts.start == "nominal" else np.zeros(2)
    return OnlineSystem(
        "vdp-pso-online", build_model(), reference, x0,
        lambda: RFPT(opts.K_c, opts.B_c, opts.A_c_K_c / opts.K_c), IDENTIFIED, c4, combinations,
        IDENTIFICATION["combinations"],
        scenario=f"vdp-pso-online: {opts.trajectory}, shift {opts.shift:+g} m, c4 = {c4:g}, window {opts.window}, "
                 f"period {opts.period}, seed {opts.seed}",
        title=f"vdp-pso-online ({opts.trajectory}, shift {opts.shift:+g} m, c4 = {c4:g}): identified vs exact")


EXPERIMENTS = [OnlinePSOExperiment(
    "vdp-pso-online", "§5.1: RFPT control of the van der Pol oscillator (5.1) with online PSO (5.2) over the last 12 "
    "points, model replaced every 30 steps; shift, trajectory, c4", options=PSOOnlineOptions, section="§5.1",
    system=online_system)]
IDENTIFIABLES = [Identifiable("vdp-pso", build_model, IDENTIFIED, "approximate", IDENTIFICATION["bounds_factors"],
                              IDENTIFICATION["combinations"], aliases=IDENTIFICATION["aliases"])]
