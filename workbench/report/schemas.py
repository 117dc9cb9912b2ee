"""The schemas of a results folder's files, by kind, and the check that reads a folder through them.

Every file a report, a resume or :func:`workbench.load_sweep` reads back is checked here first
(:mod:`workbench.core.boundary.schemas`), so a folder whose files are of the wrong shape — well-formed
JSON with a missing key or a number written as text, a records.csv without its columns, a
config.json that is a list, a kind that does not match the files — is one ValueError naming
the file and the field, never a traceback from a renderer.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

from workbench.core.boundary.schemas import (BOOLEAN, INTEGER, NUMBER, NUMBER_OR_NULL, STRING, array_of, obj, read_csv,
                                    read_json)

__all__ = ["CONFIG", "COMPARISON_CONFIG", "COMPARISON_SUMMARY", "COMPARISON_RECORDS", "SWEEP_CONFIG", "SWEEP_RUN",
           "STUDY_SUMMARY", "STUDY_RUN", "STUDY_RUN_REPORTED", "REPRODUCE_SUMMARY", "LOG_META", "FOLDER_FILES",
           "check_folder"]

OBJECT = {"type": "object"}
OBJECT_OR_NULL = {"type": ["object", "null"]}

#: every config.json: an object whose ``kind`` (where present) names its renderer
CONFIG = obj({"kind": STRING})

_ROW_NUMBERS = ("success_rate", "solve_time_median_s", "solve_time_p95_s", "solve_time_min_s", "solver_time_median_s",
                "iterations_median", "cost_median", "cost_gap_median", "cost_gap_max", "max_violation", "build_time_s",
                "max_abs_control_median", "c_time_median_s", "c_time_p95_s", "c_max_control_difference")
METHOD_ROW = obj({"method": STRING, "formulation": STRING, "solver": STRING,
                  **{k: NUMBER_OR_NULL for k in _ROW_NUMBERS}}, required=["method", "formulation", "solver"])
COMPARISON_CONFIG = obj({
    "kind": {"const": "comparison"}, "problem": STRING, "scenario": STRING, "steps": INTEGER,
    "feasibility_tol": NUMBER, "problem_kind": {"enum": ["horizon", "static"]}, "instance_generation": STRING,
    "problem_setup": OBJECT, "not_applicable": array_of(obj({"method": STRING, "reason": STRING})),
    "methods": array_of(obj({"name": STRING, "formulation": STRING, "solver": STRING, "solver_options": OBJECT,
                             "formulation_options": OBJECT_OR_NULL}, required=["name", "formulation", "solver"])),
    "machine": OBJECT_OR_NULL,
}, required=["problem", "scenario", "steps", "feasibility_tol", "instance_generation", "problem_setup", "methods"])
COMPARISON_SUMMARY = obj({"summary": array_of(METHOD_ROW), "results": {"type": "array"}, "verdict": OBJECT_OR_NULL},
                         required=["summary"])
COMPARISON_RECORDS = {"method": "string", "step": "number", "success": "boolean", "cost": "number",
                      "max_violation": "number", "iterations": "number", "wall_time_s": "number",
                      "solver_time_s": "number", "cost_gap": "number"}

SWEEP_CONFIG = obj({"kind": {"const": "sweep"}, "name": STRING, "run_kind": {"enum": ["compare", "experiment"]},
                    "runs_total": INTEGER, "options": OBJECT, "execution": OBJECT_OR_NULL, "description": STRING},
                   required=["name"])
#: one stored run of a sweep (runs/<id>.json), as :func:`workbench.experiments.grid.sweep.run_one` writes it
SWEEP_RUN = obj({"id": STRING, "run": obj({"kind": {"enum": ["compare", "experiment"]}}, required=["kind"]),
                 "status": {"enum": ["ok", "error", "not-applicable"]}, "summary": OBJECT_OR_NULL,
                 "config": OBJECT_OR_NULL, "records": OBJECT_OR_NULL, "error": STRING, "elapsed_s": NUMBER},
                required=["id", "run", "status"])

#: study.json: what a report reads of it (a study writes much more: rows, aggregate, verdicts …)
STUDY_SUMMARY = obj({"study": STRING, "methods": array_of(STRING), "conditions": array_of(STRING),
                     "rows": {"type": "array"}, "aggregate": OBJECT, "machine": OBJECT_OR_NULL})
#: one stored case of a study (runs/<key>.json), as :func:`workbench.experiments.grid.study.run_case_task` writes it
STUDY_RUN = obj({"case": obj({"method": STRING, "condition": STRING, "seed": INTEGER},
                             required=["method", "condition", "seed"]),
                 "metrics": OBJECT, "wall_time": NUMBER, "diverged": BOOLEAN, "error": STRING},
                required=["case", "metrics", "wall_time"])
#: what a study's report reads of each stored case
STUDY_RUN_REPORTED = obj({"case": obj({"method": STRING}), "wall_time": NUMBER_OR_NULL, "sim_wall_time": NUMBER_OR_NULL})

REPRODUCE_SUMMARY = obj({"size": STRING, "rows": array_of(obj(
    {"experiment": STRING, "claim": STRING, "verdict": {"enum": ["holds", "fails", "depends on reading"]},
     "reading": STRING, "command": STRING},
    required=["experiment", "claim", "thesis", "ours", "verdict", "reading", "command"]))}, required=["size", "rows"])

#: NAME.config.json beside a log NAME.nc: its schema lives beside the writer (workbench.loop.log.save_log)
from workbench.loop.log import LOG_META  # noqa: E402

#: kind → file → schema (a dict: JSON; a mapping of columns: CSV) and whether the file must exist
FOLDER_FILES: dict[str, dict[str, tuple[Mapping[str, Any], bool]]] = {
    "comparison": {"config.json": (COMPARISON_CONFIG, True), "summary.json": (COMPARISON_SUMMARY, True),
                   "records.csv": (COMPARISON_RECORDS, True)},
    "sweep": {"config.json": (SWEEP_CONFIG, True)},
    "study": {"study.json": (STUDY_SUMMARY, True), "runs/*.json": (STUDY_RUN_REPORTED, False)},
    "reproduce": {"config.json": (CONFIG, True), "summary.json": (REPRODUCE_SUMMARY, True)},
    "simulation": {"config.json": (CONFIG, False), "summary.json": (OBJECT, False), "metrics.json": (OBJECT, False)},
    "experiment": {"config.json": (CONFIG, False)},
}


def check_folder(folder: str | Path, kind: str) -> None:
    """Read every file a folder of ``kind`` is made of through its schema (ValueError naming the
    folder, the file and the field at the first that does not fit)."""
    folder = Path(folder)
    for name, (schema, required) in FOLDER_FILES.get(kind, {}).items():
        paths = sorted(p for p in folder.glob(name) if not p.name.startswith(".")) if "*" in name else [folder / name]
        for path in paths:
            where = f"report: {path}"
            if not path.is_file():
                if required:
                    raise ValueError(f"{where}: missing (a {kind} folder has {', '.join(FOLDER_FILES[kind])})")
                continue
            if name.endswith(".csv"):
                read_csv(path, schema, where)
            else:
                read_json(path, schema, where)
