"""Chapter 4 of the thesis: noise filtering with FPI-based adaptive control, and the UKF.

Systems
-------
* §4.4 — the modified van der Pol oscillator with quadratic drag (3.38) with the **Table 4.1**
  exact / approximate values (:func:`build_drag_model`). Table 4.1 lists both an "excitation d"
  [N·m⁻³·s] and a "separator a" [m] next to a "damping b" [N·s·m⁻¹], which (3.38) as printed,
  m q̈ = −k q − b(q² − d) q̇ − c sign(q̇) q̇² + Q, cannot all use. Two readings, selectable:

  - ``units`` (default): every Table 4.1 entry with its printed unit,
    m q̈ = −k q − b q̇ − d (q² − a²) q̇ − c sign(q̇) q̇² + Q;
  - ``as-printed``: (3.38) literally with d as the separator [m²], b as the van der Pol
    coefficient; a is unused.

* §4.5 — the van der Pol oscillator (4.21), m q̈ + b(q² − a²) q̇ + k q = u, **Table 4.3**
  exact / approximate values (:func:`build_vdp_model`).

Both are written once as inverse dynamics; the plant uses the ``exact`` variant, the
controllers' inverse model and the UKF's process model (4.10) the ``approximate`` one.

Experiments (``workbench simulate NAME --help``)
------------------------------------------------
* ``vdp-filters-vs-ukf`` (§4.5): one method under one noise condition and seed.
* ``vdp-noise-affine`` (§4.2–4.4): continuous FPI (4.4) with the affine cascade, adaptive vs
  non-adaptive, fast / slow / very slow motion, uniform noise.

Where the thesis is silent (defaults, all selectable, see :mod:`workbench.experiments.study`):
q^N = 0.5 sin(2t) + 0.08 for §4.5; 10 s; the first 2 s omitted from the metrics; the plant starts
at rest at q = 0; motions of §4.4: fast 0.5 sin(2t), slow 0.5 sin(0.5t), very slow 0.5 sin(0.05t);
affine window L = 30 also in §4.4.
"""
from __future__ import annotations

import casadi as ca

from workbench.core.model import Model

# Table 4.3 (§4.5): exact / approximate van der Pol (4.21)
TABLE_4_3 = {
    "m": (1.0, "mass [kg]"),
    "k": (100.0, "spring stiffness [N·m⁻¹]"),
    "b": (0.6, "van der Pol damping [N·m⁻³·s]"),
    "a": (1.5, "separator [m]"),
}
TABLE_4_3_APPROXIMATE = {"m": 1.3, "k": 120.0, "b": 0.8, "a": 1.7}

# Table 4.1 (§4.4): exact / approximate modified van der Pol with quadratic drag (3.38)
TABLE_4_1 = {
    "m": (20.0, "mass [kg]"),
    "k": (100.0, "stiffness [N·m⁻¹]"),
    "b": (3.0, "damping [N·s·m⁻¹]"),
    "d": (2.5, "excitation [N·m⁻³·s] (reading 'units'); separator [m²] (reading 'as-printed')"),
    "a": (1.5, "separator [m] (unused in reading 'as-printed')"),
    "c": (6.0, "drag coefficient [N·m⁻²·s²]"),
}
TABLE_4_1_APPROXIMATE = {"m": 10.0, "k": 400.0, "b": 2.1, "d": 2.0, "a": 1.2, "c": 3.0}
DRAG_READINGS = ("units", "as-printed")


def build_vdp_model() -> Model:
    """Van der Pol (4.21) — the same equation as (5.1b), written once in workbench/problems/vdp_pso.py —
    with Table 4.3's values, variants ``exact`` and ``approximate``."""
    from workbench.problems.vdp_pso import inverse_dynamics as vdp_inverse_dynamics
    return Model.from_inverse_dynamics("vdp_4_21", ["q"], TABLE_4_3, vdp_inverse_dynamics, controls=["u"],
                                       variants={"approximate": TABLE_4_3_APPROXIMATE})


def drag_inverse_dynamics(reading: str = "units"):
    """Q of (3.38) under a reading of Table 4.1 (module docstring)."""
    if reading not in DRAG_READINGS:
        raise ValueError(f"reading: expected one of {DRAG_READINGS}, got {reading!r}")

    def u(q, qd, qdd, p):
        drag = p["c"] * ca.sign(qd[0]) * qd[0] ** 2
        if reading == "units":
            damping = p["b"] * qd[0] + p["d"] * (q[0] ** 2 - p["a"] ** 2) * qd[0]
        else:
            damping = p["b"] * (q[0] ** 2 - p["d"]) * qd[0]
        return [p["m"] * qdd[0] + p["k"] * q[0] + damping + drag]
    return u


def build_drag_model(reading: str = "units") -> Model:
    """Modified van der Pol with quadratic drag (3.38), Table 4.1, variants ``exact``/``approximate``."""
    return Model.from_inverse_dynamics(f"vdp_drag_3_38_{reading.replace('-', '_')}", ["q"], TABLE_4_1, drag_inverse_dynamics(reading),
                                       controls=["Q"], variants={"approximate": TABLE_4_1_APPROXIMATE})


# ====================================================================== methods (named scenarios)
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from workbench.blocks.sensors import NOISE_KINDS, SCALE_READINGS, NoiseModel, Sensor
from workbench.experiments.base import Experiment, RunContext, register_experiment
from workbench.experiments.options import Options, option
from workbench.experiments.result import ExperimentResult
from workbench.experiments.study import StudyDefinition, StudyOptions, register_study

