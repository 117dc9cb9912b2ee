"""One noisy tracking run judged by its errors: a :class:`TrackingLoop` (plant, sensor, filter,
controller) run by :func:`workbench.loop.simulate.simulate`, reduced by :func:`run_tracking` to
the plain dict a study stores — metrics on the true state and on the estimate, filter failures,
divergence, and a decimated trace for the figures."""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

__all__ = ["TrackingLoop", "run_tracking", "TRACE_SIGNALS"]

#: signals kept in a run's decimated trace (first coordinate)
TRACE_SIGNALS = ("q", "qd", "q_estimated", "qd_estimated", "q_nominal", "qd_nominal", "q_measured")


@dataclass
class TrackingLoop:
    """The blocks of one run: ``filter`` may be None; ``config`` is stored in the log."""

    plant: Any
    sensor: Any
    filter: Any
    controller: Any
    steps: int
    config: dict = field(default_factory=dict)


def run_tracking(loop: TrackingLoop, transient: float, divergence_error: float = 1.0, trace_every: int = 0,
                 keep_log: bool = False) -> dict:
    """Run ``loop`` and judge it.

    transient [s]: omitted from the metrics; divergence_error [m]: a run whose true |q^N − q|
    exceeds it after the transient counts as diverged, as does one the driver stopped (its
    1e6 divergence limit); trace_every > 0: keep every n-th sample of :data:`TRACE_SIGNALS`;
    keep_log: return the log itself under ``"log"``. Returns status, stop, steps, filter
    failures/resets/report, diverged (+ divergence: why), metrics, the transient they omit and
    sim_wall_time.
    """
    from workbench.loop.simulate import simulate
    from workbench.metrics.closed_loop import tracking_metrics

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        log = simulate(loop.plant, loop.controller, loop.steps, sensor=loop.sensor, filter=loop.filter,
                       progress=False, divergence_limit=1e6, config=loop.config)
    diag = loop.filter.diagnostics() if hasattr(loop.filter, "diagnostics") else None
    result = {"status": log.status, "stop": log.stop, "steps": log.steps,
              "filter_failures": diag["failures"] if diag else 0, "filter_resets": diag["resets"] if diag else 0,
              "filter_report": diag["report"] if diag else None, "sim_wall_time": log.wall_time}
    complete = log.status == "completed" and log.steps == loop.steps
    metrics = tracking_metrics(log, transient) if log.steps and log.time[-1] >= transient else {}
    too_big = bool(metrics) and metrics["true"]["max_abs_q"] > divergence_error
    result["diverged"] = (not complete) or too_big
    if result["diverged"]:
        result["divergence"] = (log.summary() if not complete else
                                f"|q^N − q| reached {metrics['true']['max_abs_q']:.3g} m > {divergence_error:g} m")
    result["metrics"] = metrics
    result["transient"] = float(transient)
    if trace_every > 0 and log.steps:
        sl = slice(0, None, int(trace_every))
        result["trace"] = {"t": log.time[sl], **{k: log[k][sl, 0] for k in TRACE_SIGNALS}}
    if keep_log:
        result["log"] = log
    return result
