"""Chapter 4's named methods (filter → kinematic PID (3.3) with Λ → deformation → approximate
CTC) and the wiring of one case: :func:`build_loop` puts the blocks together from the
registries (:data:`~workbench.blocks.filters.FILTERS`, :func:`~workbench.blocks.control.make_deformation`),
:func:`run_case` runs and judges it (:func:`workbench.experiments.closed_loop.tracking.run_tracking`).

Where the thesis is silent (defaults, all selectable): q^N = 0.5 sin(2t) + 0.08 for §4.5; 10 s;
the first 2 s omitted from the metrics; the plant starts at rest at q = 0.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from workbench_problems.vdp_noise.models import build_drag_model, build_vdp_model

DT = 1e-3            # δt = τ [s], §4.4/§4.5.2
T_END = 10.0         # [s], thesis silent
TRANSIENT = 2.0      # [s] omitted from the metrics ("initial transient parts", §4.5.2)


@dataclass(frozen=True)
class NoiseMethod:
    """A chapter-4 controller: filter → kinematic PID (3.3) with Λ → deformation → approximate CTC.

    filter: a :data:`~workbench.blocks.filters.FILTERS` name (``affine``: option window L,
    ``lowpass``: Lambda_filt, ``ukf``: config, ``none``); deformation: a
    :func:`~workbench.blocks.control.make_deformation` name (``continuous`` (4.4), ``rfpt``
    (3.14), ``none``: non-adaptive computed torque); warmup: see
    :class:`~workbench.blocks.control.WarmupTracking`.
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

#: case keys that set a filter option (case key → option name); a key applies to the filters taking that option
CASE_FILTER_KEYS = {"window": "window", "Lambda_filt": "Lambda_filt", "ukf_discretisation": "discretisation",
                    "ukf_repair": "repair"}
SYSTEMS = {"vdp": lambda case: build_vdp_model(),
           "drag": lambda case: build_drag_model(case.get("drag_reading", "units"))}


def nominal_sine(amplitude: float = 0.5, omega: float = 2.0, shift: float = 0.08):
    """q^N(t) = Ampl·sin(ωt) + Shift (§4.5.2: Ampl = 0.5 m, Shift = 0.08 m; ω not given, default 2 rad/s)."""
    A, w, s = float(amplitude), float(omega), float(shift)

    def reference(t: float):
        return (np.array([A * math.sin(w * t) + s]), np.array([A * w * math.cos(w * t)]),
                np.array([-A * w * w * math.sin(w * t)]))
    return reference


def build_loop(case: dict):
    """The :class:`~workbench.experiments.closed_loop.tracking.TrackingLoop` of one case (keys: :func:`run_case`)."""
    from workbench.blocks.control import AdaptiveTracker, ComputedTorque, KinematicBlock, WarmupTracking, make_deformation
    from workbench.blocks.filters import FILTERS, FilterLoop, make_filter
    from workbench.blocks.plant import Plant
    from workbench.blocks.sensors import NoiseModel, Sensor
    from workbench.experiments.closed_loop.tracking import TrackingLoop

    if case["method"] not in METHODS:
        raise ValueError(f"method: unknown {case['method']!r}; known: {sorted(METHODS)}")
    system = case.get("system", "vdp")
    if system not in SYSTEMS:
        raise ValueError(f"system: expected one of {sorted(SYSTEMS)}, got {system!r}")
    method = METHODS[case["method"]]
    dt, t_end = float(case.get("dt", DT)), float(case.get("t_end", T_END))
    steps = int(round(t_end / dt))
    model = SYSTEMS[system](case)
    reference = nominal_sine(case.get("ampl", 0.5), case.get("omega", 2.0), case.get("shift", 0.08))
    plant = Plant(model, dt, "exact", x0=[case.get("q0", 0.0), 0.0])
    noise = NoiseModel(case.get("noise", "none"), case.get("amplitude", 0.0), case.get("scale_reading", "std"))
    sensor = Sensor(noise, steps, int(case["seed"]))
    takes = FILTERS.get(method.filter).options
    filter_options = {**method.filter_options,
                      **{opt: case[key] for key, opt in CASE_FILTER_KEYS.items() if key in case and opt in takes}}
    filt = make_filter(method.filter, FilterLoop(dt, steps, plant, model, noise.std, reference), **filter_options)
    Lambda = float(case.get("Lambda", method.Lambda))
    deformation = make_deformation(method.deformation, **method.deformation_options)
    tracker = AdaptiveTracker(KinematicBlock(Lambda, dt, 1, "PID"), ComputedTorque(model, "approximate"), deformation)
    controller = WarmupTracking(tracker, reference, float(case.get("warmup", method.warmup)))
    return TrackingLoop(plant, sensor, filt, controller, steps, {"method": method.config(), "noise": noise.config(),
                                                                 "Lambda": Lambda, "model": model.name})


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
    from workbench.experiments.closed_loop.tracking import run_tracking

    traced = int(case["seed"]) == int(case.get("trace_seed", 0))
    return run_tracking(build_loop(case), float(case.get("transient", TRANSIENT)),
                        float(case.get("divergence_error", 1.0)),
                        int(case.get("trace_every", 0)) if traced else 0, keep_log=keep_log)
