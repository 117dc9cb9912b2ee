"""Metrics of the identification experiments (thesis chapter 5): identified parameters against
the true ones, and the tracking errors e = q^N − q the thesis reports for the runs made with them.

* :func:`relative_errors` — (θ̂ − θ)/θ per parameter; :func:`worst_relative_error` its largest |·|;
* :func:`error_ranges` — per joint [min, max] of e after a time; :func:`peak_error` the largest
  |e| of such ranges;
* :func:`rms_tracking_error` — per joint √(mean e²) over the whole run;
* :func:`relative_deformation` — RMS(q̈^Def − q̈^Des)/RMS(q̈^Des) after a time (§5.1.2's "extent of
  adaptive deformation").
"""
from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

__all__ = ["relative_errors", "worst_relative_error", "error_ranges", "peak_error", "rms_tracking_error",
           "relative_deformation"]


def relative_errors(names: Sequence[str], estimate, truth) -> dict[str, float]:
    """{name: (θ̂ − θ)/θ} of an estimate against the true parameters (same order as ``names``)."""
    estimate, truth = np.asarray(estimate, float), np.asarray(truth, float)
    return dict(zip(names, ((estimate - truth) / truth).tolist()))


def worst_relative_error(errors: Mapping[str, float]) -> float:
    """max |relative error| over the parameters (or the combinations) of one fit."""
    return max(abs(v) for v in errors.values())


def error_ranges(log, t_from: float = 0.0) -> list[list[float]]:
    """Per joint [min, max] of the tracking error e = q^N − q for t ≥ t_from."""
    e = log["q_nominal"] - log["q"]
    sel = log.time >= t_from
    if not np.any(sel):
        raise ValueError(f"t_from: no samples at or after t = {t_from} (run ends at {log.time[-1] if log.steps else 0})")
    return [[float(e[sel, j].min()), float(e[sel, j].max())] for j in range(e.shape[1])]


def peak_error(ranges: Sequence[Sequence[float]] | None) -> float | None:
    """The largest |e| of per-joint [min, max] ranges (None for a run that has none: it stopped)."""
    return None if ranges is None else max(max(abs(a), abs(b)) for a, b in ranges)


def rms_tracking_error(log) -> list[float]:
    """Per joint √(mean (q^N − q)²) over the whole run."""
    return np.sqrt(np.mean((log["q_nominal"] - log["q"]) ** 2, axis=0)).tolist()


def relative_deformation(log, t_from: float) -> float | None:
    """RMS(q̈^Def − q̈^Des) / RMS(q̈^Des) over t ≥ t_from, all joints together: how much the
    adaptive deformation had to bend the desired acceleration (0: the model needed none). None
    for a run that stopped or has no desired acceleration there."""
    if not log.finite:
        return None
    sel = log.time >= t_from
    des, dfm = np.asarray(log["qdd_desired"])[sel], np.asarray(log["qdd_deformed"])[sel]
    scale = float(np.sqrt(np.mean(des ** 2))) if des.size else 0.0
    return float(np.sqrt(np.mean((dfm - des) ** 2)) / scale) if scale > 0 else None
