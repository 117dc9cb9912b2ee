"""Options shared by the chapter-4 experiments and studies (defaults: the thesis' or, where it is
silent, the documented ones)."""
from __future__ import annotations

from dataclasses import dataclass

from workbench import Options, option
from workbench.blocks import SCALE_READINGS
from workbench_problems.vdp_noise.controllers import T_END, TRANSIENT
from workbench_problems.vdp_noise.models import DRAG_READINGS


@dataclass(frozen=True, kw_only=True)
class LoopOptions(Options):
    """Options shared by the chapter-4 experiments and studies (defaults: the thesis' or, where it
    is silent, the documented ones)."""

    scale_reading: str = option("std", "'std': amplitude = standard deviation (logistic s = std·√3/π, uniform N_A = "
                                "std·√12); 'parameter': the distribution's own parameter (uniform N_A, Gaussian σ, "
                                "logistic s)", choices=SCALE_READINGS)
    warmup: float | None = option(None, "switch adaptation on at this time (None: the controller's; 0 = from rest)",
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
class AffineLoopOptions(LoopOptions):
    scale_reading: str = option("parameter", "'parameter': N_A is the width of the uniform noise, as §4.4 writes it; "
                                "'std': the amplitude is its standard deviation", choices=SCALE_READINGS)
    drag_reading: str = option("units", "reading of (3.38)/Table 4.1", choices=DRAG_READINGS)

    def loop_options(self) -> dict:
        return {**super().loop_options(), "drag_reading": self.drag_reading}