DT = 1e-3            # δt = τ [s], §4.4/§4.5.2
T_END = 10.0         # [s], thesis silent
TRANSIENT = 2.0      # [s] omitted from the metrics ("initial transient parts", §4.5.2)


@dataclass(frozen=True)
class NoiseMethod:
    """A chapter-4 controller: filter → kinematic PID (3.3) with Λ → deformation → approximate CTC.

    filter: ``affine`` (§4.2, option window L), ``lowpass`` (4.1, option Lambda_filt), ``ukf``
    (option config) or ``none``; deformation: ``continuous`` (4.4), ``rfpt`` (3.14) or ``none``
    (non-adaptive computed torque); warmup: see :class:`Chapter4Controller`.
    """

    name: str
    filter: str
    deformation: str
    Lambda: float
    filter_options: dict = field(default_factory=dict)
    deformation_options: dict = field(default_factory=dict)
    description: str = ""
    warmup: float = 0.0  # [s] adaptation switched on at t = warmup (0: from the start)

    def config(self) -> dict:
        return {"name": self.name, "filter": self.filter, "deformation": self.deformation, "Lambda": self.Lambda,
                "warmup": self.warmup,
                "filter_options": dict(self.filter_options), "deformation_options": dict(self.deformation_options)}


K_C = 1e6
METHODS: dict[str, NoiseMethod] = {
    # §4.5.1 I: affine window L = 30 + continuous FPI (4.4), τ = δt, w = 6, A = −0.22, Λ = 8
    "fpi-1": NoiseMethod("fpi-1", "affine", "continuous", 8.0, {"window": 30},
                         {"A": -0.22, "w": 6.0, "tau": DT}, "affine window L = 30 + continuous FPI (4.4)"),
    # §4.5.1 II: low pass λ = 250 + RFPT (3.14) K_c = 1e6, B_c = −1, A_c = 5e-2/K_c, Λ = 12
    "fpi-2": NoiseMethod("fpi-2", "lowpass", "rfpt", 12.0, {"Lambda_filt": 250.0},
                         {"K_c": K_C, "B_c": -1.0, "A_c": 5e-2 / K_C}, "3rd-order low pass λ = 250 + RFPT (3.14)"),
    # fpi-1 diverges when adaptation is on from t = 0 with the plant at rest (reported, not hidden);
    # this variant switches adaptation on at t = 0.5 s (non-adaptive CTC before it).
    "fpi-1-warmup": NoiseMethod("fpi-1-warmup", "affine", "continuous", 8.0, {"window": 30},
                                {"A": -0.22, "w": 6.0, "tau": DT}, "fpi-1 with adaptation switched on at t = 0.5 s",
                                warmup=0.5),
    # §4.4 (Table 4.1): continuous FPI A = −1, w = 6, τ = 1e-3, Λ = 6 with the affine window; and plain PID
    "affine-adaptive": NoiseMethod("affine-adaptive", "affine", "continuous", 6.0, {"window": 30},
                                   {"A": -1.0, "w": 6.0, "tau": DT}, "§4.4 adaptive: affine window + continuous FPI"),
    "affine-pid": NoiseMethod("affine-pid", "affine", "none", 6.0, {"window": 30}, {},
                              "§4.4 non-adaptive: affine window + computed-torque PID"),
}
for _cfg in ("ukf-thesis", "ukf-thesis-2z", "ukf-standard"):
    # §4.5.1 III: the UKF estimate feeds a non-adaptive computed-torque PID, Λ_UKF = 36 (Table 4.2) …
    METHODS[_cfg] = NoiseMethod(_cfg, "ukf", "none", 36.0, {"config": _cfg}, {},
                                f"FilterPy UKF ({_cfg}) + computed-torque PID, Λ = 36")
    # … and the equal-gain variant Λ = 12 (as FPI-2)
    METHODS[f"{_cfg}-L12"] = NoiseMethod(f"{_cfg}-L12", "ukf", "none", 12.0, {"config": _cfg}, {},
                                         f"FilterPy UKF ({_cfg}) + computed-torque PID, Λ = 12 (equal gain)")
UKF_METHODS = tuple(m for m in METHODS if METHODS[m].filter == "ukf")


def nominal_sine(amplitude: float = 0.5, omega: float = 2.0, shift: float = 0.08):
    """q^N(t) = Ampl·sin(ωt) + Shift (§4.5.2: Ampl = 0.5 m, Shift = 0.08 m; ω not given, default 2 rad/s)."""
    A, w, s = float(amplitude), float(omega), float(shift)

    def reference(t: float):
        return (np.array([A * math.sin(w * t) + s]), np.array([A * w * math.cos(w * t)]),
                np.array([-A * w * w * math.sin(w * t)]))
    return reference


class Chapter4Controller:
    """Reference tracking with the adaptive tracker of Fig. 3.1 and an optional warm-up: while
    t < ``warmup`` the deformation gets no response (it restarts at q̈^Def = q̈^Des, 4.2a), i.e. the
    loop is the non-adaptive CTC; adaptation is switched on at t = warmup. Logs few signals."""

    def __init__(self, tracker, reference, warmup: float = 0.0) -> None:
        self.tracker, self.reference, self.warmup = tracker, reference, float(warmup)

    def reset(self) -> None:
        self.tracker.reset()

    def step(self, t: float, measurement):
        qn, qdn, qddn = self.reference(t)
        response = measurement.qdd if t >= self.warmup else None
        out = self.tracker.step(qn, qdn, qddn, measurement.q, measurement.qd, response)
        return out.force, {"q_nominal": qn, "qd_nominal": qdn, "qdd_desired": out.qdd_desired,
                           "qdd_deformed": out.qdd_deformed}

    def config(self) -> dict:
        return {"type": "chapter4", "warmup": self.warmup, **self.tracker.config()}


