"""The fixed-step closed loop, ONE driver for every run: stepper (controller) → plant → observer → log.

One step k (t_k = t0 + k·Δt) of :func:`simulate`:

1. the stepper computes the control u of step k and the controller's signals
   (:mod:`workbench.loop.steppers`: the Python blocks — sensor → filter → controller — or the
   RHC + tracking cycle as one compiled Function; ``stepper="auto"`` picks the compiled one
   where it applies and records why not in ``config["loop_fallback"]``);
2. ``plant.step(u)``; the plant's signals of the step (``plant.signals()``: applied force,
   q̈^Real, disturbances, hidden state) join the row;
3. ``observer(k, t_k + Δt, plant)`` (optional) measures after the step, e.g. the task-space
   pose of an IK run; its signals join the row;
4. the row is logged against t_k.

A controller is any object with ``reset()`` and ``step(t, measurement) -> (u, dict of signals)``
(e.g. :class:`workbench.blocks.control.ReferenceTracking`, :class:`workbench.loop.rhc.RHCTracking`,
the IK methods of :mod:`workbench.loop.ik`); ``prepare()``, where it has one, runs before the
clock starts. A plant has ``dt``, ``x``, ``q``, ``qd``, ``qdd_real`` (None where it has none),
``reset(x0)``, ``step(u)``, ``signals()``, and its joint names as ``coordinates`` or
``model.coordinates`` (:class:`workbench.blocks.plant.Plant`,
:class:`~workbench.blocks.plant.KinematicPlant`). Signal names: :mod:`workbench.loop.signals`.

Stop rules (the same for every stepper): a non-finite value or one beyond ``divergence_limit``
in the controller's signals or the control (checked before the plant sees it), in the plant's
signals or its new state ("x_next"), or in the observer's signals stops the run; so does an
exception of the controller ("controller"), the plant ("plant") or the observer ("observer").
:class:`RunLog` records the step, the time, the signal and the reason, and keeps every step
before it. Text signals (str values) are logged, never checked.

Speed: once the first row is known, every signal of its layout is a view into one preallocated
(steps × width) block; a stepper writes its part of a row in place and each check is one
Σv² over a contiguous slice (the per-signal search only runs when something is wrong; the
compiled stepper's part comes tested, its Σv² computed in the compiled cycle). A step
whose signal names differ from the first row's takes the general path (same results).
"""
from __future__ import annotations

import contextlib
import math
import time
import warnings
from dataclasses import dataclass
from typing import Any, Callable, Iterator, Mapping, Sequence

import numpy as np

from workbench.loop.log import RunLog
from workbench.loop.signals import PLANT
from workbench.loop.steppers import STEPPERS, WITHIN, Measurement, NotApplicable, choose, fast_bound

__all__ = ["Measurement", "RunLog", "NotApplicable", "STEPPERS", "simulate", "LoopCall", "watch"]

CONTROL, PLANT_PART, OBSERVED = 0, 1, 2  # the parts of a row, in order
_EMPTY: Mapping[str, Any] = {}  # never written to


