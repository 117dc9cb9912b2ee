"""The runs the thesis' claims need (:data:`RUNS`): each an experiment or a study with its options
per size — ``full`` the thesis' setups, ``quick`` shortened runs (≤ 10 minutes on 2 cores),
``tiny`` the smallest that still exercises every judge (the tests). Each run is made once per
``workbench reproduce``, whichever claims share it."""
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
        from workbench.experiments.problems import find_experiment
        from workbench.experiments.options import command_line
        from workbench.experiments.grid.study import find_study

        if self.kind == "study":
            return command_line(f"workbench study {self.name}", find_study(self.name).options, self.options(size))
        return command_line(f"workbench simulate {self.name}", find_experiment(self.name).options, self.options(size))


def _sz(tiny: dict, quick: dict, full: dict | None = None) -> dict:
    return {"tiny": tiny, "quick": quick, "full": full or {}}


RUNS: dict[str, Run] = {
    "toy": Run("experiment", "toy-gram-schmidt", _sz({"rounds": 1}, {"rounds": 3})),
    "toy-kkt": Run("experiment", "toy-gram-schmidt", _sz({"rounds": 1}, {"rounds": 1}, {"rounds": 1}),
                   {"termination": "kkt"}),
    "ik-simple": Run("experiment", "arm-ik-reduced-gradient", _sz({"steps": 60}, {"steps": 300}),
                     {"trajectory": "simple", "baseline": False}),
    "ik-complex": Run("experiment", "arm-ik-reduced-gradient", _sz({"steps": 80}, {"steps": 1000}),
                      {"trajectory": "complex", "baseline": False}),
    "furuta": Run("experiment", "furuta-adaptive-rhc", _sz({"steps": 200}, {"steps": 2000}),
                  {"compare_adaptive": True}),
    "furuta-penalty": Run("experiment", "furuta-adaptive-rhc", _sz({"steps": 200, "jit": False}, {"steps": 2000}),
                          {"compare_adaptive": True, "penalty": 1000.0}),
    "lugre": Run("experiment", "furuta-lugre", _sz({"steps": 150, "max_iter": 10, "jit": False}, {"steps": 2000}),
                 {"compare_adaptive": True}),
    "scara-1": Run("experiment", "scara-heavy-rhc", _sz({"steps": 100, "jit": "off"}, {"steps": 1000}), {"set": 1}),
    "scara-2": Run("experiment", "scara-heavy-rhc", _sz({"steps": 200, "jit": "off"}, {"steps": 2000}), {"set": 2}),
    "scara-alpha-0.1": Run("experiment", "scara-heavy-rhc", _sz({"steps": 100, "jit": "off"}, {"steps": 1000}),
                           {"set": 1, "alpha_min": 0.1}),
    "scara-du-495": Run("experiment", "scara-heavy-rhc", _sz({"steps": 60, "jit": "off", "max_iter": 5},
                                                             {"steps": 1000}), {"set": 1, "alpha_min": 0.1,
                                                                                "delta_u": 495.0}),
    "scara-du-500": Run("experiment", "scara-heavy-rhc", _sz({"steps": 60, "jit": "off", "max_iter": 5},
                                                             {"steps": 1000}), {"set": 1, "alpha_min": 0.1,
                                                                                "delta_u": 500.0}),
    "ik-rhc": Run("experiment", "arm-ik-rhc", _sz({"steps": 100}, {"steps": 1000}), {"motion": "fast"}),
    "ik-rhc-relaxed": Run("experiment", "arm-ik-rhc", _sz({"steps": 100}, {"steps": 1000}),
                          {"motion": "fast", "relaxed": True}),
    "vdp-big": Run("experiment", "vdp-saturation", _sz({"steps": 2000}, {"steps": 5000}), {"amplitude": "big"}),
    "vdp-big-off": Run("experiment", "vdp-saturation", _sz({"steps": 2000}, {"steps": 5000}),
                       {"amplitude": "big", "antiwindup": False}),
    "vdp-small": Run("experiment", "vdp-saturation", _sz({"steps": 2000}, {"steps": 5000}), {"amplitude": "small"}),
    "vdp-small-off": Run("experiment", "vdp-saturation", _sz({"steps": 2000}, {"steps": 5000}),
                         {"amplitude": "small", "antiwindup": False}),
    "noise-affine": Run("experiment", "vdp-noise-affine", _sz({"t_end": 1.5, "transient": 0.5},
                                                             {"t_end": 5.0, "transient": 1.0})),
    "filters": Run("study", "vdp-filters-vs-ukf",
                   _sz({"t_end": 1.5, "transient": 0.5, "seeds": 1, "methods": ("fpi-1-warmup", "fpi-2", "ukf-thesis"),
                        "conditions": ("no noise", "gaussian 1e-4", "logistic 1e-4")},
                       {"t_end": 4.0, "transient": 1.0, "seeds": 2,
                        "methods": ("fpi-1-warmup", "fpi-2", "ukf-thesis", "ukf-standard")})),
    "pso-online": Run("experiment", "vdp-pso-online", _sz({"duration": 2.5, "settle": 1.0}, {"duration": 6.0}),
                      {"baselines": False}),
    "pso-offline": Run("experiment", "robot3-pso-offline", _sz({"duration": 1.0, "iterations": 100},
                                                             {"duration": 4.0, "iterations": 600}),
                       {"baselines": False}),
}