class UKFFilter:
    """Adapter giving :class:`~workbench.blocks.filters.ukf.UKFEstimator` the filter interface of
    :func:`workbench.loop.simulate.simulate` (``reset()``, ``step(q_o)``): the control of the last
    step is read from the plant (``plant.applied_force``), the initial estimate is the plant's
    initial state (known: at rest)."""

    def __init__(self, estimator, plant) -> None:
        self.estimator, self.plant = estimator, plant

    def reset(self) -> None:
        self.estimator.reset(self.plant.q, self.plant.qd)

    def step(self, q_measured):
        return self.estimator.step(q_measured, self.plant.applied_force)

    def config(self) -> dict:
        return self.estimator.config()


def _model_for(case: dict):
    if case.get("system", "vdp") == "vdp":
        return build_vdp_model()
    return build_drag_model(case.get("drag_reading", "units"))


def build_loop(case: dict):
    """Plant, sensor, filter and controller of one case (see :func:`run_case` for the keys)."""
    from workbench.blocks.control import AdaptiveTracker, ComputedTorque, KinematicBlock, make_deformation
    from workbench.blocks.filters import ThirdOrderLowPass
    from workbench.blocks.filters.affine import AffineWindowCascade
    from workbench.blocks.filters.ukf import UKFEstimator, acceleration_error_std
    from workbench.blocks.plant import Plant

    if case["method"] not in METHODS:
        raise ValueError(f"method: unknown {case['method']!r}; known: {sorted(METHODS)}")
    method = METHODS[case["method"]]
    dt, t_end = float(case.get("dt", DT)), float(case.get("t_end", T_END))
    steps = int(round(t_end / dt))
    model = _model_for(case)
    reference = nominal_sine(case.get("ampl", 0.5), case.get("omega", 2.0), case.get("shift", 0.08))
    plant = Plant(model, dt, "exact", x0=[case.get("q0", 0.0), 0.0])
    noise = NoiseModel(case.get("noise", "none"), case.get("amplitude", 0.0), case.get("scale_reading", "std"))
    sensor = Sensor(noise, steps, int(case["seed"]))
    opts = dict(method.filter_options)
    if method.filter == "affine":
        filt = AffineWindowCascade(int(case.get("window", opts["window"])), dt)
    elif method.filter == "lowpass":
        filt = ThirdOrderLowPass(float(case.get("Lambda_filt", opts["Lambda_filt"])), dt)
    elif method.filter == "ukf":
        sigma_a = None
        if opts["config"] == "ukf-standard":  # Q a priori from the approximate model's acceleration error
            t = np.arange(steps) * dt
            qn, qdn, qddn = (np.array([reference(ti)[i][0] for ti in t])[None] for i in range(3))
            sigma_a = acceleration_error_std(model, "approximate", "exact", qn, qdn, qddn)
        est = UKFEstimator(model, opts["config"], dt, variant="approximate", noise_std=noise.std, sigma_a=sigma_a,
                           discretisation=case.get("ukf_discretisation", "explicit"),
                           repair=bool(case.get("ukf_repair", False)))
        filt = UKFFilter(est, plant)
    else:
        filt = None
    Lambda = float(case.get("Lambda", method.Lambda))
    deformation = None if method.deformation == "none" else make_deformation(method.deformation, **method.deformation_options)
    tracker = AdaptiveTracker(KinematicBlock(Lambda, dt, 1, "PID"), ComputedTorque(model, "approximate"), deformation)
    controller = Chapter4Controller(tracker, reference, float(case.get("warmup", method.warmup)))
    return plant, sensor, filt, controller, steps, {"method": method.config(), "noise": noise.config(),
                                                    "Lambda": Lambda, "model": model.name}


def tracking_metrics(log, transient: float = TRANSIENT) -> dict:
    """MAE and MSE of e = q^N − q and ė = q̇^N − q̇ for t ≥ ``transient`` (workbench.loop.log), on the
    true plant state (``true``) and on the method's own estimate (``estimate``: filtered signal /
    UKF state)."""
    from workbench.loop.log import mae, mse, tracking_error

    out = {}
    for err, (qk, qdk) in {"true": ("q", "qd"), "estimate": ("q_estimated", "qd_estimated")}.items():
        e = tracking_error(log, "q_nominal", qk)
        ed = tracking_error(log, "qd_nominal", qdk)
        sel = log.time >= log.time[0] + transient
        out[err] = {"mae_q": float(mae(e, log.time, transient)[0]), "mse_q": float(mse(e, log.time, transient)[0]),
                    "mae_qd": float(mae(ed, log.time, transient)[0]), "mse_qd": float(mse(ed, log.time, transient)[0]),
                    "max_abs_q": float(np.max(np.abs(e[sel]))), "max_abs_qd": float(np.max(np.abs(ed[sel])))}
    return out