class _Rows:
    """The log while it runs: signals by name, laid out in one block once the first row is known."""

    def __init__(self, steps: int, limit: float) -> None:
        self.steps, self.limit = steps, limit
        self.arrays: dict[str, np.ndarray] = {}
        self.block: np.ndarray | None = None
        self.parts: list[tuple[tuple, list, slice]] = []  # per part: names, views, columns
        self.columns: dict[str, slice] = {}  # numeric signal → its columns in the block

    def fix(self, parts: Sequence[Mapping[str, Any]], scratch: int) -> bool:
        """Lay the numeric signals of the first row's ``parts`` out in one block, in order, with
        ``scratch`` columns after the plant part (the new state, checked but not logged); a text
        signal gets an array of its own. Not where a name repeats across parts (False)."""
        names = [n for part in parts for n in part]
        if len(set(names)) != len(names):
            return False
        shapes = [[None if isinstance(v, str) else np.shape(np.asarray(v, dtype=float)) for v in part.values()]
                  for part in parts]
        width = sum(int(np.prod(sh)) for part in shapes for sh in part if sh is not None) + scratch
        block = np.full((self.steps, width), np.nan)
        offset, layout = 0, []
        for i, (part, part_shapes) in enumerate(zip(parts, shapes)):
            start, views = offset, []
            for name, shape in zip(part, part_shapes):
                if shape is None:  # text: an object array, written like a view
                    view = np.full(self.steps, "", dtype=object)
                else:
                    size = int(np.prod(shape))
                    view = block[:, offset:offset + size].reshape((self.steps,) + shape)
                    self.columns[name] = slice(offset, offset + size)
                    offset += size
                self.arrays[name] = view
                views.append(view)
            if i == PLANT_PART:
                offset += scratch
            layout.append((tuple(part), views, slice(start, offset)))
        self.block, self.parts = block, layout
        return True

    def record(self, k: int, row: Mapping[str, Any]) -> None:
        """The general path: row k by name (a new name gets its own array, NaN elsewhere)."""
        for name, value in row.items():
            arr = self.arrays.get(name)
            if isinstance(value, str):
                if arr is None:
                    arr = self.arrays[name] = np.full(self.steps, "", dtype=object)
                arr[k] = value
                continue
            val = np.asarray(value, dtype=float)
            if arr is None:
                arr = self.arrays[name] = np.full((self.steps,) + val.shape, np.nan)
            arr[k] = val

    def bad(self, row: Mapping[str, Any]) -> tuple[str, str] | None:
        """(signal, reason) of the first non-finite or diverged value of ``row``, or None."""
        values = [np.ravel(np.asarray(v, dtype=float)) for v in row.values() if not isinstance(v, str)]
        flat = np.concatenate(values) if values else np.zeros(0)
        with np.errstate(invalid="ignore"):
            peak = float(np.max(np.abs(flat))) if flat.size else 0.0
        if peak <= self.limit:  # False for NaN
            return None
        for name, value in row.items():
            if isinstance(value, str):
                continue
            val = np.asarray(value, dtype=float)
            if not np.all(np.isfinite(val)):
                return name, "non-finite value"
            if np.any(np.abs(val) > self.limit):
                return name, f"diverged (|value| > {self.limit:g})"
        return None

    def row(self, k: int, part: int) -> dict[str, Any]:
        names, views, _ = self.parts[part]
        return {name: view[k] for name, view in zip(names, views)}

    def signals(self, done: int) -> dict[str, np.ndarray]:
        out = {}
        for name, arr in self.arrays.items():
            if arr.dtype == object:
                out[name] = np.array([str(v) for v in arr[:done]], dtype=str)
            else:
                out[name] = np.ascontiguousarray(arr[:done])
        return out


NO_FIT, WRITTEN, TESTED = 0, 1, 2  # what a plant writer did with the step's signals


def _plant_writer(plant, rows: _Rows, nx: int) -> Callable[[int], int]:
    """write(k) → NO_FIT where the plant's signals of the step do not fit the layout, else they
    are written into row k in place (the new state into the scratch columns): WRITTEN, or TESTED
    where the plant's Σ of the squares of those values (``step_norm2``) is below the fast bound of
    the divergence limit (every value finite and within it: the driver's test done). A plant
    without disturbances has a fixed disturbance force 0: only the applied force and q̈^Real
    change."""
    names, views, cols = rows.parts[PLANT_PART]
    x_view = rows.block[:, cols.stop - nx:cols.stop]
    if names == PLANT and not getattr(plant, "disturbances", True):
        fa, qr, df = views
        df[:] = 0.0
        fast = fast_bound(rows.limit)
        if hasattr(plant, "step_norm2"):
            def write_tested(k: int) -> int:
                fa[k], qr[k], x_view[k] = plant.applied_force, plant.qdd_real, plant.x
                return TESTED if plant.step_norm2 <= fast else WRITTEN  # NaN: WRITTEN
            return write_tested

        def write(k: int) -> int:
            fa[k], qr[k], x_view[k] = plant.applied_force, plant.qdd_real, plant.x
            return WRITTEN
        return write

    def write_any(k: int) -> int:
        sig = plant.signals()
        if tuple(sig) != names:
            return NO_FIT
        for view, value in zip(views, sig.values()):
            view[k] = value
        x_view[k] = plant.x
        return WRITTEN
    return write_any


