"""Offline mode (thesis §5.2): FPI teaching run → PSO on its log → CTC with the identified model.

1. *Teaching*: the abstract-rotation FPI controller (Algorithm 1) with the original
   (approximate, Table 5.1) model tracks a teaching trajectory; the plant is the exact model.
   The log holds the visited points (q, q̇, Q, q̈^Real).
2. *Identification*: the thesis' PSO (5.2) minimises the q̈ mismatch over the log (32
   particles for the robot's 5 parameters, Fig. 5.23's 2ⁿ vertex rule); the improved model is
   *not* used by the teaching controller ("without using the improved model in the control").
3. *Verification*: the same trajectory is tracked by the non-adaptive CTC and by the adaptive
   (abstract-rotation FPI) CTC, both with the identified parameters (§5.2.3 II).

Readings where the thesis is silent (selectable): the log is subsampled to ``samples`` evenly
spaced points (default 500) — the cost is a sum over them, and all 10⁴ points of a 10 s run
would only cost time; PSO ``iterations`` (default 2000); c4 = 2 (the random term of (5.2) that
"considerably improved" the online results of §5.1.2.2; c4 = 0 selectable).
"""
from __future__ import annotations

import io as _io
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from workbench.blocks.control import AdaptiveTracker, ComputedTorque, KinematicBlock, ReferenceTracking
from workbench.blocks.control.fpi import Deformation
from workbench.core.model import Model
from workbench.blocks.plant import Plant
from workbench.loop.simulate import RunLog, simulate
from workbench.blocks.identification.cost import IdentificationCost, IdentificationData
from workbench.blocks.identification.pso import PSOResult, pso

__all__ = ["track", "data_from_log", "identify", "error_ranges", "error_ranges_or_none", "save_log", "load_data"]

# The signals of a run log that make a visited point (simulation.py's names).
LOG_SIGNALS = {"q": "q", "qd": "qd", "u": "force_applied", "qdd": "qdd_real"}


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


def data_from_log(log, signals: dict[str, str] | None = None) -> IdentificationData:
    """Visited points of a :class:`RunLog`, an ``xarray.Dataset`` or a mapping of arrays."""
    names = {**LOG_SIGNALS, **(signals or {})}
    arrays = {}
    for key, name in names.items():
        try:
            value = log[name]
        except KeyError as exc:
            raise ValueError(f"log: signal {name!r} (for {key}) is missing; a run log needs "
                             f"{sorted(names.values())}") from exc
        arrays[key] = np.asarray(getattr(value, "values", value), dtype=float)
    q = arrays["q"]
    nq = 1 if q.ndim == 1 else q.shape[1]
    return IdentificationData.from_arrays(arrays["q"], arrays["qd"], arrays["u"], arrays["qdd"], nq=nq)


def identify(cost: IdentificationCost, data: IdentificationData, *, lower, upper, estimate, n_particles: int = 32,
             iterations: int = 2000, c4: float = 2.0, seed: int = 0, init: str = "vertices", spread: float = 0.5,
             rand: str = "per-particle", boundary: str = "clip", progress: bool = False, **coefficients) -> PSOResult:
    """PSO (5.2) on the whole (subsampled) log."""
    return pso(cost.swarm_callable(data), lower, upper, n_particles=n_particles, iterations=iterations, c4=c4,
               seed=seed, init=init, estimate=estimate, spread=spread, rand=rand, boundary=boundary,
               progress=progress, **coefficients)


def error_ranges(log: RunLog, t_from: float = 0.0) -> list[list[float]]:
    """Per joint [min, max] of the tracking error e = q^N − q for t ≥ t_from."""
    e = log["q_nominal"] - log["q"]
    sel = log.time >= t_from
    if not np.any(sel):
        raise ValueError(f"t_from: no samples at or after t = {t_from} (run ends at {log.time[-1] if log.steps else 0})")
    return [[float(e[sel, j].min()), float(e[sel, j].max())] for j in range(e.shape[1])]


def error_ranges_or_none(log: RunLog, t_from: float = 0.0, stopped: dict | None = None,
                         label: str = "") -> list[list[float]] | None:
    """:func:`error_ranges`, or None for a run that stopped (diverged / non-finite) — its reason
    is recorded in ``stopped[label]`` and printed, never hidden behind a partial range."""
    if not log.finite:
        import sys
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
