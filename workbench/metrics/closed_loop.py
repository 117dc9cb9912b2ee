"""Metrics of a closed-loop log (a :class:`~workbench.loop.log.RunLog`: ``time``, ``signals``
by name, ``coordinates``, ``status``): tracking errors and what the closed-loop summaries report.

* per joint, optionally after an initial transient: :func:`rms`, :func:`mae`, :func:`mse`,
  :func:`value_range` and all of them at once, :func:`error_metrics`;
* :func:`summarize` — the summary of a closed-loop run, exactly :data:`SUMMARY_KEYS`;
  :func:`extra_metrics` — error ranges, MAE/MSE, the optimisation's forces, solve-time
  percentiles and peaks (``metrics.json``);
* :func:`tracking_metrics` — a noisy run's errors on the true state and on the estimate (§4.5.2);
* :func:`signal_range`, :func:`signal_mean`, :func:`max_abs_signal` — a signal's range, its mean,
  its peak |·| per coordinate (optionally after the start of the run);
* :func:`max_abs_difference` — the largest difference of one signal between two runs.

Errors are target − actual: e = q^N − q (nominal), q^O − q (optimised trajectory).
"""
from __future__ import annotations

from typing import Any, Mapping

import numpy as np

__all__ = ["rms", "mae", "mse", "value_range", "error_metrics", "tracking_error", "SUMMARY_KEYS", "summarize",
           "extra_metrics", "ERROR_MEASURES", "tracking_metrics", "signal_range", "signal_mean", "max_abs_signal",
           "max_abs_difference"]

#: the keys of a closed-loop summary (``workbench simulate NAME --json``), in order
SUMMARY_KEYS = ("scenario", "steps", "dt", "wall_time_s", "failed_solves", "solve_time_median_s",
                "rms_error_optimized", "rms_error_nominal", "max_abs_force", "finite")

#: error_on → (position signal, velocity signal) compared with q^N, q̇^N
ERROR_MEASURES: dict[str, tuple[str, str]] = {"true": ("q", "qd"), "estimate": ("q_estimated", "qd_estimated")}


def _window(err, time, skip: float) -> np.ndarray:
    err = np.asarray(err, float)
    if skip and time is not None:
        err = err[np.asarray(time) >= time[0] + skip]
    if err.size == 0:
        raise ValueError("skip: the transient to skip covers the whole run")
    return err


def rms(err, time=None, skip: float = 0.0) -> np.ndarray:
    """Root mean square per joint, √(mean e²), for t ≥ t₀ + ``skip``."""
    e = _window(err, time, skip)
    return np.sqrt(np.mean(e**2, axis=0))


def mse(err, time=None, skip: float = 0.0) -> np.ndarray:
    """Mean squared error per joint."""
    e = _window(err, time, skip)
    return np.mean(e**2, axis=0)


def mae(err, time=None, skip: float = 0.0) -> np.ndarray:
    """Mean absolute error per joint."""
    e = _window(err, time, skip)
    return np.mean(np.abs(e), axis=0)


