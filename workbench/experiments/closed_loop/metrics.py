"""Tracking metrics of a closed-loop log: MAE/MSE/max of the position and velocity errors after
an initial transient, on any pair of signals (the true state, or a method's own estimate)."""
from __future__ import annotations

from typing import Mapping

import numpy as np

__all__ = ["ERROR_MEASURES", "tracking_metrics"]

#: error_on → (position signal, velocity signal) compared with q^N, q̇^N
ERROR_MEASURES: dict[str, tuple[str, str]] = {"true": ("q", "qd"), "estimate": ("q_estimated", "qd_estimated")}


def tracking_metrics(log, transient: float, measures: Mapping[str, tuple[str, str]] = ERROR_MEASURES) -> dict:
    """{error_on: {mae_q, mse_q, mae_qd, mse_qd, max_abs_q, max_abs_qd}} of e = q^N − q and
    ė = q̇^N − q̇ for t ≥ t₀ + ``transient`` [s] (the thesis omits the "initial transient parts",
    §4.5.2), first coordinate; ``measures`` names the signals compared with ``q_nominal`` and
    ``qd_nominal`` (default: the true plant state and the filter's estimate)."""
    from workbench.loop.log import mae, mse, tracking_error

    out = {}
    for err, (qk, qdk) in measures.items():
        e = tracking_error(log, "q_nominal", qk)
        ed = tracking_error(log, "qd_nominal", qdk)
        sel = log.time >= log.time[0] + transient
        out[err] = {"mae_q": float(mae(e, log.time, transient)[0]), "mse_q": float(mse(e, log.time, transient)[0]),
                    "mae_qd": float(mae(ed, log.time, transient)[0]), "mse_qd": float(mse(ed, log.time, transient)[0]),
                    "max_abs_q": float(np.max(np.abs(e[sel]))), "max_abs_qd": float(np.max(np.abs(ed[sel])))}
    return out