def _checker(limit: float) -> Callable[[np.ndarray], bool]:
    """within(v) ⇔ every |v_i| ≤ limit (False for NaN). First the cheap v·v ≤ limit²(1 − 1e-9)
    — Σ v_i² bounds every v_i², with a margin far above the rounding of the sum — and only
    where that fails the exact max|v_i| (one dot product instead of abs + max per check)."""
    bound = fast_bound(limit)  # 0 where limit² overflows: always the exact test

    def within(v: np.ndarray) -> bool:
        return float(v.dot(v)) <= bound or float(np.abs(v).max()) <= limit
    return within


def _coordinates(plant) -> tuple[str, ...]:
    names = getattr(plant, "coordinates", None)
    return tuple(names if names is not None else plant.model.coordinates)


@dataclass
class LoopCall:
    """One closed loop seen by :func:`watch`: the plant, the controller, the name of the stepper
    that runs it ("python", "compiled", …) and its log once :func:`simulate` returned (None before)."""

    plant: Any
    controller: Any
    stepper: str
    log: RunLog | None = None


_WATCHERS: list[Callable[[LoopCall], None]] = []  # the open watch() blocks of this process


@contextlib.contextmanager
def watch(before: Callable[[LoopCall], None] | None = None) -> Iterator[list[LoopCall]]:
    """Every :func:`simulate` call inside the ``with`` block, in order, as :class:`LoopCall`
    entries of the list it yields; ``before(call)`` runs once the stepper is chosen and before
    anything is built or timed (a profiler wraps the plant's or the controller's methods there)."""
    calls: list[LoopCall] = []

    def seen(call: LoopCall) -> None:
        calls.append(call)
        if before is not None:
            before(call)
    _WATCHERS.append(seen)
    try:
        yield calls
    finally:
        _WATCHERS.remove(seen)