def run_case(case: dict, keep_log: bool = False) -> dict:
    """One closed-loop run of chapter 4.

    Keys of ``case``: method (a :data:`METHODS` name), noise (none | uniform | gaussian | logistic),
    amplitude [m], scale_reading (std | parameter), seed; optional: system (vdp | drag),
    drag_reading, dt, t_end, transient, ampl, omega, shift (q^N), q0, Lambda (override), window,
    Lambda_filt, warmup [s], ukf_discretisation, ukf_repair, divergence_error [m], trace_every
    (decimation of the stored trace; only for seed == trace_seed, default 0).
    Returns metrics on both error measures, filter failures, divergence and (trace_every > 0) a
    decimated trace for the figures.
    """
    from workbench.loop.simulate import simulate

    plant, sensor, filt, controller, steps, config = build_loop(case)
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        log = simulate(plant, controller, steps, sensor=sensor, filter=filt, progress=False,
                       divergence_limit=1e6, config=config)
    transient = float(case.get("transient", TRANSIENT))
    est = getattr(filt, "estimator", None)
    result = {"status": log.status, "stop": log.stop, "steps": log.steps,
              "filter_failures": int(est.failures) if est is not None else 0,
              "filter_resets": int(est.resets) if est is not None else 0,
              "filter_report": est.report() if est is not None else None, "sim_wall_time": log.wall_time}
    limit = float(case.get("divergence_error", 1.0))
    complete = log.status == "completed" and log.steps == steps
    metrics = tracking_metrics(log, transient) if log.steps and log.time[-1] >= transient else {}
    too_big = bool(metrics) and metrics["true"]["max_abs_q"] > limit
    result["diverged"] = (not complete) or too_big
    if result["diverged"]:
        why = log.summary() if not complete else f"|q^N − q| reached {metrics['true']['max_abs_q']:.3g} m > {limit:g} m"
        result["divergence"] = why
    result["metrics"] = metrics
    every = int(case.get("trace_every", 0))
    if every > 0 and log.steps and int(case["seed"]) == int(case.get("trace_seed", 0)):
        sl = slice(0, None, every)
        result["trace"] = {"t": log.time[sl], **{k: log[k][sl, 0] for k in
                           ("q", "qd", "q_estimated", "qd_estimated", "q_nominal", "qd_nominal", "q_measured")}}
    if keep_log:
        result["log"] = log
    return result


# ====================================================================== thesis values (Tables 4.4, 4.5)
CONDITIONS = {
    "no noise": {"noise": "none", "amplitude": 0.0},
    "gaussian 1e-5": {"noise": "gaussian", "amplitude": 1e-5},
    "gaussian 1e-4": {"noise": "gaussian", "amplitude": 1e-4},
    "logistic 1e-4": {"noise": "logistic", "amplitude": 1e-4},
}
_T44 = {  # condition: (MAE FPI1, FPI2, UKF, MSE FPI1, FPI2, UKF) — trajectory tracking error
    "no noise": (0.003477, 0.00069472, 0.00036234, 1.538e-05, 6e-07, 1.7e-07),
    "gaussian 1e-5": (0.0034724, 0.00069474, 0.00041416, 1.535e-05, 6e-07, 2.4e-07),
    "gaussian 1e-4": (0.00388562, 0.0006954, 0.0018963, 1.908e-05, 6e-07, 7.24e-06),
    "logistic 1e-4": (0.00443953, 0.00069657, 0.00326782, 2.463e-05, 6.1e-07, 2.302e-05),
}
_T45 = {  # the same for the derivative (velocity) tracking error
    "no noise": (0.01281402, 0.00347075, 0.00355144, 0.00020169, 1.491e-05, 1.554e-05),
    "gaussian 1e-5": (0.01282307, 0.00348547, 0.00729481, 0.00020182, 1.516e-05, 9.055e-05),
    "gaussian 1e-4": (0.01401114, 0.00511788, 0.06556157, 0.00026439, 4.066e-05, 0.0074151),
    "logistic 1e-4": (0.0161083, 0.00839336, 0.17379961, 0.00036574, 0.00010992, 0.04516468),
}
THESIS_TABLES = {
    cond: {fam: {"mae_q": _T44[cond][i], "mse_q": _T44[cond][i + 3], "mae_qd": _T45[cond][i], "mse_qd": _T45[cond][i + 3]}
           for i, fam in enumerate(("FPI-1", "FPI-2", "UKF"))}
    for cond in CONDITIONS
}


def thesis_family(method: str) -> str | None:
    if method.startswith("fpi-1"):
        return "FPI-1"
    if method == "fpi-2":
        return "FPI-2"
    if method.startswith("ukf"):
        return "UKF"
    return None


# ====================================================================== verdicts on the three claims
CLAIMS = {
    1: "UKF best without noise (position error, Table 4.4)",
    2: "FPI-2 best at Gaussian 1e-4 and logistic 1e-4 (position and velocity, Tables 4.4/4.5)",
    3: "the UKF's velocity error grows most with noise (Table 4.5)",
}


MARGIN = 1.05  # "a better than b" needs a < b / MARGIN: differences under 5 % are ties, not verdicts


def _better(a: float, b: float) -> bool:
    return a * MARGIN < b


def _mean(summary: dict, err: str, cond: str, method: str, metric: str) -> float | None:
    cell = summary["aggregate"].get(err, {}).get(cond, {}).get(method)
    if cell is None or cell["diverged"] == cell["runs"]:
        return None
    return cell[metric]["mean"]


