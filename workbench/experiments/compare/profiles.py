"""Performance profiles, shifted geometric means and bootstrap intervals of speed ratios.

Performance profile (Dolan & Moré, "Benchmarking optimization software with performance
profiles", Math. Programming 91, 2002, eq. 1): for problems p ∈ P, methods s ∈ S and a cost
t_{p,s} (solve time, iterations, build time) defined where s *solved* p,

    r_{p,s} = t_{p,s} / min_{s'} t_{p,s'}          (∞ where s did not solve p, or does not apply)
    ρ_s(τ)  = |{p ∈ P : r_{p,s} ≤ τ}| / |P|

so ρ_s(1) is the share of problems on which s was (one of) the fastest, and ρ_s(τ → ∞) the
share it solved. A problem no method solved still counts in |P|. Ties share the ratio 1.

The profile of a method is a right-continuous step function; it is stored as its breakpoints
``[[τ, ρ_s(τ)], …]``: first τ = 1, then every distinct finite ratio r > 1 of that method in
increasing order with ρ_s at r — exactly what :func:`profile_value` evaluates.

Shifted geometric mean (as in H. Mittelmann's public benchmarks of optimisation software):
``(Π (t_i + σ))^{1/n} − σ`` with a shift σ > 0 that keeps the tiniest values from dominating.
"""
from __future__ import annotations

import math
from typing import Iterable, Mapping, Sequence

import numpy as np

__all__ = ["performance_ratios", "performance_profile", "profile_value", "shifted_geometric_mean",
           "bootstrap_ratio"]


def _value(v) -> float:
    """A cost as a float: None, NaN or an infinite value mean 'not solved' (∞)."""
    if v is None:
        return math.inf
    f = float(v)
    return f if math.isfinite(f) else math.inf


def performance_ratios(values: Mapping[str, Mapping[str, float | None]], problems: Sequence[str],
                       methods: Sequence[str], floor: float = 0.0) -> dict[str, dict[str, float]]:
    """r_{p,s} for every problem and method: ``values[p][s]`` is t_{p,s} where s solved p
    (absent, None, NaN or inf: not solved → ∞). Values below ``floor`` are taken as ``floor``
    (an iteration count of 0 — a warm start already optimal — would make every ratio ∞ or
    undefined); the floor must make every finite value positive."""
    out: dict[str, dict[str, float]] = {}
    for p in problems:
        row = values.get(p, {})
        t = {s: _value(row.get(s)) for s in methods}
        t = {s: (max(v, floor) if math.isfinite(v) else v) for s, v in t.items()}
        finite = [v for v in t.values() if math.isfinite(v)]
        if any(v <= 0 for v in finite):
            raise ValueError(f"performance_ratios: problem {p!r} has a value ≤ 0; give a floor > 0 for this metric")
        best = min(finite) if finite else math.inf
        out[p] = {s: (v / best if math.isfinite(v) else math.inf) for s, v in t.items()}
    return out


def performance_profile(values: Mapping[str, Mapping[str, float | None]], problems: Sequence[str],
                        methods: Sequence[str], floor: float = 0.0) -> dict[str, list[list[float]]]:
    """{method: [[τ, ρ(τ)], …]} over ``problems`` (see the module docstring); [] problems give
    ρ = 0 everywhere ([[1.0, 0.0]])."""
    ratios = performance_ratios(values, problems, methods, floor)
    n = len(problems)
    out: dict[str, list[list[float]]] = {}
    for s in methods:
        r = np.sort(np.array([ratios[p][s] for p in problems], dtype=float))
        r = r[np.isfinite(r)]
        points = [[1.0, float(np.sum(r <= 1.0) / n) if n else 0.0]]
        for tau in np.unique(r[r > 1.0]):
            points.append([float(tau), float(np.sum(r <= tau) / n)])
        out[s] = points
    return out


def profile_value(points: Sequence[Sequence[float]], tau: float) -> float:
    """ρ(τ) of a stored profile (its breakpoints): the ρ of the last breakpoint τ_i ≤ τ (0 below τ = 1)."""
    rho = 0.0
    for t, r in points:
        if t <= tau:
            rho = r
        else:
            break
    return float(rho)


def shifted_geometric_mean(values: Iterable[float], shift: float) -> float:
    """(Π (v_i + σ))^{1/n} − σ over the finite values (NaN when there are none); σ = ``shift`` > 0."""
    if not (math.isfinite(shift) and shift > 0):
        raise ValueError(f"shift: must be a finite number > 0, got {shift!r}")
    v = np.array([float(x) for x in values if x is not None and math.isfinite(float(x))], dtype=float)
    if not v.size:
        return math.nan
    if np.any(v + shift <= 0):
        raise ValueError("shifted_geometric_mean: every value must be > −shift")
    return float(np.exp(np.mean(np.log(v + shift))) - shift)


def bootstrap_ratio(baseline: Sequence[float], faster: Sequence[float], resamples: int = 2000, level: float = 0.95,
                    seed: int = 0) -> tuple[float, float, float]:
    """The speed ratio median(baseline)/median(faster) of paired per-instance times (instance i
    solved by both) and its percentile bootstrap interval at ``level``: the instances are
    resampled with replacement, the same indices for both methods (the pairing kept), the
    ratio recomputed ``resamples`` times (numpy PCG64 with ``seed``: the same interval for the
    same data). Returns (ratio, low, high); one instance gives low = high = ratio."""
    a, b = np.asarray(baseline, dtype=float), np.asarray(faster, dtype=float)
    if a.shape != b.shape or a.ndim != 1 or not a.size:
        raise ValueError(f"bootstrap_ratio: expected two paired 1-D samples of equal length, got {a.shape}, {b.shape}")
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b)) and np.all(a > 0) and np.all(b > 0)):
        raise ValueError("bootstrap_ratio: times must be finite and > 0")
    if not 0 < level < 1:
        raise ValueError(f"level: must be in (0, 1), got {level!r}")
    ratio = float(np.median(a) / np.median(b))
    if a.size == 1:
        return ratio, ratio, ratio
    rng = np.random.Generator(np.random.PCG64(seed))
    idx = rng.integers(0, a.size, size=(int(resamples), a.size))
    boot = np.median(a[idx], axis=1) / np.median(b[idx], axis=1)
    lo, hi = np.quantile(boot, [(1 - level) / 2, 1 - (1 - level) / 2])
    return ratio, float(lo), float(hi)