def simulate(plant, controller, steps: int, x0: Sequence[float] | None = None, *, stepper="python", sensor=None,
             filter=None, observer: Callable[[int, float, Any], Mapping] | None = None, t0: float = 0.0,
             divergence_limit: float = 1e12, progress: bool | str = True, config: dict | None = None,
             callback: Callable[[int, dict], None] | None = None) -> RunLog:
    """Run the fixed-step closed loop for ``steps`` steps of ``plant.dt``; see the module docstring.

    plant: see the module doc (reset to x0 when given); controller: see the module doc;
    stepper: "python" | "compiled" | "auto" (compiled where it applies) or a stepper object
    (:mod:`workbench.loop.steppers`, e.g. ``CompiledStepper(jit=False)``); sensor:
    ``sensor.measure(k, q)`` or ``sensor(k, q)`` (None: exact q); filter: ``reset()``,
    ``step(q_o) -> (q, q̇, q̈)`` (None: no filter); observer(k, t_k + Δt, plant) -> signals
    measured after the step; progress: show a tqdm bar (a string is its label); config: stored
    in the log (with ``"loop"``: the stepper that ran); callback(k, row) after each step.
    """
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer, float)) or int(steps) != steps or steps < 1:
        raise ValueError(f"steps: must be a positive integer, got {steps!r}")
    steps = int(steps)
    if not (math.isfinite(divergence_limit) and divergence_limit > 0):
        raise ValueError(f"divergence_limit: must be a finite number > 0, got {divergence_limit}")
    if not math.isfinite(t0):
        raise ValueError(f"t0: must be a finite number, got {t0}")
    if observer is not None and not callable(observer):
        raise ValueError(f"observer: expected a callable (k, t, plant) -> signals, got {type(observer).__name__}")
    stepper, fallback = choose(stepper, controller, sensor, filter)
    call = LoopCall(plant, controller, stepper.name) if _WATCHERS else None
    for seen in list(_WATCHERS):
        seen(call)
    dt = float(plant.dt)
    plant.reset(x0 if x0 is not None else plant.x)
    times = t0 + dt * np.arange(steps)
    if hasattr(stepper, "divergence_limit"):  # the stepper may test its part itself (WITHIN)
        stepper.divergence_limit = divergence_limit
    stepper.start(plant, controller, sensor, filter, times)  # builds and compiles before the clock
    rows = _Rows(steps, divergence_limit)
    limit = divergence_limit
    step_time = np.full(steps, np.nan)
    stop = None
    bar = None
    if progress:
        from tqdm.auto import tqdm
        label = progress if isinstance(progress, str) else f"simulate ({stepper.name})"
        bar = tqdm(total=steps, desc=label, leave=False, mininterval=0.5)
    chunk = max(1, min(1000, steps // 100))
    nx = int(np.size(plant.x))
    control, perf, within = stepper.control, time.perf_counter, _checker(limit)
    block = write_plant = None  # set once the first row fixed the layout
    ctrl_cols = plant_cols = obs_cols = obs_names = obs_views = None
    done = 0
    start = perf()

    def stopped(k: int, signal: str, reason: str) -> dict:
        return {"step": k, "time": float(times[k]), "signal": signal, "reason": reason}

    for k in range(steps):
        tic = perf()
        after = seen = _EMPTY
        line = None if block is None else block[k]  # row k of the layout, once the first row fixed it
        try:
            u, row = control(k, line)  # row None: the stepper wrote its part of row k in place
        except Exception as exc:  # a controller failure stops the run but keeps the log
            stop = stopped(k, "controller", f"{type(exc).__name__}: {exc}")
            break
        if row is None:  # in place: the stepper's part of row k, tested here
            in_place = True
            problem = None if within(line[ctrl_cols]) else rows.bad(rows.row(k, CONTROL))
        elif row is WITHIN:  # in place and tested by the stepper
            in_place, problem = True, None
        else:
            in_place, problem = False, rows.bad(row)
        if problem is None:
            try:
                plant.step(u)
            except Exception as exc:
                stop = stopped(k, "plant", f"{type(exc).__name__}: {exc}")
                break
            if in_place and (fit := write_plant(k)):
                if fit != TESTED and not within(line[plant_cols]):  # NaN too: the named search
                    problem = rows.bad({**rows.row(k, PLANT_PART), "x_next": plant.x})
            else:
                if in_place:  # the plant's signals changed names: this step goes the general way
                    row, in_place = rows.row(k, CONTROL), False
                after = plant.signals()
                problem = rows.bad({**after, "x_next": plant.x})
        if problem is None and observer is not None:
            try:
                seen = observer(k, times[k] + dt, plant)
            except Exception as exc:
                stop = stopped(k, "observer", f"{type(exc).__name__}: {exc}")
                break
            if in_place and tuple(seen) == obs_names:
                for view, value in zip(obs_views, seen.values()):
                    view[k] = value
                if obs_cols.stop > obs_cols.start and not within(line[obs_cols]):
                    problem = rows.bad(seen)
            else:
                if in_place:
                    row, after, in_place = rows.row(k, CONTROL), rows.row(k, PLANT_PART), False
                problem = rows.bad(seen)
        if problem is not None:
            stop = stopped(k, *problem)
            break
        if not in_place:
            if k == 0 and rows.fix((row, after, seen), nx):  # the first row fixes the layout
                block = rows.block
                (_, cviews, ctrl_cols), (_, _, plant_cols), (obs_names, obs_views, obs_cols) = rows.parts
                write_plant = _plant_writer(plant, rows, nx)
                stepper.bind(rows.parts[CONTROL][0], cviews, block, ctrl_cols)
            row = {**row, **after, **seen}
            rows.record(k, row)
        step_time[k] = perf() - tic
        done = k + 1
        if callback is not None:
            callback(k, row if not in_place else {**rows.row(k, CONTROL), **rows.row(k, PLANT_PART),
                                                  **rows.row(k, OBSERVED)})
        if bar is not None and done % chunk == 0:
            bar.update(chunk)
    wall = perf() - start
    if bar is not None:
        bar.update(done - bar.n)
        bar.close()
    signals = stepper.finish(rows.signals(done))
    cfg = {**dict(config or {}), "loop": stepper.name, **stepper.info()}
    if fallback is not None:
        cfg["loop_fallback"] = fallback
    log = RunLog(times[:done], signals, _coordinates(plant), dt, "completed" if stop is None else "stopped", stop,
                 cfg, wall, step_time[:done])
    if stop is not None:
        warnings.warn(f"simulation stopped: {log.summary()}", RuntimeWarning, stacklevel=2)
    if call is not None:
        call.log = log
    return log