def verdicts(summary: dict) -> list[dict]:
    """Each claim × UKF configuration × error measure: holds / does not hold / n/a, with the numbers.

    FPI-1 is represented by ``fpi-1`` if it completed, else by ``fpi-1-warmup``. A comparison
    counts only if the difference exceeds 5 % (:data:`MARGIN`); claim 3 compares the growth
    factors MAE_q̇(noisy)/MAE_q̇(no noise)."""
    methods = summary["methods"]
    out = []
    ukfs = [m for m in methods if m in UKF_METHODS]
    for err in ("true", "estimate"):
        fpi1 = next((m for m in ("fpi-1", "fpi-1-warmup") if m in methods and
                     all(_mean(summary, err, c, m, "mae_q") is not None for c in summary["conditions"])), None)
        fpis = [m for m in (fpi1, "fpi-2") if m in methods and m is not None]
        for ukf in ukfs:
            # claim 1
            metrics = ("mae_q", "mse_q")
            vals = {m: [_mean(summary, err, "no noise", m, k) for k in metrics] for m in fpis + [ukf]}
            if "no noise" not in summary["conditions"] or any(v is None for vs in vals.values() for v in vs) or not fpis:
                out.append({"claim": CLAIMS[1], "ukf": ukf, "error_on": err, "holds": None, "reason": "missing runs"})
            else:
                holds = all(_better(vals[ukf][i], vals[f][i]) for f in fpis for i in range(2))
                reason = "; ".join(f"{m}: MAE {vals[m][0]:.3g}, MSE {vals[m][1]:.3g}" for m in [ukf] + fpis)
                out.append({"claim": CLAIMS[1], "ukf": ukf, "error_on": err, "holds": holds, "reason": reason})
            # claim 2
            metrics = ("mae_q", "mse_q", "mae_qd", "mse_qd")
            conds = [c for c in ("gaussian 1e-4", "logistic 1e-4") if c in summary["conditions"]]
            rivals = [m for m in (fpi1, ukf) if m is not None]
            failures, missing = [], False
            for c in conds:
                for k in metrics:
                    mine = _mean(summary, err, c, "fpi-2", k)
                    for r in rivals:
                        theirs = _mean(summary, err, c, r, k)
                        if mine is None or theirs is None:
                            missing = True
                        elif not _better(mine, theirs):
                            failures.append(f"{c} {k}: fpi-2 {mine:.3g} vs {r} {theirs:.3g}")
            if missing or not conds or "fpi-2" not in methods:
                out.append({"claim": CLAIMS[2], "ukf": ukf, "error_on": err, "holds": None, "reason": "missing runs"})
            else:
                out.append({"claim": CLAIMS[2], "ukf": ukf, "error_on": err, "holds": not failures,
                            "reason": "; ".join(failures) if failures else
                            f"fpi-2 below {', '.join(rivals)} on all 4 metrics in {', '.join(conds)}"})
            # claim 3
            growth, missing = {}, False
            for m in fpis + [ukf]:
                base = _mean(summary, err, "no noise", m, "mae_qd")
                for c in conds:
                    v = _mean(summary, err, c, m, "mae_qd")
                    if base is None or v is None or base <= 0:
                        missing = True
                    else:
                        growth[(m, c)] = v / base
            if missing or not conds or not fpis:
                out.append({"claim": CLAIMS[3], "ukf": ukf, "error_on": err, "holds": None, "reason": "missing runs"})
            else:
                holds = all(_better(growth[(f, c)], growth[(ukf, c)]) for f in fpis for c in conds)
                reason = "; ".join(f"{c}: " + ", ".join(f"{m} ×{growth[(m, c)]:.3g}" for m in [ukf] + fpis) for c in conds)
                out.append({"claim": CLAIMS[3], "ukf": ukf, "error_on": err, "holds": holds,
                            "reason": "MAE(q̇ error) relative to no noise — " + reason})
    return out


# ====================================================================== figures (§4.5.2)
def figures(results: list[dict], out: Path) -> list[str]:
    """Per condition (first seed): position error, velocity error (true state), the same on the
    estimates, and the phase trajectory — the panels of Figs. 4.10–4.21."""
    import matplotlib.pyplot as plt

    by_cond: dict[str, list[dict]] = {}
    for res in results:
        if "trace" in res and res["case"]["seed"] == min(r["case"]["seed"] for r in results
                                                         if r["case"]["condition"] == res["case"]["condition"]):
            by_cond.setdefault(res["case"]["condition"], []).append(res)
    files = []
    for cond, runs in by_cond.items():
        fig, axes = plt.subplots(2, 2, figsize=(12, 8))
        for res in sorted(runs, key=lambda r: r["case"]["method"]):
            tr = {k: np.asarray(v, dtype=float) for k, v in res["trace"].items()}
            lab = res["case"]["method"] + (" (diverged)" if res.get("diverged") else "")
            axes[0, 0].plot(tr["t"], tr["q_nominal"] - tr["q"], label=lab, lw=0.8)
            axes[0, 1].plot(tr["t"], tr["qd_nominal"] - tr["qd"], label=lab, lw=0.8)
            axes[1, 0].plot(tr["t"], tr["q_nominal"] - tr["q_estimated"], label=lab, lw=0.8)
            axes[1, 1].plot(tr["q"], tr["qd"], label=lab, lw=0.8)
        axes[1, 1].plot(tr["q_nominal"], tr["qd_nominal"], "k--", lw=0.8, label="nominal")
        for lim, key in ((axes[1, 1].set_xlim, "q_nominal"), (axes[1, 1].set_ylim, "qd_nominal")):
            lo, hi = float(np.min(tr[key])), float(np.max(tr[key]))
            lim(lo - 0.3 * (hi - lo), hi + 0.3 * (hi - lo))  # the nominal range: diverged runs leave it
        axes[0, 0].set(title=f"{cond}: position error q^N − q (true)", xlabel="t [s]", ylabel="[m]")
        axes[0, 1].set(title="velocity error q̇^N − q̇ (true)", xlabel="t [s]", ylabel="[m/s]")
        axes[1, 0].set(title="position error on the method's estimate q^N − q̂", xlabel="t [s]", ylabel="[m]")
        axes[1, 1].set(title="phase trajectory (true state)", xlabel="q [m]", ylabel="q̇ [m/s]")
        for ax in axes.flat:
            ax.grid(alpha=0.3)
        # zoom on the completed runs after the initial transient (diverged runs would hide them)
        for ax, key in ((axes[0, 0], ("q_nominal", "q")), (axes[0, 1], ("qd_nominal", "qd")),
                        (axes[1, 0], ("q_nominal", "q_estimated"))):
            peaks = [np.max(np.abs(np.asarray(r["trace"][key[0]]) - np.asarray(r["trace"][key[1]]))[
                np.asarray(r["trace"]["t"]) >= TRANSIENT / 2]) for r in runs
                if not r.get("diverged") and np.any(np.asarray(r["trace"]["t"]) >= TRANSIENT / 2)]
            if peaks and np.isfinite(max(peaks)) and max(peaks) > 0:
                ax.set_ylim(-1.2 * max(peaks), 1.2 * max(peaks))
        axes[0, 0].legend(fontsize=7)
        fig.tight_layout()
        path = out / f"errors-{re.sub(r'[^A-Za-z0-9.+-]+', '_', cond)}.png"
        fig.savefig(path, dpi=90)
        plt.close(fig)
        files.append(str(path))
    return files


