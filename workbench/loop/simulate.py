"""Fixed-step closed loop: plant → sensor hook → filter → controller → log.

One step k (t_k = t0 + k·Δt) of :func:`simulate`:

1. read the plant state (q, q̇) at t_k and the realized acceleration q̈^Real of the last step
   (the response to the previous control, fed back by the FPI deformations);
2. ``sensor(k, q)`` → q_o (e.g. :class:`workbench.blocks.sensors.Sensor`, or a callable; default q_o = q);
3. ``filter.step(q_o)`` → (q, q̇, q̈) estimates (e.g. :class:`~workbench.blocks.filters.ThirdOrderLowPass`);
   without a filter the controller gets q_o, the exact q̇ and the last q̈^Real;
4. ``controller.step(t_k, Measurement) -> (Q, signals)``;
5. ``plant.step(Q)``; every signal is logged against t_k.

A controller is any object with ``reset()`` and ``step(t, measurement) -> (Q, dict of signals)``
(e.g. :class:`workbench.blocks.control.ReferenceTracking`, :class:`workbench.loop.rhc.RHCTracking`).

Failures: if a controller signal, the force or the new plant state is non-finite (or exceeds
``divergence_limit``) or the controller raises, the run stops and :class:`RunLog` records the
step, the time, the signal and the reason; the log keeps every step before it.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

__all__ = ["Measurement", "RunLog", "simulate"]


@dataclass
class Measurement:
    """What the controller sees at t_k: q, q̇ and the response q̈ of the previous cycle (None at k = 0)."""

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray | None
    q_measured: np.ndarray | None = None


@dataclass
class RunLog:
    """A closed-loop log: ``time`` (s) and ``signals`` name → array (steps × …), plus metadata.

    coordinates: joint names (the ``joint`` dimension of every nq-sized signal);
    status: "completed" | "stopped"; stop: {"step", "time", "signal", "reason"} when stopped;
    config: the full configuration of the run (saved alongside by :mod:`workbench.loop.log`).
    """

    time: np.ndarray
    signals: dict[str, np.ndarray]
    coordinates: tuple[str, ...]
    dt: float
    status: str = "completed"
    stop: dict[str, Any] | None = None
    config: dict[str, Any] = field(default_factory=dict)
    wall_time: float = 0.0
    step_time: np.ndarray | None = None

    @property
    def steps(self) -> int:
        return int(self.time.size)

    @property
    def finite(self) -> bool:
        return self.status == "completed"

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self.signals:
            raise KeyError(f"signal {name!r} not in the log; logged: {sorted(self.signals)}")
        return self.signals[name]

    def to_dataset(self):
        """The log as an ``xarray.Dataset`` with labelled dimensions (time × joint)."""
        import xarray as xr

        nq = len(self.coordinates)
        data_vars = {}
        for name, arr in self.signals.items():
            if arr.ndim == 1:
                data_vars[name] = (("time",), arr)
            elif arr.ndim == 2 and arr.shape[1] == nq:
                data_vars[name] = (("time", "joint"), arr)
            else:
                dims = ("time",) + tuple(f"{name}_dim{i}" for i in range(1, arr.ndim))
                data_vars[name] = (dims, arr)
        if self.step_time is not None:
            data_vars["step_wall_time"] = (("time",), self.step_time)
        ds = xr.Dataset(data_vars, coords={"time": self.time, "joint": list(self.coordinates)})
        ds["time"].attrs["units"] = "s"
        ds.attrs.update({"dt": self.dt, "status": self.status, "wall_time_s": self.wall_time})
        if self.stop:
            ds.attrs.update({f"stop_{k}": str(v) for k, v in self.stop.items()})
        return ds

    def summary(self) -> str:
        s = f"{self.steps} steps, dt = {self.dt:g} s, {self.status}"
        if self.stop:
            s += (f": stopped at step {self.stop['step']} (t = {self.stop['time']:.6g} s), "
                  f"signal {self.stop['signal']!r}: {self.stop['reason']}")
        return s


def _call_sensor(sensor, k: int, q: np.ndarray) -> np.ndarray:
    if sensor is None:
        return q
    fn = getattr(sensor, "measure", sensor)
    return np.asarray(fn(k, q), dtype=float).reshape(-1)


def simulate(plant, controller, steps: int, x0: Sequence[float] | None = None, *, sensor=None, filter=None,
             t0: float = 0.0, divergence_limit: float = 1e12, progress: bool | str = True,
             config: dict | None = None, callback: Callable[[int, dict], None] | None = None) -> RunLog:
    """Run the fixed-step closed loop for ``steps`` steps of ``plant.dt``; see the module docstring.

    plant: a :class:`workbench.blocks.plant.Plant` (reset to x0 when given); controller: see module doc;
    sensor: ``sensor.measure(k, q)`` or ``sensor(k, q)`` (None: exact q); filter: object with
    ``reset()`` and ``step(q_o) -> (q, q̇, q̈)`` (None: no filter); progress: show a tqdm bar
    (a string is used as its label); config: stored in the log; callback(k, row) after each step.
    """
    if isinstance(steps, bool) or int(steps) != steps or steps < 1:
        raise ValueError(f"steps: must be a positive integer, got {steps!r}")
    steps = int(steps)
    if not (math.isfinite(divergence_limit) and divergence_limit > 0):
        raise ValueError(f"divergence_limit: must be a finite number > 0, got {divergence_limit}")
    dt = float(plant.dt)
    if x0 is not None:
        plant.reset(x0)
    else:
        plant.reset(plant.x)
    if hasattr(controller, "prepare"):  # build/compile solvers before the clock starts
        controller.prepare()
    controller.reset()
    if filter is not None:
        filter.reset()
    arrays: dict[str, np.ndarray] = {}
    times = t0 + dt * np.arange(steps)
    step_time = np.full(steps, np.nan)
    status, stop = "completed", None
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=steps, desc=progress if isinstance(progress, str) else "simulate", leave=False,
                   mininterval=0.5)
    start = time.perf_counter()
    done = 0

    def record(k: int, row: dict) -> None:
        for name, value in row.items():
            val = np.asarray(value, dtype=float)
            if name not in arrays:
                arrays[name] = np.full((steps,) + val.shape, np.nan)
            arrays[name][k] = val

    # Hot path (steps k ≥ 1): once the first row is known, every signal of that row is a view
    # into one preallocated (steps × width) block, so a step's row is written in place and both
    # finiteness/divergence checks are one max|·| over a contiguous slice. A step whose signal
    # names differ from the first row's takes the general path above (same results either way).
    layout: dict | None = None

    def make_row(q, qd, q_o, meas, signals: dict, Q) -> dict:
        row = {"q": q, "qd": qd, "q_measured": q_o, "q_estimated": meas.q, "qd_estimated": meas.qd}
        row.update({f"ctrl_{n}" if n in row else n: v for n, v in signals.items()})
        row["force_command"] = Q
        return row

    def make_layout(row: dict, signal_names: list, after_names: list) -> dict | None:
        names = tuple(row)
        ctrl = ["q", "qd", "q_measured", "q_estimated", "qd_estimated"] + signal_names + ["force_command"]
        # only a row whose names are exactly these, all distinct (no ctrl_ renaming, nothing overwritten)
        if list(names) != ctrl + after_names or len(set(names)) != len(names):
            return None
        n_ctrl = len(ctrl)
        shapes = [np.asarray(v, dtype=float).shape for v in row.values()]
        sizes = [int(np.prod(sh)) for sh in shapes]
        nx = int(np.asarray(plant.x).size)
        width = sum(sizes) + nx  # the last nx columns: scratch for the x_next check (not logged)
        block = np.full((steps, width), np.nan)
        views, offset = [], 0
        for shape, size in zip(shapes, sizes):
            views.append(block[:, offset:offset + size].reshape((steps,) + shape))
            offset += size
        for name, view in zip(names, views):
            arrays[name] = view
        return {"signal_names": tuple(signal_names), "after_names": tuple(after_names), "block": block,
                "ctrl_views": views[:5] + views[n_ctrl - 1:n_ctrl], "signal_views": views[5:n_ctrl - 1],
                "after_views": views[n_ctrl:], "ctrl_width": sum(sizes[:n_ctrl]), "nx": nx}

    def bad(row: dict) -> tuple[str, str] | None:
        # one vectorised check per step; the per-signal search only runs when something is wrong
        flat = np.concatenate([np.ravel(np.asarray(v, dtype=float)) for v in row.values()])
        with np.errstate(invalid="ignore"):
            peak = float(np.max(np.abs(flat))) if flat.size else 0.0
        if peak <= divergence_limit:  # False for NaN
            return None
        for name, value in row.items():
            val = np.asarray(value, dtype=float)
            if not np.all(np.isfinite(val)):
                return name, "non-finite value"
            if np.any(np.abs(val) > divergence_limit):
                return name, f"diverged (|value| > {divergence_limit:g})"
        return None

    for k in range(steps):
        t = times[k]
        tic = time.perf_counter()
        q, qd = plant.q.copy(), plant.qd.copy()
        qdd_prev = plant.qdd_real.copy() if k > 0 else None
        try:
            q_o = _call_sensor(sensor, k, q)
            if filter is not None:
                qs, qds, qdds = filter.step(q_o)
                meas = Measurement(np.asarray(qs, float), np.asarray(qds, float),
                                   np.asarray(qdds, float) if k > 0 else None, q_o)
            else:
                meas = Measurement(q_o, qd, qdd_prev, q_o)
            Q, signals = controller.step(t, meas)
            Q = np.asarray(Q, dtype=float).reshape(-1)
        except Exception as exc:  # a controller failure stops the run but keeps the log
            status, stop = "stopped", {"step": k, "time": float(t), "signal": "controller",
                                       "reason": f"{type(exc).__name__}: {exc}"}
            break
        fast = layout is not None and tuple(signals) == layout["signal_names"]
        if fast:  # the first row's layout: write in place, check one slice (see make_layout)
            row = None
            line = layout["block"][k]
            v = layout["ctrl_views"]
            v[0][k], v[1][k], v[2][k], v[3][k], v[4][k], v[-1][k] = q, qd, q_o, meas.q, meas.qd, Q
            for view, value in zip(layout["signal_views"], signals.values()):
                view[k] = value
            peak = float(np.abs(line[:layout["ctrl_width"]]).max())  # NaN-propagating, no warning
            problem = None if peak <= divergence_limit else bad(make_row(q, qd, q_o, meas, signals, Q))
        else:
            row = make_row(q, qd, q_o, meas, signals, Q)
            problem = bad(row)
        if problem is None:
            try:
                plant.step(Q)
            except Exception as exc:
                status, stop = "stopped", {"step": k, "time": float(t), "signal": "plant",
                                           "reason": f"{type(exc).__name__}: {exc}"}
                break
            after = {"force_applied": plant.applied_force, "qdd_real": plant.qdd_real,
                     "disturbance_force": plant.disturbance_force, **plant.hidden_state()}
            if fast and tuple(after) == layout["after_names"]:
                for view, value in zip(layout["after_views"], after.values()):
                    view[k] = value
                line[-layout["nx"]:] = plant.x
                peak = float(np.abs(line[layout["ctrl_width"]:]).max())
                if not peak <= divergence_limit:  # NaN too: the named search
                    problem = bad({**after, "x_next": plant.x})
                if callback is not None:
                    row = make_row(q, qd, q_o, meas, signals, Q)
                    row.update(after)
            else:
                if row is None:
                    row = make_row(q, qd, q_o, meas, signals, Q)
                row.update(after)
                problem = bad({**after, "x_next": plant.x})  # the controller's part was checked above
                fast = False
        if problem is not None:
            status, stop = "stopped", {"step": k, "time": float(t), "signal": problem[0], "reason": problem[1]}
            break
        if not fast:
            if k == 0:
                layout = make_layout(row, list(signals), list(after))
            record(k, row)  # into the block's views where the layout holds the name
        step_time[k] = time.perf_counter() - tic
        done = k + 1
        if callback is not None:
            callback(k, row)
        if bar is not None:
            bar.update(1)
    wall = time.perf_counter() - start
    if bar is not None:
        bar.close()
    signals = {n: np.ascontiguousarray(a[:done]) for n, a in arrays.items()}
    log = RunLog(times[:done], signals, tuple(plant.model.coordinates), dt, status, stop,
                 dict(config or {}), wall, step_time[:done])
    if stop is not None:
        import warnings
        warnings.warn(f"simulation stopped: {log.summary()}", RuntimeWarning, stacklevel=2)
    return log
