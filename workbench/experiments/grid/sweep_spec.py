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
from typing import Any, Mapping, Sequence

from workbench.core.io import to_jsonable
from workbench.core.boundary.schemas import BOOLEAN, STRING, obj, validate

__all__ = ["SweepSpec", "load_spec", "expand_runs", "run_id", "COMPARE_AXES", "KINDS", "SWEEP_FILE_SCHEMA"]

COMPARE_AXES = ("problem", "scenario", "method", "horizon", "dt", "seed", "steps")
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


def _one_or_list(item: dict) -> dict:
    return {"anyOf": [item, {"type": "array", "items": item, "minItems": 1}]}


_SCALAR = {"type": ["string", "number", "boolean"]}
#: the sweep file's structure (its names and values are checked against the registries after)
SWEEP_FILE_SCHEMA = obj({
    "sweep": obj({"name": {"type": "string", "minLength": 1, "pattern": "^[^/]*[^/\\s][^/]*$",
                          "description": "a non-empty name without '/'"},
                  "description": STRING, "kind": {"enum": list(KINDS)}, "out": {"type": "string", "minLength": 1},
                  "jit": BOOLEAN, "feasibility_tol": {"type": "number", "exclusiveMinimum": 0}},
                 required=["name"], extra=False),
    "grid": {"type": ["object", "array"], "items": {"type": "object"}, "minItems": 1},
    "args": {"type": "object"},
}, required=["sweep", "grid"], extra=False)
COMPARE_GRID_SCHEMA = obj({
    "problem": _one_or_list({"type": "string", "minLength": 1}), "scenario": _one_or_list({"type": "string"}),
    "method": _one_or_list({"type": "string", "minLength": 1}), "horizon": _one_or_list({"type": "integer"}),
    "dt": _one_or_list({"type": "number"}), "seed": _one_or_list({"type": "integer"}),
    "steps": _one_or_list({"type": "integer"})}, required=["problem"], extra=False)
EXPERIMENT_GRID_SCHEMA = {"type": "object", "required": ["experiment"],
                          "properties": {"experiment": _one_or_list({"type": "string", "minLength": 1})},
                          "additionalProperties": _one_or_list(_SCALAR)}
#: the most runs one sweep file may expand to (a product of its axes' lengths)
MAX_RUNS = 100_000


def _read_source(source: str | os.PathLike) -> str:
    """The TOML text of a sweep given as a path or as text (a string with a newline, or one that
    looks like TOML; anything else is a path)."""
    if isinstance(source, str) and ("\n" in source or ("=" in source and "[" in source)):
        return source
    path = Path(source)
    if not path.is_file():
        raise ValueError(f"sweep: no such file {str(path)!r}" if not path.exists() else
                         f"sweep: {str(path)!r} is not a file")
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"sweep: cannot read {str(path)!r} ({type(exc).__name__}: {exc})") from None


def load_spec(source: str | os.PathLike | Mapping[str, Any], problem_files: Sequence[str] = ()) -> SweepSpec:
    """Parse and validate a sweep: a path to a TOML file, TOML text, or the parsed mapping.

    The structure is checked against :data:`SWEEP_FILE_SCHEMA` (and the grid's against the
    kind's schema), then every problem, scenario, method, horizon and experiment option against
    what is registered, before any run starts; a bad entry raises ValueError naming its key
    (e.g. ``grid.horizon``). A problem is a registered name (``workbench list``); a problem file
    only when it is one of ``problem_files`` (given on the command line: its path or its
    problem's name) — a sweep file never names code to import.
    """
    text = ""
    if isinstance(source, Mapping):
        data = dict(source)
    elif isinstance(source, (str, os.PathLike)):
        text = _read_source(source)
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"sweep: not valid TOML ({exc})") from None
    else:
        raise ValueError(f"sweep: expected a path to a TOML file, its text or a mapping, got {type(source).__name__}")
    if "grid" not in data and isinstance(data.get("sweep"), dict):
        raise ValueError("grid: missing; a sweep needs a [grid] table")
    validate(data, SWEEP_FILE_SCHEMA, "sweep file")
    head = data["sweep"]
    name = head["name"]
    kind = head.get("kind", "compare")
    options = {k: (float(head[k]) if k == "feasibility_tol" else head[k]) for k in ("jit", "feasibility_tol")
               if k in head}
    out = head.get("out")
    grids = data["grid"]
    grids = [grids] if isinstance(grids, dict) else grids
    args = data.get("args", {})
    if kind == "compare" and args:
        raise ValueError(f"args.{next(iter(args))}: [args] is for kind = \"experiment\" only")
    size = 0
    for i, grid in enumerate(grids):
        label = "grid" if len(grids) == 1 else f"grid[{i}]"
        for key, value in grid.items():
            if isinstance(value, list) and not value:
                raise ValueError(f"{label}.{key}: the list of values is empty")
        validate(grid, COMPARE_GRID_SCHEMA if kind == "compare" else EXPERIMENT_GRID_SCHEMA, "sweep file",
                 at=[label])
        size += math.prod(len(v) if isinstance(v, list) else 1 for v in grid.values())
    if size > MAX_RUNS:
        raise ValueError(f"grid: the sweep expands to {size} runs, more than {MAX_RUNS}; split it into several files")
    allowed = _problem_files(problem_files)
    runs: list[dict[str, Any]] = []
    for i, grid in enumerate(grids):
        label = "grid" if len(grids) == 1 else f"grid[{i}]"
        expanded = (_expand_compare(grid, label, options, allowed) if kind == "compare"
                    else _expand_experiment(grid, label, args))
        runs.extend(r for r in expanded if r not in runs)
    if not runs:
        raise ValueError("grid: the sweep has no runs")
    return SweepSpec(name=name, kind=kind, runs=runs, options=options, out=out,
                     description=str(head.get("description", "")), source=text)


def _problem_files(files: Sequence[str]) -> dict[str, str]:
    """Problem files the command line allows: every spelling a sweep may use (the path as given,
    its resolved path, its problem's name) → the resolved path the runs load."""
    from workbench.experiments.problems import load_problem

    allowed: dict[str, str] = {}
    for f in files:
        path = Path(f)
        if path.suffix != ".py" or not path.is_file():
            raise ValueError(f"problem_files: {str(f)!r} is not a problem file (.py)")
        resolved = str(path.resolve())
        definition = load_problem(resolved)
        allowed.update({str(f): resolved, resolved: resolved, definition.name: resolved})
    return allowed


def _looks_like_a_file(name: str) -> bool:
    return name.endswith(".py") or "/" in name or os.sep in name or name.startswith(".")


def _expand_compare(grid: dict, label: str, options: dict, allowed: Mapping[str, str] | None = None) -> list[dict]:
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
    allowed = allowed or {}
    for prob_name in axes["problem"]:
        if not isinstance(prob_name, str):
            raise ValueError(f"{label}.problem: expected names, got {prob_name!r}")
        if prob_name in allowed:
            prob_name = allowed[prob_name]  # a problem file given on the command line: the runs load its path
        elif _looks_like_a_file(prob_name):
            raise ValueError(f"{label}.problem: {prob_name!r} is a file; a sweep file names registered problems only "
                             "(workbench list) — to sweep a problem file, give it on the command line "
                             "(--problem-file PATH; problem_files=[PATH])")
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
