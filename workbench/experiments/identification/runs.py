"""The closed-loop runs and measures of the identification experiments (thesis chapter 5).

The blocks (:mod:`workbench.blocks.identification`: cost, PSO (5.2), baselines,
identifiability, the online-PSO controller) never run a loop; this module builds the loops
they take part in and drives them through :func:`workbench.loop.simulate.simulate`:

* :func:`track` — one tracking run: exact plant, PID kinematic block (3.3), an FPI deformation
  (or none: the non-adaptive CTC) and CTC with approximate parameters (§5.2.3 II);
* :func:`run_online` — the same loop with the online PSO of §5.1.2 replacing the model;
* :func:`error_ranges_or_none` — the tracking-error ranges reported
  (:func:`workbench.metrics.identification.error_ranges`), or None for a run that stopped;
* :func:`save_log` / :func:`load_data` — a run's visited points to and from disk
  (``workbench identify MODEL --log RUN``).
"""
from __future__ import annotations

import io as _io
import sys
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from workbench.blocks.control import AdaptiveTracker, ComputedTorque, KinematicBlock, ReferenceTracking
from workbench.blocks.control.fpi import Deformation
from workbench.blocks.identification.cost import IdentificationCost, IdentificationData
from workbench.blocks.identification.offline import data_from_log
from workbench.blocks.identification.online import OnlineIdentification
from workbench.blocks.plant import Plant
from workbench.core.model import Model
from workbench.loop.simulate import RunLog, simulate
from workbench.metrics.identification import error_ranges

__all__ = ["track", "run_online", "error_ranges_or_none", "save_log", "load_data"]


def track(model: Model, reference: Callable[[float], tuple], parameters, deformation: Deformation | None, *,
          steps: int, dt: float, x0: Sequence[float], Lambda: float, progress: bool | str = True,
          label: str = "") -> RunLog:
    """One tracking run: exact plant, PID kinematic block (3.3), ``deformation`` (None: the
    non-adaptive CTC) and CTC with the approximate ``parameters``."""
    tracker = AdaptiveTracker(KinematicBlock(Lambda, dt, model.nq, "PID"), ComputedTorque(model, parameters),
                              deformation)
    controller = ReferenceTracking(tracker, reference)
    plant = Plant(model, dt, "exact")
    return simulate(plant, controller, steps, x0, progress=progress or False,
                    config={"label": label, "plant": plant.config(), "controller": controller.config()})


def run_online(model: Model, reference: Callable[[float], tuple], deformation: Deformation, *, steps: int,
               dt: float, x0: Sequence[float], Lambda: float, approximate: str = "approximate",
               identified: Sequence[str] | None = None, bounds_factors: tuple[float, float] = (0.2, 5.0),
               progress: bool | str = True, **online_options) -> tuple[RunLog, OnlineIdentification]:
    """§5.1.2: plant (exact variant), PID kinematic block, ``deformation`` + CTC (``approximate``)
    and the online PSO (:class:`OnlineIdentification`, ``online_options``), simulated for
    ``steps`` steps; the search box is ``bounds_factors`` × the approximate model."""
    cost = IdentificationCost(model, identified, base=approximate)
    theta_hat = cost.theta_of(approximate)
    lo_f, hi_f = bounds_factors
    if not 0 < lo_f < 1 < hi_f:
        raise ValueError(f"bounds_factors: expected 0 < low < 1 < high, got {bounds_factors}")
    tracker = AdaptiveTracker(KinematicBlock(Lambda, dt, model.nq, "PID"), ComputedTorque(model, approximate),
                              deformation)
    controller = OnlineIdentification(ReferenceTracking(tracker, reference), cost, theta_hat * lo_f,
                                      theta_hat * hi_f, **online_options)
    plant = Plant(model, dt, "exact")
    log = simulate(plant, controller, steps, x0, progress=progress, callback=controller.observe,
                   config={"plant": plant.config(), "controller": controller.config()})
    return log, controller


def error_ranges_or_none(log: RunLog, t_from: float = 0.0, stopped: dict | None = None,
                         label: str = "") -> list[list[float]] | None:
    """:func:`~workbench.metrics.identification.error_ranges`, or None for a run that stopped (diverged / non-finite) — its reason
    is recorded in ``stopped[label]`` and printed, never hidden behind a partial range."""
    if not log.finite:
        if stopped is not None:
            stopped[label] = log.summary()
        print(f"warning: run {label!r} stopped: {log.summary()}", file=sys.stderr)
        return None
    return error_ranges(log, t_from)


def save_log(log: RunLog, path: Path) -> Path:
    """The run log as ``PATH.nc`` + ``PATH.config.json`` (:func:`workbench.loop.log.save_log`,
    readable by ``workbench.loop.log.load_log``) — or ``PATH.npz`` if no netCDF backend exists."""
    from workbench.core.io import atomic_write_bytes
    from workbench.loop.log import save_log as save_run_log
    path = Path(path)
    try:
        return save_run_log(log, path.parent, path.name)
    except Exception:  # no netCDF backend: plain arrays
        buf = _io.BytesIO()
        np.savez_compressed(buf, time=log.time, **log.signals)
        return atomic_write_bytes(path.with_suffix(".npz"), buf.getvalue())


def load_data(path: "str | Path", signals: dict[str, str] | None = None) -> tuple[IdentificationData, Path]:
    """Visited points from a saved run: a ``.nc``/``.npz`` log, or a run folder (its ``log.nc``,
    ``log_teaching.nc``, or its only log file)."""
    path = Path(path)
    if path.is_dir():
        candidates = [path / n for n in ("log.nc", "log_teaching.nc", "log.npz", "log_teaching.npz")]
        found = [c for c in candidates if c.is_file()]
        if not found:
            logs = sorted(path.glob("*.nc")) + sorted(path.glob("*.npz"))
            if len(logs) != 1:
                raise ValueError(f"log: {path} holds {len(logs)} log files ({[p.name for p in logs]}); "
                                 f"name one with --log FOLDER/FILE")
            found = logs
        path = found[0]
    if not path.is_file():
        raise ValueError(f"log: no such file or folder {str(path)!r}")
    if path.suffix == ".npz":
        with np.load(path) as z:
            return data_from_log({k: z[k] for k in z.files}, signals), path
    import xarray as xr
    with xr.open_dataset(path) as ds:
        ds = ds.load()
    return data_from_log(ds, signals), path
