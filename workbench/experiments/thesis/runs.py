"""The runs the thesis' claims need (:data:`RUNS`), each an experiment or a study with its
options per size: ``full`` the thesis' setups, ``quick`` shortened runs, ``tiny`` the smallest
that still exercises every judge (the tests). :mod:`.reproduce` makes each needed run once.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

__all__ = ["Run", "RUNS", "SIZES"]

SIZES = ("tiny", "quick", "full")


@dataclass(frozen=True)
class Run:
    """One run some claims need: an experiment (or a study) with options per size."""

    kind: str  # "experiment" | "study"
    name: str
    sizes: Mapping[str, Mapping[str, Any]]
    common: Mapping[str, Any] = field(default_factory=dict)

    def options(self, size: str) -> dict[str, Any]:
        return {**self.common, **self.sizes.get(size, {})}

    def command(self, size: str) -> str:
        from workbench.experiments.grid.study import find_study
        from workbench.experiments.options import command_line
        from workbench.experiments.problems import find_experiment

        if self.kind == "study":
            return command_line(f"workbench study {self.name}", find_study(self.name).options, self.options(size))
        return command_line(f"workbench simulate {self.name}", find_experiment(self.name).options, self.options(size))


def _sz(tiny: dict, quick: dict, full: dict | None = None) -> dict:
    return {"tiny": tiny, "quick": quick, "full": full or {}}


_TOY = _sz({"rounds": 1}, {"rounds": 3})
_IK_LIMITS = _sz({"steps": 40}, {"steps": 300})
_VDP = _sz({"steps": 2000}, {"steps": 5000})
_SCARA_SEEK = _sz({"steps": 40, "jit": "off"}, {"steps": 1000})
_SCARA_SIN = _sz({"steps": 60, "jit": "off", "max_iter": 5}, {"steps": 1000}, {"steps": 1000})
_SCARA_DU = _sz({"steps": 60, "jit": "off", "max_iter": 50}, {"steps": 4000})
_PSO = _sz({"duration": 2.5, "settle": 1.0}, {"duration": 6.0})

RUNS: dict[str, Run] = {
    # §2.1.1
    "toy": Run("experiment", "toy-gram-schmidt", _TOY),
    "toy-fd": Run("experiment", "toy-gram-schmidt", _TOY, {"gradients": "finite-difference"}),
    "toy-kkt": Run("experiment", "toy-gram-schmidt", _sz({"rounds": 1}, {"rounds": 1}, {"rounds": 1}),
                   {"termination": "kkt"}),
    # §2.2: the thesis' step ends at G ≤ μ
    "ik-simple": Run("experiment", "arm-ik-reduced-gradient", _sz({"steps": 30}, {"steps": 300}),
                     {"trajectory": "simple", "baseline": False, "stop": "thesis"}),
    "ik-limits": Run("experiment", "arm-ik-reduced-gradient", _IK_LIMITS,
                     {"trajectory": "complex-limits", "baseline": False, "stop": "thesis"}),
    "ik-limits-printed": Run("experiment", "arm-ik-reduced-gradient", _IK_LIMITS,
                             {"trajectory": "complex-limits", "baseline": False, "stop": "thesis",
                              "lower_factor": "as-printed"}),
    # §3.3.1
    "furuta": Run("experiment", "furuta-adaptive-rhc", _sz({"steps": 200}, {"steps": 2000}), {"compare_adaptive": True}),
    "furuta-penalty": Run("experiment", "furuta-adaptive-rhc", _sz({"steps": 200, "jit": False}, {"steps": 2000}),
                          {"compare_adaptive": True, "penalty": 1000.0}),
    "lugre": Run("experiment", "furuta-lugre", _sz({"steps": 150, "max_iter": 10, "jit": False}, {"steps": 2000}),
                 {"compare_adaptive": True}),
    # §3.3.2
    "scara-1": Run("experiment", "scara-heavy-rhc", _sz({"steps": 100, "jit": "off"}, {"steps": 1000}), {"set": 1}),
    "scara-2": Run("experiment", "scara-heavy-rhc", _sz({"steps": 200, "jit": "off"}, {"steps": 2000}), {"set": 2}),
    "scara-seek-0.01": Run("experiment", "scara-heavy-rhc", _SCARA_SEEK,
                           {"set": 1, "alpha_min": 0.01, "seeking": "thesis", "max_iter": 1000}),
    "scara-seek-0.1": Run("experiment", "scara-heavy-rhc", _SCARA_SEEK,
                          {"set": 1, "alpha_min": 0.1, "seeking": "thesis", "max_iter": 1000}),
    # the sinusoid without the penalty: the forces it needs (with Δ_u = 495 they are capped near 495)
    "scara-du-free": Run("experiment", "scara-heavy-rhc", _SCARA_SIN, {"set": 1, "alpha_min": 0.1}),
    "scara-du-495": Run("experiment", "scara-heavy-rhc", _SCARA_SIN, {"set": 1, "alpha_min": 0.1, "delta_u": 495.0}),
    "scara-th-free": Run("experiment", "scara-heavy-rhc", _SCARA_DU,
                         {"set": 1, "alpha_min": 0.1, "nominal": "threshold", "max_iter": 200}),
    "scara-th-495": Run("experiment", "scara-heavy-rhc", _SCARA_DU,
                        {"set": 1, "alpha_min": 0.1, "nominal": "threshold", "delta_u": 495.0, "max_iter": 200}),
    "scara-th-500": Run("experiment", "scara-heavy-rhc", _SCARA_DU,
                        {"set": 1, "alpha_min": 0.1, "nominal": "threshold", "delta_u": 500.0, "max_iter": 200}),
    # §3.4
    "ik-rhc": Run("experiment", "arm-ik-rhc", _sz({"steps": 100}, {"steps": 1000}), {"motion": "fast"}),
    "ik-rhc-relaxed": Run("experiment", "arm-ik-rhc", _sz({"steps": 100}, {"steps": 1000}),
                          {"motion": "fast", "relaxed": True}),
    # §3.5
    "vdp-big": Run("experiment", "vdp-saturation", _VDP, {"amplitude": "big"}),
    "vdp-big-clip": Run("experiment", "vdp-saturation", _VDP, {"amplitude": "big", "deformed_state": "clip"}),
    "vdp-big-off": Run("experiment", "vdp-saturation", _VDP, {"amplitude": "big", "antiwindup": False}),
    "vdp-big-unlimited": Run("experiment", "vdp-saturation", _VDP, {"amplitude": "big", "limit": False}),
    "vdp-small": Run("experiment", "vdp-saturation", _VDP, {"amplitude": "small"}),
    "vdp-small-off": Run("experiment", "vdp-saturation", _VDP, {"amplitude": "small", "antiwindup": False}),
    "vdp-small-unlimited": Run("experiment", "vdp-saturation", _VDP, {"amplitude": "small", "limit": False}),
    # chapter 4
    "noise-affine": Run("experiment", "vdp-noise-affine", _sz({"t_end": 1.5, "transient": 0.5},
                                                             {"t_end": 5.0, "transient": 1.0})),
    "filters": Run("study", "vdp-filters-vs-ukf",
                   _sz({"t_end": 1.5, "transient": 0.5, "seeds": 1,
                        "methods": ("fpi-1-warmup", "fpi-2", "ukf-thesis-2z", "ukf-thesis"),
                        "conditions": ("no noise", "gaussian 1e-4", "logistic 1e-4")},
                       {"t_end": 4.0, "transient": 1.0, "seeds": 2,
                        "methods": ("fpi-1-warmup", "fpi-2", "ukf-thesis-2z", "ukf-thesis", "ukf-standard")})),
    # chapter 5
    **{f"pso-sin-seed{k}": Run("experiment", "vdp-pso-online", _PSO, {"baselines": False, "seed": k}) for k in range(3)},
    "pso-sin-shift-0.5": Run("experiment", "vdp-pso-online", _PSO, {"baselines": False, "shift": -0.5}),
    "pso-sin-shift+0.5": Run("experiment", "vdp-pso-online", _PSO, {"baselines": False, "shift": 0.5}),
    **{f"pso-grow-seed{k}": Run("experiment", "vdp-pso-online", _PSO,
                                {"baselines": False, "trajectory": "growing", "shift": -0.5, "seed": k})
       for k in range(3)},
    "pso-offline": Run("experiment", "robot3-pso-offline", _sz({"duration": 1.0, "iterations": 100},
                                                             {"duration": 4.0, "iterations": 600}),
                       {"baselines": False}),
}
