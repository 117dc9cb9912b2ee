"""Reports regenerated from a saved folder: Markdown + a self-contained HTML file (figures embedded).

``render(folder)`` regenerates the report of *any* saved folder from its files alone — it never
recomputes a run. The renderer is looked up by the ``kind`` in ``config.json`` in
:data:`~workbench.report.renderers.registry.RENDERERS` (a folder never names code to run; every
module of this package that registers a renderer is found there, no list to edit):

* ``"comparison"`` (``workbench compare``): timing distributions per method (median, p95, min,
  max of the end-to-end solve call beside the solver's own time), iterations, cost gaps,
  violations, solver options and tolerances, machine and library versions, figures;
* ``"sweep"`` (``workbench sweep``): one row per run, timing and cost gap against the grid axes;
* ``"simulation"`` (a closed-loop folder of RunLogs ``NAME.nc`` + ``NAME.config.json``):
  summaries, error metrics, solve-time distribution, the closed-loop figures;
* ``"study"`` (a study folder with study.json): its tables, per-case times, figures;
* ``"experiment"`` (any other folder of JSON results): the JSON files as tables, the
  configuration, and the experiment's own figures embedded;
* ``"reproduce"`` (``workbench reproduce``): one row per thesis claim — thesis, ours, verdict,
  reading, command.

Every report is deterministic given the files (PNG figures carry no timestamp); the only
line that changes between two renders is the final ``generated …`` line.
"""
from __future__ import annotations

from pathlib import Path

from workbench.report.document import read_config
from workbench.report.renderers.registry import RENDERERS, register_renderer
from workbench.report.renderers.simulation import simulation_logs

__all__ = ["render", "render_kind", "detect_kind", "renderers", "register_renderer", "RENDERERS"]


def renderers() -> list[str]:
    return sorted(RENDERERS.names())


def detect_kind(folder: str | Path) -> str:
    """The kind of a saved folder: config.json's ``kind``, else "study" (study.json),
    "simulation" (logs) or "experiment" (JSON results)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ValueError(f"report: no such folder {str(folder)!r}")
    if ".partial-" in folder.name:
        raise ValueError(f"report: {folder} is incomplete: a save that was interrupted (the finished folder would "
                         "have its name without '.partial-…'); run the experiment again")
    if (folder / "config.json").is_file():
        kind = read_config(folder).get("kind")
        if kind is not None:
            if not isinstance(kind, str) or kind not in RENDERERS:
                raise ValueError(f"report: {folder / 'config.json'} names the kind {kind!r}, which has no renderer; "
                                 f"known: {', '.join(renderers())}")
            return kind
    if (folder / "study.json").is_file():
        return "study"
    if (folder / "runs").is_dir():
        done = sum(1 for p in (folder / "runs").glob("*.json") if not p.name.startswith("."))
        raise ValueError(f"report: {folder} is incomplete: a study or sweep that has not finished ({done} runs "
                         "stored in runs/); run the same command again to resume, then report")
    if simulation_logs(folder):
        return "simulation"
    if any(p for p in folder.glob("*.json") if not p.name.startswith(".")):
        return "experiment"
    raise ValueError(f"report: {folder} has no config.json with a 'kind', no simulation logs and no JSON results "
                     "(not a saved run)")


def render_kind(folder: str | Path, kind: str) -> Path:
    """Render a folder whose kind is known (a result being saved, still under its temporary name)."""
    return RENDERERS.get(kind)(Path(folder))


def render(folder: str | Path) -> Path:
    """Regenerate the report of a saved folder (dispatch on its kind); returns the Markdown path.
    Its files are read through their kind's schemas first (:mod:`workbench.report.schemas`), and
    the folder must be writable (the report is written into it)."""
    import os

    from workbench.report.schemas import check_folder

    folder = Path(folder)
    kind = detect_kind(folder)
    check_folder(folder, kind)
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ValueError(f"report: {folder} is not writable (the report is written into the folder); copy it "
                         "somewhere writable first")
    return RENDERERS.get(kind)(folder)
