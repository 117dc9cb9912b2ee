"""Typed results: what an experiment, a comparison or a study hands back to its caller.

A :class:`Result` is data in memory — the summary dict (exactly the JSON that ``--json``
writes), the labelled logs and further artifacts, and the names of its figure sets — plus
:meth:`Result.save`, which writes the data to a folder that appears whole or not at all
(written under a hidden temporary name beside it, then renamed; a folder holding another run's
files is refused unless ``overwrite``: :mod:`workbench.experiments.folders`), together with its
full configuration, and renders the folder's report (``report.md``, a self-contained
``report.html`` and the figures as PNG files).

Figures are made one way: a registered figure set (:mod:`workbench.report.figures.registry`)
draws them from the data a result saves. The report draws them from the folder's files (so
``workbench report FOLDER`` regenerates every one); :attr:`Result.figures` draws them from the
data in memory with the same functions, when first asked for (``matplotlib.figure.Figure``
objects made without pyplot, so nothing global is touched).
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from workbench.core.io import atomic_write_bytes, atomic_write_json, atomic_write_text, to_jsonable
from workbench.experiments.folders import OWNER_FILE, check_output_folder, write_folder

__all__ = ["Result", "ExperimentResult", "check_output_folder", "write_folder"]


@dataclass
class Result:
    """Base of the typed results. ``summary``: the ``--json`` dict; ``config``: the full
    configuration (saved as config.json with the renderer ``kind`` and the figure sets);
    ``artifacts``: file name → content (dict/list → JSON, str → text, bytes → as is, a pandas
    DataFrame → CSV); ``draw``: the names of the figure sets drawn from this data (saved as
    config.json's ``"figures"``); ``lines``: the compact human summary a CLI run ends with."""

    kind: str
    summary: dict[str, Any]
    config: dict[str, Any] = field(default_factory=dict)
    draw: tuple[str, ...] = ()
    artifacts: dict[str, Any] = field(default_factory=dict)
    lines: list[str] = field(default_factory=list)
    _figures: dict[str, Any] | None = field(default=None, init=False, repr=False, compare=False)

    @property
    def figures(self) -> dict[str, Any]:
        """name → matplotlib Figure: the result's figure sets drawn from its data in memory (once,
        on first use) — the figures its saved report draws from the folder's files."""
        if self._figures is None:
            from workbench.report.figures.registry import draw_figures
            self._figures = draw_figures(self.draw, self.data())
        return self._figures

    def data(self) -> Any:
        """What the figure sets draw from (:class:`~workbench.report.figures.data.ResultData`)."""
        from workbench.report.figures.data import ResultData
        return ResultData(self.summary, {"kind": self.kind, **self.config}, {}, self.artifacts)

    def save(self, folder: str | os.PathLike, report: bool = True, *, overwrite: bool = False,
             owner: tuple[str, str] | None = None) -> Path:
        """Write the result into ``folder`` (whole or not at all) and render its report (its
        figures drawn from the written files); ``report=False``: the data and the figures only.
        A folder that already holds files is refused (ValueError naming it) unless ``overwrite``,
        which replaces it whole (:mod:`workbench.experiments.folders`); owner: the (kind, name) of
        a resumable run that worked in ``folder`` itself (replaced whole, its ``runs/`` kept)."""
        def write(tmp: Path) -> None:
            self._write(tmp)
            if report:
                from workbench.report import renderers
                renderers.render_kind(tmp, self.kind)
            else:
                from workbench.report.figures.render import folder_figures
                for name, _, png in folder_figures(tmp):
                    atomic_write_bytes(tmp / name, png)
        keep = ("runs", OWNER_FILE) if owner is not None else ()
        return write_folder(folder, write, overwrite=overwrite, owner=owner, keep=keep)

    def _write(self, folder: Path) -> None:
        atomic_write_json(folder / "config.json", {"kind": self.kind, **self.config, "figures": list(self.draw)})
        for name, content in self.artifacts.items():
            _write_artifact(folder / name, content)
        atomic_write_json(folder / "summary.json", self.summary)

    def json(self, ensure_ascii: bool = True) -> str:
        """The summary as the JSON text ``--json`` writes (ensure_ascii=False: µ, ×, — as they are)."""
        return json.dumps(to_jsonable(self.summary), indent=2, ensure_ascii=ensure_ascii) + "\n"

    def text(self) -> str:
        """A compact human summary: the few numbers that answer the run's question."""
        return "\n".join(self.lines) if self.lines else f"{self.kind}: done"


def _write_artifact(path: Path, content: Any) -> None:
    if isinstance(content, (dict, list)):
        atomic_write_json(path, content)
    elif isinstance(content, str):
        atomic_write_text(path, content)
    elif isinstance(content, (bytes, bytearray)):
        atomic_write_bytes(path, bytes(content))
    elif hasattr(content, "to_csv"):
        atomic_write_text(path, content.to_csv(index=False))
    else:
        raise TypeError(f"artifact {path.name}: cannot write a {type(content).__name__}")


@dataclass
class ExperimentResult(Result):
    """What :func:`workbench.run_experiment` returns.

    experiment: its name; options: the typed options it ran with; summary: exactly the JSON of
    ``workbench simulate NAME --json``; logs: label → :class:`~workbench.loop.simulate.RunLog`
    (saved as ``log_LABEL.nc`` + ``log_LABEL.config.json``).
    """

    experiment: str = ""
    options: Any = None
    logs: dict[str, Any] = field(default_factory=dict)

    @property
    def log(self) -> Any:
        """The run's log (the adaptive one where several variants ran)."""
        if not self.logs:
            raise ValueError(f"{self.experiment}: this experiment keeps no closed-loop log")
        return self.logs.get("adaptive", next(iter(self.logs.values())))

    def data(self) -> Any:
        from workbench.report.figures.data import ResultData, log_label
        return ResultData(self.summary, {"kind": self.kind, **self.config},
                          {log_label(self._log_name(label)): log for label, log in self.logs.items()}, self.artifacts)

    @staticmethod
    def _log_name(label: str) -> str:
        """The file stem a log is saved under: ``log``, ``log_teaching`` as they are, else ``log_LABEL``."""
        return label if label.startswith("log") else f"log_{label}"

    def _write(self, folder: Path) -> None:
        from workbench.loop.log import save_log
        for label, log in self.logs.items():
            save_log(log, folder, self._log_name(label))
        super()._write(folder)