# ====================================================================== study and experiments
# default grid (≈ 4 min on 2 cores); the other equal-gain variants via --methods
MAIN_METHODS = ("fpi-1", "fpi-1-warmup", "fpi-2", "ukf-thesis", "ukf-thesis-2z", "ukf-standard", "ukf-thesis-2z-L12")


@dataclass(frozen=True, kw_only=True)
class LoopOptions(Options):
    """Options shared by the chapter-4 experiments and studies (defaults: the thesis' or, where it
    is silent, the documented ones)."""

    scale_reading: str = option("std", "'std': amplitude = standard deviation (logistic s = std·√3/π, uniform N_A = "
                                "std·√12); 'parameter': the distribution's own parameter (uniform N_A, Gaussian σ, "
                                "logistic s)", choices=SCALE_READINGS)
    warmup: float | None = option(None, "switch adaptation on at this time (None: the method's; 0 = from rest)",
                                  unit="s", low=0.0)
    t_end: float = option(T_END, "duration", unit="s", low=0.0, low_open=True)
    transient: float = option(TRANSIENT, "initial part omitted from the metrics", unit="s", low=0.0)
    ukf_repair: bool = option(False, "on a Cholesky failure symmetrise P and add jitter before giving up (counted "
                              "either way)")
    ukf_discretisation: str = option("explicit", "Euler form of the UKF's process model (4.10)",
                                     choices=("explicit", "symplectic"))

    def check(self) -> None:
        if not self.t_end > self.transient:
            raise ValueError(f"t_end, transient: need t_end > transient ≥ 0, got {self.t_end}, {self.transient}")

    def loop_options(self) -> dict:
        opts = {"scale_reading": self.scale_reading, "t_end": self.t_end, "transient": self.transient,
                "ukf_repair": self.ukf_repair, "ukf_discretisation": self.ukf_discretisation}
        if self.warmup is not None:
            opts["warmup"] = self.warmup
        return opts


@dataclass(frozen=True, kw_only=True)
class FiltersStudyOptions(StudyOptions, LoopOptions):
    """§4.5 grid: FPI-1, FPI-2 and the UKFs over the noise conditions and seeds."""

    omega: float = option(2.0, "ω of q^N = 0.5 sin(ωt) + 0.08", unit="rad/s", low=0.0)


def _study_options(opts: FiltersStudyOptions) -> dict:
    return {**opts.loop_options(), "omega": opts.omega}


FILTERS_VS_UKF = StudyDefinition(
    name="vdp-filters-vs-ukf",
    description=("Thesis §4.5, Tables 4.4/4.5: FPI-1 (affine window + continuous FPI), FPI-2 (low pass + RFPT) "
                 "and FilterPy's UKF feeding a computed-torque PID, on the van der Pol oscillator (4.21), "
                 "Table 4.3; q^N = 0.5 sin(2t) + 0.08, 10 s from rest, first 2 s omitted; MAE/MSE of the "
                 "position and velocity tracking errors on the true plant state and on each method's estimate."),
    methods=MAIN_METHODS,
    known_methods=tuple(METHODS),
    conditions=CONDITIONS,
    run_case=run_case,
    seeds=5,
    deterministic_conditions=("no noise",),
    base_case={"system": "vdp", "trace_every": 10},
    thesis=THESIS_TABLES,
    thesis_key=thesis_family,
    figures=figures,
    verdicts=verdicts,
    options=FiltersStudyOptions,
    case_options=_study_options,
)

# §4.4: motions where the thesis gives none (named defaults)
MOTIONS = {"fast": 2.0, "slow": 0.5, "very-slow": 0.05}
NA_4_4 = 6e-3


def _affine_conditions(amplitude: float = NA_4_4) -> dict:
    out = {}
    for motion, omega in MOTIONS.items():
        out[f"{motion}: no noise"] = {"noise": "none", "amplitude": 0.0, "omega": omega, "motion": motion}
        out[f"{motion}: uniform"] = {"noise": "uniform", "amplitude": amplitude, "omega": omega, "motion": motion}
    return out


