"""Chapter 4's named controllers (filter → kinematic PID (3.3) with Λ → deformation →
approximate CTC; a study's and a case's "method"), the typed case of a run (:class:`NoiseCase`)
and its wiring: :func:`build_loop` puts the
blocks together from the registries (:data:`~workbench.blocks.FILTERS`,
:func:`~workbench.blocks.make_deformation`); the studies of :mod:`.filters_vs_ukf` and
:mod:`.noise_affine` run and judge it (:class:`workbench.TrackingStudy`).

Where the thesis is silent (defaults, all selectable): q^N = 0.5 sin(2t) + 0.08 for §4.5; 10 s;
the first 2 s omitted from the metrics; the plant starts at rest at q = 0.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from workbench import TrackingCase, TrackingLoop, option
from workbench.blocks import NOISE_KINDS, SCALE_READINGS
from workbench_problems.vdp_noise.models import DRAG_READINGS, build_drag_model, build_vdp_model

DT = 1e-3            # δt = τ [s], §4.4/§4.5.2
T_END = 10.0         # [s], thesis silent
TRANSIENT = 2.0      # [s] omitted from the metrics ("initial transient parts", §4.5.2)


@dataclass(frozen=True)
class NoiseController:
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
CONTROLLERS: dict[str, NoiseController] = {
    # §4.5.1 I: affine window L = 30 + continuous FPI (4.4), τ = δt, w = 6, A = −0.22, Λ = 8
    "fpi-1": NoiseController("fpi-1", "affine", "continuous", 8.0, {"window": 30},
                         {"A": -0.22, "w": 6.0, "tau": DT}, "affine window L = 30 + continuous FPI (4.4)"),
    # §4.5.1 II: low pass λ = 250 + RFPT (3.14) K_c = 1e6, B_c = −1, A_c = 5e-2/K_c, Λ = 12
    "fpi-2": NoiseController("fpi-2", "lowpass", "rfpt", 12.0, {"Lambda_filt": 250.0},
                         {"K_c": K_C, "B_c": -1.0, "A_c": 5e-2 / K_C}, "3rd-order low pass λ = 250 + RFPT (3.14)"),
    # fpi-1 diverges when adaptation is on from t = 0 with the plant at rest (reported, not hidden);
    # this variant switches adaptation on at t = 0.5 s (non-adaptive CTC before it).
    "fpi-1-warmup": NoiseController("fpi-1-warmup", "affine", "continuous", 8.0, {"window": 30},
                                {"A": -0.22, "w": 6.0, "tau": DT}, "fpi-1 with adaptation switched on at t = 0.5 s",
                                warmup=0.5),
    # §4.4 (Table 4.1): continuous FPI A = −1, w = 6, τ = 1e-3, Λ = 6 with the affine window; and plain PID
    "affine-adaptive": NoiseController("affine-adaptive", "affine", "continuous", 6.0, {"window": 30},
                                   {"A": -1.0, "w": 6.0, "tau": DT}, "§4.4 adaptive: affine window + continuous FPI"),
    "affine-pid": NoiseController("affine-pid", "affine", "none", 6.0, {"window": 30}, {},
                              "§4.4 non-adaptive: affine window + computed-torque PID"),
}
for _cfg in ("ukf-thesis", "ukf-thesis-2z", "ukf-standard"):
    # §4.5.1 III: the UKF estimate feeds a non-adaptive computed-torque PID, Λ_UKF = 36 (Table 4.2) …
    CONTROLLERS[_cfg] = NoiseController(_cfg, "ukf", "none", 36.0, {"config": _cfg}, {},
                                f"FilterPy UKF ({_cfg}) + computed-torque PID, Λ = 36")
    # … and the equal-gain variant Λ = 12 (as FPI-2)
    CONTROLLERS[f"{_cfg}-L12"] = NoiseController(f"{_cfg}-L12", "ukf", "none", 12.0, {"config": _cfg}, {},
                                         f"FilterPy UKF ({_cfg}) + computed-torque PID, Λ = 12 (equal gain)")
UKF_CONTROLLERS = tuple(c for c in CONTROLLERS if CONTROLLERS[c].filter == "ukf")

#: case keys that set a filter option (case key → option name); a key applies to the filters taking that option
CASE_FILTER_KEYS = {"window": "window", "Lambda_filt": "Lambda_filt", "ukf_discretisation": "discretisation",
                    "ukf_repair": "repair"}
SYSTEMS = {"vdp": lambda case: build_vdp_model(), "drag": lambda case: build_drag_model(case.drag_reading)}


@dataclass(frozen=True, kw_only=True)
class NoiseCase(TrackingCase):
    """One chapter-4 run, as a study stores it (a dict) made typed: the controller (the case key
    ``method``), the noise, the system and its nominal motion; every optional key None takes the
    controller's own value."""

    method: str = option(doc="a named controller (CONTROLLERS)", choices=tuple(CONTROLLERS))
    noise: str = option("none", "measurement noise shape", choices=NOISE_KINDS)
    amplitude: float = option(0.0, "noise amplitude (see scale_reading)", unit="m", low=0.0)
    scale_reading: str = option("std", "amplitude as standard deviation or as the distribution's parameter",
                                choices=SCALE_READINGS)
    system: str = option("vdp", "vdp: (4.21) with Table 4.3; drag: (3.38) with Table 4.1", choices=tuple(SYSTEMS))
    drag_reading: str = option("units", "reading of (3.38)/Table 4.1 (system drag)", choices=DRAG_READINGS)
    dt: float = option(DT, "time step δt", unit="s", low=0.0, low_open=True)
    t_end: float = option(T_END, "duration", unit="s", low=0.0, low_open=True)
    transient: float = option(TRANSIENT, "initial part omitted from the metrics", unit="s", low=0.0)
    ampl: float = option(0.5, "Ampl of q^N = Ampl·sin(ωt) + Shift", unit="m")
    omega: float = option(2.0, "ω of q^N", unit="rad/s", low=0.0)
    shift: float = option(0.08, "Shift of q^N", unit="m")
    q0: float = option(0.0, "initial position of the plant (at rest)", unit="m")
    motion: str | None = option(None, "the motion's name (a label of the condition, not used by the wiring)")
    Lambda: float | None = option(None, "Λ of the kinematic PID (None: the controller's)", unit="1/s", low=0.0,
                                  low_open=True)
    window: int | None = option(None, "affine window L (None: the controller's; for the filters taking it)", low=1)
    Lambda_filt: float | None = option(None, "λ of the low pass (None: the controller's; for the filters taking it)",
                                       unit="1/s", low=0.0, low_open=True)
    warmup: float | None = option(None, "adaptation switched on at this time (None: the controller's)", unit="s", low=0.0)
    ukf_discretisation: str | None = option(None, "Euler form of the UKF's process model (None: the filter's)",
                                            choices=("explicit", "symplectic"))
    ukf_repair: bool | None = option(None, "repair P on a Cholesky failure (None: the filter's default)")


