"""The sweep file: a TOML grid parsed and checked into plain run dicts (:class:`SweepSpec`).

The format is described in :mod:`workbench.experiments.grid.sweep`, which runs the runs. Every
problem, scenario, method, horizon and experiment option is checked here, before any run
starts; a file names only registered things, never code to import.
"""
from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from workbench.core.io import to_jsonable

__all__ = ["SweepSpec", "load_spec", "expand_runs", "run_id", "COMPARE_AXES", "KINDS"]

COMPARE_AXES = ("problem", "scenario", "method", "horizon", "dt", "seed", "steps")
SWEEP_KEYS = {"name", "description", "kind", "out", "jit", "feasibility_tol"}
TOP_KEYS = {"sweep", "grid", "args"}
KINDS = ("compare", "experiment")


@dataclass
class SweepSpec:
    """A parsed, validated sweep file: its name, kind, options and the expanded runs."""

    name: str
    kind: str
    runs: list[dict[str, Any]]
    options: dict[str, Any] = field(default_factory=dict)
    out: str | None = None
    description: str = ""
    source: str = ""

    def config(self) -> dict[str, Any]:
        return {"kind": "sweep", "name": self.name, "run_kind": self.kind, "description": self.description,
                "options": self.options, "runs_total": len(self.runs), "source": self.source}


# ----------------------------------------------------------------------------- parsing
def _as_list(key: str, value: Any) -> list:
    if isinstance(value, list):
        if not value:
            raise ValueError(f"{key}: the list of values is empty")
        return value
    if isinstance(value, dict):
        raise ValueError(f"{key}: expected a value or a list of values, got a table")
    return [value]


