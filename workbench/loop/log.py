"""Closed-loop logs: the :class:`RunLog` and its files on disk (its metrics:
:mod:`workbench.metrics.closed_loop`).

* :class:`RunLog` — what :func:`workbench.loop.simulate.simulate` returns: time, signals by name
  (the names of :mod:`workbench.loop.signals`), status and stop record, configuration.
* :func:`save_log` writes a RunLog as ``NAME.nc`` (xarray/netCDF,
  labelled time × joint) and its full configuration as ``NAME.config.json``; both atomically
  (written to a temporary file in the same folder, then renamed), so a file is complete or absent.
* :func:`load_log` reads them back into a RunLog.
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from workbench.core.io import atomic_write_json, atomic_write_with, to_jsonable
from workbench.loop.signals import SIGNALS

__all__ = ["RunLog", "save_log", "load_log"]


@dataclass
class RunLog:
    """A closed-loop log: ``time`` (s) and ``signals`` name → array (steps × …), plus metadata.

    coordinates: joint names (the ``joint`` dimension of every nq-sized signal);
    status: "completed" | "stopped"; stop: {"step", "time", "signal", "reason"} when stopped;
    config: the full configuration of the run (saved alongside by :func:`save_log`), with
    ``"loop"``: the stepper that ran it; step_time: wall time of every step (s).
    A text signal (e.g. an IK solve's status) is an array of strings.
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
        """The log as an ``xarray.Dataset`` with labelled dimensions (time × joint); every signal
        of :data:`~workbench.loop.signals.SIGNALS` carries its meaning and unit as attributes."""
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
        for name in self.signals:
            if name in SIGNALS:
                ds[name].attrs.update({"long_name": SIGNALS[name].meaning, "units": SIGNALS[name].unit})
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


def save_log(log: RunLog, folder: str | os.PathLike, name: str = "log", config: dict | None = None) -> Path:
    """Write ``folder/NAME.nc`` and ``folder/NAME.config.json`` atomically; returns the .nc path."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    cfg = {**log.config, **(config or {})}
    meta = {"config": cfg, "status": log.status, "stop": log.stop, "dt": log.dt, "steps": log.steps,
            "coordinates": list(log.coordinates), "wall_time_s": log.wall_time}
    ds = log.to_dataset()
    ds.attrs["config_json"] = json.dumps(to_jsonable(cfg))
    path = atomic_write_with(folder / f"{name}.nc", ds.to_netcdf)
    atomic_write_json(folder / f"{name}.config.json", meta)
    return path


#: NAME.config.json beside a log NAME.nc, as :func:`save_log` writes it (read back through it)
LOG_META = {"type": "object", "properties": {
    "config": {"type": "object"}, "status": {"type": "string"}, "stop": {"type": ["object", "null"]},
    "dt": {"type": "number"}, "steps": {"type": "integer"}, "coordinates": {"type": "array", "items": {"type": "string"}},
    "wall_time_s": {"type": "number"}}}


def load_log(folder: str | os.PathLike, name: str = "log") -> RunLog:
    """Read a log written by :func:`save_log` (signals, time, coordinates, status, configuration)."""
    import xarray as xr

    from workbench.core.boundary.schemas import read_json

    folder = Path(folder)
    path = folder / f"{name}.nc"
    if not path.is_file():
        raise ValueError(f"folder: no log {path}")
    meta_path = folder / f"{name}.config.json"
    meta: dict[str, Any] = read_json(meta_path, LOG_META) if meta_path.is_file() else {}
    try:
        with xr.open_dataset(path) as ds:
            ds = ds.load()
    except (OSError, ValueError, RuntimeError) as exc:  # truncated, not netCDF, or another format
        raise ValueError(f"{path}: not a readable log ({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''})") from None
    missing = [k for k in ("time", "joint") if k not in ds.coords] + ([] if "dt" in ds.attrs else ["dt (attribute)"])
    if missing:
        raise ValueError(f"{path}: not a workbench log: missing {', '.join(missing)}")
    step_time = ds["step_wall_time"].values if "step_wall_time" in ds else None
    signals = {n: ds[n].values for n in ds.data_vars if n != "step_wall_time"}
    cfg = meta.get("config") or json.loads(ds.attrs.get("config_json", "{}"))
    return RunLog(ds["time"].values, signals, tuple(str(j) for j in ds["joint"].values), float(ds.attrs["dt"]),
                  meta.get("status", ds.attrs.get("status", "completed")), meta.get("stop"), cfg,
                  float(meta.get("wall_time_s", ds.attrs.get("wall_time_s", 0.0))), step_time)