def nominal_sine(amplitude: float = 0.5, omega: float = 2.0, shift: float = 0.08):
    """q^N(t) = Ampl·sin(ωt) + Shift (§4.5.2: Ampl = 0.5 m, Shift = 0.08 m; ω not given, default 2 rad/s)."""
    A, w, s = float(amplitude), float(omega), float(shift)

    def reference(t: float):
        return (np.array([A * math.sin(w * t) + s]), np.array([A * w * math.cos(w * t)]),
                np.array([-A * w * w * math.sin(w * t)]))
    return reference


def build_loop(case: NoiseCase) -> TrackingLoop:
    """The blocks of one case: plant, sensor, the controller's filter, the (warm-up) tracker."""
    from workbench.blocks import (FILTERS, AdaptiveTracker, ComputedTorque, FilterLoop, KinematicBlock, NoiseModel, Plant,
                                  Sensor, WarmupTracking, make_deformation, make_filter)

    controller = CONTROLLERS[case.method]
    dt = case.dt
    steps = int(round(case.t_end / dt))
    model = SYSTEMS[case.system](case)
    reference = nominal_sine(case.ampl, case.omega, case.shift)
    plant = Plant(model, dt, "exact", x0=[case.q0, 0.0])
    noise = NoiseModel(case.noise, case.amplitude, case.scale_reading)
    sensor = Sensor(noise, steps, case.seed)
    takes = FILTERS.get(controller.filter).options
    filter_options = {**controller.filter_options, **{opt: getattr(case, key) for key, opt in CASE_FILTER_KEYS.items()
                                                  if getattr(case, key) is not None and opt in takes}}
    filt = make_filter(controller.filter, FilterLoop(dt, steps, plant, model, noise.std, reference), **filter_options)
    Lambda = controller.Lambda if case.Lambda is None else case.Lambda
    deformation = make_deformation(controller.deformation, **controller.deformation_options)
    tracker = AdaptiveTracker(KinematicBlock(Lambda, dt, 1, "PID"), ComputedTorque(model, "approximate"), deformation)
    tracking = WarmupTracking(tracker, reference, controller.warmup if case.warmup is None else case.warmup)
    return TrackingLoop(plant, sensor, filt, tracking, steps, {"method": controller.config(), "noise": noise.config(),
                                                                 "Lambda": Lambda, "model": model.name})