def _check_int(key: str, v: Any, least: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < least:
        raise ValueError(f"{key}: expected an integer >= {least}, got {v!r}")
    return int(v)


def _check_dt(key: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
        raise ValueError(f"{key}: expected a finite number > 0 [s], got {v!r}")
    return float(v)


def load_spec(source: str | os.PathLike | Mapping[str, Any]) -> SweepSpec:
    """Parse and validate a sweep: a path to a TOML file, TOML text, or the parsed mapping.

    Every problem, scenario, method, horizon and experiment option is checked here, before any
    run starts; a bad entry raises ValueError naming its key (e.g. ``grid.horizon``).
    """
    text = ""
    if isinstance(source, Mapping):
        data = dict(source)
    else:
        path = Path(source) if not (isinstance(source, str) and "\n" in source) else None
        if path is not None and path.suffix == ".toml":
            if not path.is_file():
                raise ValueError(f"sweep: no such file {str(path)!r}")
            text = path.read_text()
        else:
            text = str(source)
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"sweep: not valid TOML ({exc})") from None
    for key in data:
        if key not in TOP_KEYS:
            raise ValueError(f"{key}: unknown table; a sweep file has [sweep], [grid] (or [[grid]]) and [args]")
    head = data.get("sweep", {})
    if not isinstance(head, dict):
        raise ValueError("sweep: expected a table [sweep]")
    for key in head:
        if key not in SWEEP_KEYS:
            raise ValueError(f"sweep.{key}: unknown key; known: {', '.join(sorted(SWEEP_KEYS))}")
    name = head.get("name")
    if not isinstance(name, str) or not name.strip() or "/" in name:
        raise ValueError(f"sweep.name: expected a non-empty name without '/', got {name!r}")
    kind = head.get("kind", "compare")
    if kind not in KINDS:
        raise ValueError(f"sweep.kind: expected one of {KINDS}, got {kind!r}")
    options: dict[str, Any] = {}
    if "jit" in head:
        if not isinstance(head["jit"], bool):
            raise ValueError(f"sweep.jit: expected true or false, got {head['jit']!r}")
        options["jit"] = head["jit"]
    if "feasibility_tol" in head:
        tol = head["feasibility_tol"]
        if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not tol > 0:
            raise ValueError(f"sweep.feasibility_tol: expected a number > 0, got {tol!r}")
        options["feasibility_tol"] = float(tol)
    out = head.get("out")
    if out is not None and not isinstance(out, str):
        raise ValueError(f"sweep.out: expected a folder path, got {out!r}")
    grids = data.get("grid")
    if grids is None:
        raise ValueError("grid: missing; a sweep needs a [grid] table")
    grids = [grids] if isinstance(grids, dict) else grids
    if not isinstance(grids, list) or not all(isinstance(g, dict) for g in grids):
        raise ValueError("grid: expected a [grid] table or [[grid]] tables")
    args = data.get("args", {})
    if not isinstance(args, dict):
        raise ValueError("args: expected a table [args]")
    if kind == "compare" and args:
        raise ValueError(f"args.{next(iter(args))}: [args] is for kind = \"experiment\" only")
    runs: list[dict[str, Any]] = []
    for i, grid in enumerate(grids):
        label = "grid" if len(grids) == 1 else f"grid[{i}]"
        expanded = _expand_compare(grid, label, options) if kind == "compare" else _expand_experiment(grid, label, args)
        runs.extend(r for r in expanded if r not in runs)
    return SweepSpec(name=name, kind=kind, runs=runs, options=options, out=out,
                     description=str(head.get("description", "")), source=text)


def _expand_compare(grid: dict, label: str, options: dict) -> list[dict]:
    from workbench.experiments.problems import load_problem
    from workbench.experiments.compare.comparison import default_methods, select_methods
    from workbench.core.problem import HorizonProblem

    for key in grid:
        if key not in COMPARE_AXES:
            raise ValueError(f"{label}.{key}: unknown axis; known: {', '.join(COMPARE_AXES)}")
    if "problem" not in grid:
        raise ValueError(f"{label}.problem: missing; name at least one problem")
    axes = {k: _as_list(f"{label}.{k}", grid[k]) for k in grid}
    horizons = [_check_int(f"{label}.horizon", v, 1) for v in axes.get("horizon", [None]) if v is not None] or [None]
    dts = [_check_dt(f"{label}.dt", v) for v in axes.get("dt", [None]) if v is not None] or [None]
    steps = [_check_int(f"{label}.steps", v, 1) for v in axes.get("steps", [None]) if v is not None] or [None]
    seeds = [_check_int(f"{label}.seed", v, 0) for v in axes.get("seed", [0])]
    runs = []
    for prob_name in axes["problem"]:
        if not isinstance(prob_name, str):
            raise ValueError(f"{label}.problem: expected names, got {prob_name!r}")
        try:
            definition = load_problem(prob_name)
        except ValueError as exc:
            raise ValueError(f"{label}.problem: {exc}") from None
        scenarios = axes.get("scenario", [definition.default_scenario])
        for scen_name in scenarios:
            try:
                scen = definition.scenario(scen_name)
            except ValueError as exc:
                raise ValueError(f"{label}.scenario: {exc}") from None
            problem = scen.build()
            if not isinstance(problem, HorizonProblem) and (horizons != [None] or dts != [None]):
                bad = "horizon" if horizons != [None] else "dt"
                raise ValueError(f"{label}.{bad}: problem {prob_name!r} / scenario {scen_name!r} is static "
                                 f"(no horizon); put it in its own [[grid]] without {bad}")
            if isinstance(problem, HorizonProblem):
                for h in horizons:
                    if h is not None:
                        try:
                            dataclasses.replace(problem, horizon=h, name="")
                        except ValueError as exc:
                            raise ValueError(f"{label}.horizon: {exc}") from None
            try:
                methods = select_methods(definition.methods or default_methods(), axes.get("method"))
            except ValueError as exc:
                raise ValueError(f"{label}.{exc}") from None
            for m, h, dt, st, seed in itertools.product(methods, horizons, dts, steps, seeds):
                run = {"kind": "compare", "problem": prob_name, "scenario": scen.name, "method": m.name,
                       "horizon": h, "dt": dt, "steps": st, "seed": seed, **options}
                runs.append(run)
    return runs


#: keys of a run's options that say how it runs, not what it computes (the CLI flags of old)
CONTEXT_KEYS = {"figures": ("figures", True), "no_figures": ("figures", False), "progress": ("progress", True),
                "no_progress": ("progress", False), "quiet": ("progress", False)}


def _split_context(options: Mapping[str, Any]) -> tuple[dict, dict]:
    """(experiment options, run context keywords) of a run's options."""
    opts, context = {}, {}
    for key, value in options.items():
        if key in CONTEXT_KEYS:
            if not isinstance(value, bool):
                raise ValueError(f"{key}: expected true or false, got {value!r}")
            name, sense = CONTEXT_KEYS[key]
            context[name] = value if sense else not value
        else:
            opts[key] = value
    return opts, context


def _check_options(experiment, options: Mapping[str, Any], where: Mapping[str, str]) -> None:
    """The experiment's options dataclass checks a run's options now, not on a worker an hour later."""
    try:
        experiment.options.create(_split_context(options)[0])
    except ValueError as exc:
        key = str(exc).split(":", 1)[0]
        raise ValueError(f"{where.get(key, key)}: {str(exc).split(':', 1)[-1].strip()}") from None


def _expand_experiment(grid: dict, label: str, fixed: dict) -> list[dict]:
    from workbench.experiments.problems import find_experiment

    if "experiment" not in grid:
        raise ValueError(f"{label}.experiment: missing; name at least one experiment")
    axes = {k: _as_list(f"{label}.{k}", grid[k]) for k in grid}
    runs = []
    for name in axes["experiment"]:
        try:
            exp = find_experiment(name)
        except ValueError as exc:
            raise ValueError(f"{label}.experiment: {exc}") from None
        keys = [k for k in axes if k != "experiment"]
        where = {**{k: f"args.{k}" for k in fixed}, **{k: f"{label}.{k}" for k in keys}}
        for values in itertools.product(*(axes[k] for k in keys)):
            opts = {**fixed, **dict(zip(keys, values))}
            _check_options(exp, opts, where)
            runs.append({"kind": "experiment", "experiment": name, "options": opts})
    return runs


def expand_runs(source) -> list[dict[str, Any]]:
    """The run dicts of a sweep (path, TOML text, mapping or SweepSpec)."""
    return (source if isinstance(source, SweepSpec) else load_spec(source)).runs


def run_id(run: Mapping[str, Any]) -> str:
    """A stable id: a hash of the run dict's canonical JSON (so a resumed sweep finds its runs)."""
    text = json.dumps(to_jsonable(dict(run)), sort_keys=True, separators=(",", ":"))
    return hashlib.sha1(text.encode()).hexdigest()[:16]