def value_range(err, time=None, skip: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(min, max) per joint — the error ranges the thesis quotes (e.g. −0.01…0.0075 m)."""
    e = _window(err, time, skip)
    return np.min(e, axis=0), np.max(e, axis=0)


def error_metrics(err, time=None, skip: float = 0.0) -> dict[str, list]:
    """{"rms", "mae", "mse", "min", "max"} per joint, as lists (JSON-ready)."""
    lo, hi = value_range(err, time, skip)
    return {"rms": rms(err, time, skip).tolist(), "mae": mae(err, time, skip).tolist(),
            "mse": mse(err, time, skip).tolist(), "min": lo.tolist(), "max": hi.tolist()}


def tracking_error(log, target: str = "q_optimized", actual: str = "q") -> np.ndarray:
    """target − actual (e.g. q^O − q, q^N − q) from a log."""
    return np.asarray(log[target]) - np.asarray(log[actual])


def _error(log, target: str) -> np.ndarray:
    """target − q, with q^N standing in for a target the log does not carry (plain tracking of q^N)."""
    return tracking_error(log, target if target in log.signals else "q_nominal", "q")


def summarize(log, scenario: str) -> dict:
    """The summary of one closed-loop run, exactly :data:`SUMMARY_KEYS`: RMS of q^O − q and q^N − q
    and max |F| exerted per joint (None for an empty log), failed RHC solves and their median time
    (0 without an RHC), finite = the run completed."""
    has = log.steps > 0
    nq = len(log.coordinates)
    st = log.signals.get("solve_time")
    failed = log.signals.get("solve_failed")
    return {
        "scenario": scenario,
        "steps": int(log.steps),
        "dt": float(log.dt),
        "wall_time_s": float(log.wall_time),
        "failed_solves": int(np.sum(failed)) if failed is not None else 0,
        "solve_time_median_s": float(np.median(st)) if st is not None and st.size else 0.0,
        "rms_error_optimized": rms(_error(log, "q_optimized")).tolist() if has else [None] * nq,
        "rms_error_nominal": rms(_error(log, "q_nominal")).tolist() if has else [None] * nq,
        "max_abs_force": np.max(np.abs(log["force_applied"]), axis=0).tolist() if has else [None] * nq,
        "finite": bool(log.finite),
    }


def extra_metrics(log, skip: float = 0.0) -> dict:
    """The further numbers of a closed-loop run (``metrics.json``): error ranges / MAE / MSE after
    ``skip`` [s], the optimisation's forces, solve-time percentiles, peaks and ranges of the
    controller's internal signals."""
    out: dict[str, Any] = {"status": log.status, "stop": log.stop}
    if log.steps == 0:
        return out
    t = log.time
    out["error_nominal"] = error_metrics(_error(log, "q_nominal"), t, skip)
    if "q_optimized" in log.signals:
        out["error_optimized"] = error_metrics(_error(log, "q_optimized"), t, skip)
        out["error_nominal_vs_optimized"] = error_metrics(log["q_nominal"] - log["q_optimized"], t, skip)
        out["max_abs_force_optimized"] = np.max(np.abs(log["force_optimized"]), axis=0).tolist()
    if "q_smoothed" in log.signals:
        out["error_smoothed"] = error_metrics(log["q_smoothed"] - log["q"], t, skip)
    if "solve_time" in log.signals:
        st = log["solve_time"]
        out["solve_time_s"] = {"median": float(np.median(st)), "p90": float(np.percentile(st, 90)),
                               "p99": float(np.percentile(st, 99)), "max": float(np.max(st)),
                               "mean": float(np.mean(st)), "total": float(np.sum(st))}
        out["solve_converged_fraction"] = float(np.mean(log["solve_converged"]))
        out["solve_iterations_mean"] = float(np.mean(log["solve_iterations"]))
    for name in ("qdd_deformed", "qdd_model_input", "error_integral", "force_computed", "force_applied",
                 "friction_z", "friction_force"):
        if name in log.signals:
            out[f"max_abs_{name}"] = np.max(np.abs(log[name]), axis=0).tolist()
    if "friction_z" in log.signals:
        out["friction_z_range"] = list(signal_range(log, "friction_z"))
    if "weight" in log.signals:
        out["weight_range"] = list(signal_range(log, "weight"))
    return out


def tracking_metrics(log, transient: float, measures: Mapping[str, tuple[str, str]] = ERROR_MEASURES) -> dict:
    """{error_on: {mae_q, mse_q, mae_qd, mse_qd, max_abs_q, max_abs_qd}} of e = q^N − q and
    ė = q̇^N − q̇ for t ≥ t₀ + ``transient`` [s] (the thesis omits the "initial transient parts",
    §4.5.2), first coordinate; ``measures`` names the signals compared with ``q_nominal`` and
    ``qd_nominal`` (default: the true plant state and the filter's estimate)."""
    out = {}
    for err, (qk, qdk) in measures.items():
        e = tracking_error(log, "q_nominal", qk)
        ed = tracking_error(log, "qd_nominal", qdk)
        sel = log.time >= log.time[0] + transient
        out[err] = {"mae_q": float(mae(e, log.time, transient)[0]), "mse_q": float(mse(e, log.time, transient)[0]),
                    "mae_qd": float(mae(ed, log.time, transient)[0]), "mse_qd": float(mse(ed, log.time, transient)[0]),
                    "max_abs_q": float(np.max(np.abs(e[sel]))), "max_abs_qd": float(np.max(np.abs(ed[sel])))}
    return out


def signal_range(log, name: str) -> tuple[float, float]:
    """(min, max) of a logged signal over the whole run and every coordinate."""
    values = np.asarray(log[name], float)
    return float(np.min(values)), float(np.max(values))


def signal_mean(log, name: str) -> float:
    """The mean of a logged signal over the whole run and every coordinate (e.g. λ(t) of §3.5 step 5)."""
    return float(np.mean(np.asarray(log[name], float)))


def max_abs_signal(log, name: str, skip_fraction: float = 0.0) -> np.ndarray:
    """max |signal| per coordinate over the samples from ⌊n·``skip_fraction``⌋ on (n samples; 0.5:
    the second half, past a start from rest) — e.g. the peak optimised force F^O of each joint."""
    if not 0.0 <= skip_fraction < 1.0:
        raise ValueError(f"skip_fraction: must be in [0, 1), got {skip_fraction}")
    values = np.abs(np.asarray(log[name], float))
    return values[int(values.shape[0] * skip_fraction):].max(axis=0)


def max_abs_difference(a, b) -> float:
    """max |a − b| of one signal from two runs of the same length (NaN when the shapes differ)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b))) if a.shape == b.shape else float("nan")