@dataclass(frozen=True, kw_only=True)
class AffineLoopOptions(LoopOptions):
    scale_reading: str = option("parameter", "'parameter': N_A is the width of the uniform noise, as §4.4 writes it; "
                                "'std': the amplitude is its standard deviation", choices=SCALE_READINGS)
    drag_reading: str = option("units", "reading of (3.38)/Table 4.1", choices=DRAG_READINGS)


@dataclass(frozen=True, kw_only=True)
class AffineStudyOptions(StudyOptions, AffineLoopOptions):
    """§4.4 grid: continuous FPI + affine window against the non-adaptive PID over the motions."""


def _affine_options(opts: AffineLoopOptions) -> dict:
    return {**opts.loop_options(), "drag_reading": opts.drag_reading}


def affine_verdicts(summary: dict) -> list[dict]:
    """§4.4's outcome: adaptivity helps for fast and slow motion (also with noise); for very slow
    motion the plain PID is better (with noise). Judged on MAE and MSE of the position error."""
    out = []
    expectations = {"fast": "affine-adaptive", "slow": "affine-adaptive", "very-slow": "affine-pid"}
    for err in ("true", "estimate"):
        for cond in summary["conditions"]:
            motion = cond.split(":")[0]
            better = expectations.get(motion)
            other = "affine-pid" if better == "affine-adaptive" else "affine-adaptive"
            vals = {m: [_mean(summary, err, cond, m, k) for k in ("mae_q", "mse_q")] for m in (better, other)}
            if any(v is None for vs in vals.values() for v in vs):
                out.append({"claim": f"{cond}: {better} better", "error_on": err, "holds": None, "reason": "missing runs"})
                continue
            holds = all(_better(vals[better][i], vals[other][i]) for i in range(2))
            out.append({"claim": f"{cond}: {better} better", "error_on": err, "holds": holds,
                        "reason": "; ".join(f"{m}: MAE {vals[m][0]:.3g}, MSE {vals[m][1]:.3g}" for m in (better, other))})
    return out


NOISE_AFFINE = StudyDefinition(
    name="vdp-noise-affine",
    description=("Thesis §4.2–4.4: continuous FPI (4.4) (A = −1, w = 6, τ = 1e-3, Λ = 6) with the affine "
                 "moving-window cascade (L = 30) against the non-adaptive PID (Λ = 6), modified van der Pol "
                 "(3.38) with Table 4.1, uniform noise N_A·(0.5 − U[0,1]), N_A = 6e-3 m (scale reading "
                 "'parameter' by default: N_A is the width, as §4.4 writes it); q^N = 0.5 sin(ωt), ω = 2 / 0.5 "
                 "/ 0.05 rad/s for fast / slow / very slow motion."),
    methods=("affine-adaptive", "affine-pid"),
    known_methods=tuple(METHODS),
    conditions=_affine_conditions(),
    run_case=run_case,
    seeds=3,
    deterministic_conditions=tuple(c for c in _affine_conditions() if c.endswith("no noise")),
    base_case={"system": "drag", "shift": 0.0, "trace_every": 10, "scale_reading": "parameter"},
    figures=figures,
    verdicts=affine_verdicts,
    options=AffineStudyOptions,
    case_options=_affine_options,
)
register_study(FILTERS_VS_UKF)
register_study(NOISE_AFFINE)


def _run_figure(log, case: dict):
    """The §4.5.2-style figure of one run."""
    from workbench.report.figures import new_figure

    fig, axes = new_figure(2, 2, figsize=(12, 8))
    t = log.time
    axes[0, 0].plot(t, log["q_nominal"][:, 0], "k--", lw=0.8, label="q^N")
    axes[0, 0].plot(t, log["q"][:, 0], lw=0.8, label="q (true)")
    axes[0, 0].plot(t, log["q_estimated"][:, 0], lw=0.8, label="q̂ (estimate)")
    axes[0, 0].set(title=f"{case['method']}, {case['noise']} {case['amplitude']:g}, seed {case['seed']}", xlabel="t [s]", ylabel="q [m]")
    axes[0, 1].plot(t, (log["q_nominal"] - log["q"])[:, 0], lw=0.8, label="q^N − q (true)")
    axes[0, 1].plot(t, (log["q_nominal"] - log["q_estimated"])[:, 0], lw=0.8, label="q^N − q̂ (estimate)")
    axes[0, 1].set(title="position tracking error", xlabel="t [s]", ylabel="[m]")
    axes[1, 0].plot(t, (log["qd_nominal"] - log["qd"])[:, 0], lw=0.8, label="q̇^N − q̇ (true)")
    axes[1, 0].plot(t, (log["qd_nominal"] - log["qd_estimated"])[:, 0], lw=0.8, label="q̇^N − q̂̇ (estimate)")
    axes[1, 0].set(title="velocity tracking error", xlabel="t [s]", ylabel="[m/s]")
    axes[1, 1].plot(log["q_nominal"][:, 0], log["qd_nominal"][:, 0], "k--", lw=0.8, label="nominal")
    axes[1, 1].plot(log["q"][:, 0], log["qd"][:, 0], lw=0.8, label="true")
    axes[1, 1].set(title="phase trajectory", xlabel="q [m]", ylabel="q̇ [m/s]")
    sel = t >= float(case.get("transient", TRANSIENT))
    for ax, (a, b) in ((axes[0, 1], ("q_nominal", "q")), (axes[1, 0], ("qd_nominal", "qd"))):
        if np.any(sel):
            peak = max(np.max(np.abs(log[a] - log[b])[sel]), np.max(np.abs(log[a] - log[b + "_estimated" if b == "q" else "qd_estimated"])[sel]))
            if np.isfinite(peak) and peak > 0:
                ax.set_ylim(-1.2 * peak, 1.2 * peak)
    for ax in axes.flat:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


