"""Seeded additive measurement noise on the generalized coordinates (thesis ch. 4).

The sensor returns ``q_o(t) = q(t) + N(t)`` (thesis §4.1/§4.2). Three noise shapes:

* ``uniform``  — the thesis' ``N_A·(0.5 − U[0, 1])`` (§4.2, §4.4), i.e. uniform on ±N_A/2;
* ``gaussian`` — normal, mean 0;
* ``logistic`` — logistic, location 0 (§4.5.2.3).

What "amplitude" means
----------------------
The thesis gives one "noise amplitude" per run (N_A = 6e-3 m in §4.4; 1e-5 and 1e-4 m in §4.5)
without saying whether it is a standard deviation or the distribution's own parameter.
Two readings are selectable with ``scale_reading``:

* ``"std"`` (default): the amplitude is the **standard deviation** of the noise. Then
  uniform N_A = amplitude·√12, Gaussian σ = amplitude, logistic scale s = amplitude·√3/π.
* ``"parameter"``: the amplitude is the distribution's own parameter: the uniform's N_A
  (the width, as (0.5 − U[0,1]) is written in §4.4), the Gaussian's σ, the logistic's s
  (whose standard deviation is then s·π/√3 ≈ 1.81 s).

For Gaussian noise the two readings coincide.

Pairing
-------
A paired comparison must feed every controller the *same* noise realisation: the whole sequence
is drawn once from ``numpy.random.default_rng(seed)`` before the run (:func:`noise_sequence`),
independently of how often or in which order a controller reads it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["NOISE_KINDS", "SCALE_READINGS", "NoiseModel", "noise_sequence", "Sensor"]

NOISE_KINDS = ("none", "uniform", "gaussian", "logistic")
SCALE_READINGS = ("std", "parameter")


@dataclass(frozen=True)
class NoiseModel:
    """Additive measurement noise ``N(t)`` of §4.1–4.5.

    kind: one of :data:`NOISE_KINDS`; amplitude ≥ 0 [m]; scale_reading: ``"std"`` (amplitude is
    the standard deviation) or ``"parameter"`` (the distribution's own parameter, see module doc).
    """

    kind: str = "none"
    amplitude: float = 0.0
    scale_reading: str = "std"

    def __post_init__(self) -> None:
        if self.kind not in NOISE_KINDS:
            raise ValueError(f"noise: unknown kind {self.kind!r}; expected one of {NOISE_KINDS}")
        if self.scale_reading not in SCALE_READINGS:
            raise ValueError(f"scale_reading: expected one of {SCALE_READINGS}, got {self.scale_reading!r}")
        amp = float(self.amplitude)
        if not math.isfinite(amp) or amp < 0:
            raise ValueError(f"amplitude: must be finite and ≥ 0, got {self.amplitude!r}")
        object.__setattr__(self, "amplitude", amp)

    @property
    def active(self) -> bool:
        return self.kind != "none" and self.amplitude > 0

    @property
    def parameter(self) -> float:
        """The distribution's own parameter: uniform N_A (width), Gaussian σ, logistic scale s."""
        a = self.amplitude
        if self.scale_reading == "parameter" or self.kind in ("none", "gaussian"):
            return a
        if self.kind == "uniform":
            return a * math.sqrt(12.0)
        return a * math.sqrt(3.0) / math.pi  # logistic: std = s·π/√3

    @property
    def std(self) -> float:
        """The noise's true standard deviation [m] (what a Kalman filter's R should be built from)."""
        if not self.active:
            return 0.0
        s = self.parameter
        if self.kind == "uniform":
            return s / math.sqrt(12.0)
        if self.kind == "logistic":
            return s * math.pi / math.sqrt(3.0)
        return s

    @property
    def variance(self) -> float:
        return self.std**2

    def sample(self, rng: np.random.Generator, shape: int | tuple[int, ...]) -> np.ndarray:
        """Draw noise values of ``shape`` from ``rng``."""
        if not self.active:
            return np.zeros(shape)
        s = self.parameter
        if self.kind == "uniform":
            return s * (0.5 - rng.random(shape))  # thesis §4.4: N_A·[0.5 − rand()]
        if self.kind == "gaussian":
            return rng.normal(0.0, s, shape)
        return rng.logistic(0.0, s, shape)

    def label(self) -> str:
        return "no noise" if not self.active else f"{self.kind} {self.amplitude:g}"

    def config(self) -> dict:
        return {"kind": self.kind, "amplitude": self.amplitude, "scale_reading": self.scale_reading,
                "parameter": self.parameter, "std": self.std}


def noise_sequence(noise: NoiseModel, n_steps: int, seed: int, nq: int = 1) -> np.ndarray:
    """The whole noise realisation (n_steps × nq) of one seeded run, drawn up front so that
    every controller of a paired comparison sees the identical sequence."""
    if int(n_steps) < 1:
        raise ValueError(f"n_steps: must be ≥ 1, got {n_steps}")
    if int(nq) < 1:
        raise ValueError(f"nq: must be ≥ 1, got {nq}")
    rng = np.random.default_rng(int(seed))
    return noise.sample(rng, (int(n_steps), int(nq)))


class Sensor:
    """Position sensor ``q_o[k] = q[k] + N[k]`` reading a pre-drawn, seeded noise sequence.

    ``measure(k, q)`` for step k (0-based); reading beyond the sequence raises ValueError.
    """

    def __init__(self, noise: NoiseModel, n_steps: int, seed: int = 0, nq: int = 1) -> None:
        self.noise = noise
        self.seed = int(seed)
        self.nq = int(nq)
        self.sequence = noise_sequence(noise, n_steps, seed, nq)

    def measure(self, k: int, q: np.ndarray | float) -> np.ndarray:
        if not 0 <= k < self.sequence.shape[0]:
            raise ValueError(f"k: step {k} outside the drawn noise sequence (0…{self.sequence.shape[0] - 1})")
        q = np.asarray(q, dtype=float).reshape(-1)
        if q.size != self.nq:
            raise ValueError(f"q: expected {self.nq} coordinates, got {q.size}")
        return q + self.sequence[k]
