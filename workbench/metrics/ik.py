"""Metrics of an inverse-kinematics run: the jumps in the joint rates, the ``--json`` summary of
one run and its diagnostics, read from the IK log (the dict of :func:`workbench.loop.ik.run.run_ik`,
or the arrays of its saved ``log-IKMETHOD.npz``).

* :func:`detect_jumps`, :func:`limit_events` — the rate jumps and the limit crossings of §2.2.3;
* :func:`max_joint_rates`, :func:`peak_position_error` — per-joint rate peaks, the largest position error;
* :func:`summarize`, :func:`diagnostics` — a run's ``--json`` summary and what lies beyond it.

§2.2.3 names the jumps of the joint rates ξ̇ (Figs. 2.17, 2.18) but gives no criterion:
:func:`detect_jumps` states the one used here.
"""
from __future__ import annotations

import numpy as np

__all__ = ["SUMMARY_KEYS", "detect_jumps", "limit_events", "max_joint_rates", "peak_position_error", "summarize",
           "diagnostics"]


def detect_jumps(qdot: np.ndarray, factor: float = 10.0, floor: float = 1e-3, merge: int = 5,
                 skip: int = 5, relative: float = 0.1) -> list[dict]:
    """Jumps in the joint rates: step k (1-based, the thesis counts steps from 1) and joint j
    (1-based) where |ξ̇_j(k) − ξ̇_j(k−1)| > max(factor × median_k |Δξ̇_j|, relative × max_k |ξ̇_j|, floor)
    — large against the joint's usual step-to-step change *and* against its own rate scale, so
    the small fluctuation the reduced gradient leaves inside the G ≤ μ band is not a "jump".
    Reading (stated): the thesis names the jumps but no criterion; this robust threshold is ours.
    Flags of one joint within ``merge`` steps are merged into the first. The first ``skip``
    changes (the start from rest, warm start ξ̇ = 0) are not flagged."""
    qdot = np.asarray(qdot, float)
    if qdot.ndim != 2 or qdot.shape[0] < 3:
        return []
    d = np.abs(np.diff(qdot, axis=0))
    jumps: list[dict] = []
    for j in range(qdot.shape[1]):
        threshold = max(factor * float(np.median(d[:, j])), relative * float(np.abs(qdot[:, j]).max()), floor)
        last = -10 ** 9
        for k in np.nonzero(d[:, j] > threshold)[0]:
            if k < skip:
                continue
            if k - last > merge:
                jumps.append({"step": int(k) + 2, "joint": j + 1, "size": float(qdot[k + 1, j] - qdot[k, j])})
            last = k
    jumps.sort(key=lambda x: (x["step"], x["joint"]))
    return jumps


#: the keys of an IK run's summary (``workbench simulate arm-ik-… --json``), in order
SUMMARY_KEYS = ("scenario", "method", "steps", "position_error_range_m", "orientation_error_max", "max_joint_rate",
                "jumps", "solve_time_median_s")


def summarize(log: dict, scenario: str, ik_method: str, jump_factor: float = 10.0) -> dict:
    """The --json summary of one run, exactly :data:`SUMMARY_KEYS` (``method``: the IK method's
    name). Diagnostics (status counts, iterations, singularity minima, jump sizes) are in
    :func:`diagnostics`."""
    s = _summary(log, scenario, ik_method, jump_factor)
    s.pop("extra")
    return s


def diagnostics(log: dict, jump_factor: float = 10.0) -> dict:
    """Run diagnostics beyond the --json keys."""
    return _summary(log, "", "", jump_factor)["extra"]


def _summary(log: dict, scenario: str, ik_method: str, jump_factor: float) -> dict:
    pe = np.asarray(log["position_error"])
    oe = np.asarray(log["orientation_error"])
    qd = np.asarray(log["qdot"])
    steps = int(pe.shape[0]) if pe.ndim == 2 else 0
    jumps = detect_jumps(qd, jump_factor)
    status = {}
    for s in log["status"]:
        status[s] = status.get(s, 0) + 1
    return {
        "scenario": scenario,
        "method": ik_method,
        "steps": steps,
        "position_error_range_m": [float(pe.min()), float(pe.max())] if steps else [None, None],
        "orientation_error_max": float(np.abs(oe).max()) if steps else None,
        "max_joint_rate": float(np.abs(qd).max()) if steps else None,
        "jumps": [{"step": j["step"], "joint": j["joint"]} for j in jumps],
        "solve_time_median_s": float(np.median(log["solve_time"])) if steps else None,
        "extra": {
            "stopped": log.get("stopped", ""),
            "status_counts": status,
            "iterations_median": float(np.median(log["iterations"])) if steps else None,
            "sigma_min_min": float(np.min(log["sigma_min"])) if steps else None,
            "manipulability_min": float(np.min(log["manipulability"])) if steps else None,
            "position_error_norm_max_m": float(np.linalg.norm(pe, axis=1).max()) if steps else None,
            "joint_range": [float(np.asarray(log["q"]).min()), float(np.asarray(log["q"]).max())] if steps else None,
            "jump_sizes": [round(j["size"], 6) for j in jumps],
        },
    }


def limit_events(q, qdot, bound: float) -> list[dict]:
    """The steps (1-based, as the thesis counts) at which a joint leaves its safe range
    [−bound, bound] (§2.2.2's Δ_i): {"step", "joint", "limit": "lower"|"upper"}, in step order.
    §2.2.3 ties the rate jumps to these events ("when the realized trajectory for any joint hits
    the lower permitted limits and where the velocity is in the appropriate direction")."""
    q = np.asarray(q, float)
    events = []
    if q.ndim != 2 or q.shape[0] < 2:
        return events
    for j in range(q.shape[1]):
        for name, outside in (("lower", q[:, j] < -bound), ("upper", q[:, j] > bound)):
            for k in np.nonzero(outside[1:] & ~outside[:-1])[0]:
                events.append({"step": int(k) + 2, "joint": j + 1, "limit": name})
    events.sort(key=lambda e: (e["step"], e["joint"]))
    return events


def max_joint_rates(qdot) -> np.ndarray:
    """Per joint the largest |ξ̇_j| of a run (Fig. 3.39's per-joint comparison of two settings)."""
    return np.abs(np.asarray(qdot, float)).max(axis=0)


def peak_position_error(position_error_range_m) -> float:
    """The largest |Cartesian position error| of a run from its [min, max] range (the summary's
    ``position_error_range_m``) [m]."""
    lo, hi = position_error_range_m
    return max(abs(lo), abs(hi))