@dataclass(frozen=True, kw_only=True)
class FiltersVsUKFOptions(LoopOptions):
    """§4.5: one chapter-4 method under one noise condition and seed."""

    method: str = option("fpi-2", "controller + filter (a named method)", choices=tuple(sorted(METHODS)))
    noise: str = option("gaussian", "measurement noise shape", choices=NOISE_KINDS)
    amplitude: float = option(1e-4, "noise amplitude (see scale_reading)", unit="m", low=0.0)
    seed: int = option(0, "noise seed (the same seed gives every method the same noise)", low=0)
    omega: float = option(2.0, "ω of q^N = 0.5 sin(ωt) + 0.08", unit="rad/s", low=0.0)


def _run_filters_vs_ukf(opts: FiltersVsUKFOptions, context: RunContext) -> ExperimentResult:
    case = {"system": "vdp", "method": opts.method, "noise": opts.noise, "amplitude": opts.amplitude,
            "seed": opts.seed, "omega": opts.omega, **opts.loop_options()}
    result = run_case(case, keep_log=True)
    log = result.pop("log")
    figures = {"run": _run_figure(log, case)} if context.figures else {}
    summary = {"experiment": "vdp-filters-vs-ukf", "case": case, "status": result["status"],
               "diverged": result["diverged"], "divergence": result.get("divergence"),
               "filter_failures": result["filter_failures"], "filter_resets": result["filter_resets"],
               "metrics": result["metrics"], "thesis": THESIS_TABLES.get(
                   next((c for c, v in CONDITIONS.items() if v["noise"] == opts.noise and v["amplitude"] == opts.amplitude), ""), {}
               ).get(thesis_family(opts.method) or "", None),
               "filter_report": result["filter_report"], "files": ["log.nc"] + (["run.png"] if figures else [])}
    m = result["metrics"].get("true", {})
    lines = [f"vdp-filters-vs-ukf {opts.method}, {opts.noise} noise {opts.amplitude:g} m, seed {opts.seed}: "
             f"{'DIVERGED (' + str(result.get('divergence')) + ')' if result['diverged'] else 'completed'}"]
    if m:
        lines.append(f"  true state: MAE q {m['mae_q']:.3g} m, MSE q {m['mse_q']:.3g} m², MAE q̇ {m['mae_qd']:.3g} m/s")
    if summary["thesis"]:
        t = summary["thesis"]
        lines.append(f"  thesis ({thesis_family(opts.method)}): MAE q {t['mae_q']:.3g}, MSE q {t['mse_q']:.3g}, "
                     f"MAE q̇ {t['mae_qd']:.3g}")
    if result["filter_failures"]:
        lines.append(f"  filter failures: {result['filter_failures']} (resets {result['filter_resets']})")
    return ExperimentResult("experiment", summary, {"experiment": "vdp-filters-vs-ukf", "case": case}, figures,
                            experiment="vdp-filters-vs-ukf", options=opts, logs={"log": log}, lines=lines)


@dataclass(frozen=True, kw_only=True)
class NoiseAffineOptions(AffineLoopOptions):
    """§4.4: the 2 methods × 3 motions × {no noise, uniform 6e-3} grid, through the study runner."""

    seeds: int = option(1, "noise seeds per noisy condition (0, 1, …)", low=1)
    workers: int | None = option(None, "parallel worker processes (None: all cores)", low=1)


def _run_noise_affine(opts: NoiseAffineOptions, context: RunContext) -> ExperimentResult:
    """The §4.4 grid (2 methods × 3 motions × {no noise, uniform 6e-3}) through the study runner."""
    import tempfile

    from workbench.experiments.study import run_study
    with tempfile.TemporaryDirectory() as tmp:
        work = context.workdir or Path(tmp)
        summary = run_study(NOISE_AFFINE, work, seeds=opts.seeds, workers=opts.workers,
                            options=_affine_options(opts), progress=context.progress)
        artifacts = {name: (work / name).read_text() for name in ("study.json", "study.md")}
        figures = {Path(f).stem: Path(f).read_bytes() for f in summary["figures"]}
    out = {k: summary[k] for k in ("study", "aggregate", "verdicts", "figures", "wall_time_s", "out")}
    lines = [f"vdp-noise-affine (§4.4): {summary['computed']} runs computed, {summary['reused']} reused, "
             f"{summary['wall_time_s']:.1f} s"]
    for v in summary.get("verdicts", []):
        state = "holds" if v["holds"] else ("n/a" if v["holds"] is None else "FAILS")
        lines.append(f"  [{state}] {v['claim']} (error on {v['error_on']})")
    return ExperimentResult("experiment", out, {"experiment": "vdp-noise-affine", "options": opts.to_dict()},
                            figures, artifacts, experiment="vdp-noise-affine", options=opts, lines=lines)


register_experiment(Experiment(
    "vdp-filters-vs-ukf", "§4.5: one chapter-4 method under one noise condition and seed (the study "
    "`workbench study vdp-filters-vs-ukf` runs the whole grid)", FiltersVsUKFOptions, _run_filters_vs_ukf,
    section="§4.5"))
register_experiment(Experiment(
    "vdp-noise-affine", "§4.4: continuous FPI + affine window vs non-adaptive PID, fast / slow / very slow motion, "
    "without and with uniform noise N_A = 6e-3 (one seed; the study runs more)", NoiseAffineOptions,
    _run_noise_affine, section="§4.4"))
