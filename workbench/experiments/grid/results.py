"""What a grid study and a sweep hand back: typed results whose data already live in a folder.

A study (:func:`workbench.run_study`) and a sweep (:func:`workbench.run_sweep`) store every
finished case or run the moment it finishes, so their folder *is* the result; these classes
say what is in it. ``save(folder)`` re-renders that folder's report, or copies the folder
elsewhere (whole or not at all) and renders the copy's.
"""
from __future__ import annotations

import os
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from workbench.experiments.result import Result, check_output_folder, write_folder

__all__ = ["FolderResult", "StudyResult", "SweepResult"]


@dataclass
class FolderResult(Result):
    """A result stored in ``folder`` while it was computed."""

    folder: Path = field(default_factory=Path)

    def data(self) -> Any:
        """The folder's data (what its figure sets draw from)."""
        from workbench.report.figures.data import read_result_data
        return read_result_data(self.folder)

    def save(self, folder: str | os.PathLike, report: bool = True) -> Path:
        """Its own folder: render the report there; any other folder: a copy of it, with its report."""
        from workbench.report import renderers

        target = check_output_folder(folder)
        if target.exists() and target.resolve() == Path(self.folder).resolve():
            if report:
                renderers.render_kind(target, self.kind)
            return target

        def write(tmp: Path) -> None:
            shutil.copytree(self.folder, tmp, dirs_exist_ok=True)
            if report:
                renderers.render_kind(tmp, self.kind)
        return write_folder(target, write)


@dataclass
class StudyResult(FolderResult):
    """What :func:`workbench.run_study` returns.

    study: the study's name; options: the :class:`~workbench.experiments.grid.study.StudyOptions`
    it ran with; folder: where ``study.json``, ``study.md``, the report with the figures and
    ``runs/`` (one file per case) are; summary: exactly ``study.json`` (and ``workbench study
    NAME --json``) — study, description, methods, conditions, rows (one per case × error
    measure), aggregate ({error_on: {condition: {method: {metric: stats}}}}), thesis,
    thesis_keys, computed, reused, workers, wall_time_s, out, figures (the names of its figure
    sets, drawn from runs/) and, where the study has claims, verdicts (and lost: cases the
    infrastructure lost).
    """

    study: str = ""
    options: Any = None

    @classmethod
    def of(cls, study: str, options: Any, folder: Path, summary: dict[str, Any]) -> "StudyResult":
        lines = [f"study {study}: {summary['computed']} runs computed, {summary['reused']} reused, "
                 f"{summary['wall_time_s']:.1f} s, in {folder}"]
        for v in summary.get("verdicts", []):
            state = "holds" if v["holds"] else ("n/a" if v["holds"] is None else "FAILS")
            extra = f", {v['ukf']}" if v.get("ukf") else ""
            lines.append(f"  [{state}] {v['claim']} (error on {v['error_on']}{extra})")
        return cls("study", summary, {"study": study, "options": options.to_dict()},
                   tuple(summary.get("figures", ())), lines=lines[:15], folder=Path(folder), study=study,
                   options=options)

    @property
    def computed(self) -> int:
        """Cases computed by this call (the others were reused from ``runs/``)."""
        return int(self.summary["computed"])

    @property
    def reused(self) -> int:
        """Cases found finished in ``runs/`` and not recomputed."""
        return int(self.summary["reused"])

    @property
    def verdicts(self) -> list[dict[str, Any]]:
        """The study's verdicts on the thesis' claims ({"claim", "error_on", "holds", "reason", …}; [] without)."""
        return list(self.summary.get("verdicts", []))

    @property
    def aggregate(self) -> dict[str, Any]:
        """{error_on: {condition: {method: {metric: {"mean", "std", "min", "max", "n"}, "runs", "diverged", …}}}}."""
        return self.summary["aggregate"]


@dataclass
class SweepResult(FolderResult):
    """What :func:`workbench.run_sweep` returns: what one invocation did.

    name: the sweep's name; folder: its folder (``runs/<id>.json`` per finished run,
    ``index.json``, ``config.json``, the report); total: runs in the grid; skipped: already on
    disk; computed: now; errors: runs that raised (stored with status "error"); lost: runs the
    infrastructure lost (not stored, rerun next time); wall_time_s: of this invocation;
    interrupted: stopped by Ctrl-C (what finished is stored). summary: these numbers as a dict.
    ``workbench.load_sweep(folder)`` reads the runs as one table.
    """

    name: str = ""
    total: int = 0
    skipped: int = 0
    computed: int = 0
    errors: int = 0
    lost: int = 0
    wall_time_s: float = 0.0
    interrupted: bool = False

    @classmethod
    def of(cls, name: str, folder: Path, total: int, skipped: int, computed: int, errors: int, lost: int,
           wall_time_s: float, interrupted: bool = False) -> "SweepResult":
        counts = {"name": name, "folder": str(folder), "total": total, "skipped": skipped, "computed": computed,
                  "errors": errors, "lost": lost, "wall_time_s": wall_time_s, "interrupted": interrupted}
        line = (f"sweep {name}: {total} runs; {skipped} already done, {computed} computed now ({errors} raised), "
                f"{lost} lost to the infrastructure; {wall_time_s:.1f} s")
        return cls("sweep", counts, {"sweep": name}, ("sweep",), lines=[line], folder=Path(folder), name=name,
                   total=total,
                   skipped=skipped, computed=computed, errors=errors, lost=lost, wall_time_s=wall_time_s,
                   interrupted=interrupted)
