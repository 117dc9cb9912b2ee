"""Typed results: what an experiment, a comparison or a study hands back to its caller.

A :class:`Result` is data in memory — the summary dict (exactly the JSON that ``--json``
writes), the labelled logs, the figures (``matplotlib.figure.Figure`` objects, made without
pyplot, so nothing global is touched) and further artifacts — plus :meth:`Result.save`,
which writes all of it to a folder that appears whole or not at all (written under a hidden
temporary name beside it, then renamed), together with its full configuration, and renders
the folder's report (``report.md`` and a self-contained ``report.html``).
"""
from __future__ import annotations

import io
import json
import os
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from workbench.core.io import atomic_write_bytes, atomic_write_json, atomic_write_text, to_jsonable

__all__ = ["Result", "ExperimentResult", "check_output_folder", "figure_png", "write_folder"]


def figure_png(fig: Any, dpi: int = 90) -> bytes:
    """PNG bytes of a matplotlib Figure (or the bytes themselves)."""
    if isinstance(fig, (bytes, bytearray)):
        return bytes(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None})
    return buf.getvalue()


def check_output_folder(folder: str | os.PathLike, what: str = "out") -> Path:
    """``folder`` as a Path usable for results, or ValueError before any computation: not an
    existing file, and its nearest existing parent is a writable folder. what: the argument's
    name in the message (``out``, ``--out``)."""
    path = Path(folder)
    if str(folder) == "":
        raise ValueError(f"{what}: empty path")
    if path.exists() and not path.is_dir():
        raise ValueError(f"{what}: {str(path)!r} is a file, not a folder")
    parent = path if path.exists() else next((p for p in path.absolute().parents if p.exists()), None)
    if parent is None or not parent.is_dir():
        raise ValueError(f"{what}: {str(path)!r}: no existing parent folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ValueError(f"{what}: {str(parent)!r} is not writable")
    return path


def write_folder(folder: str | os.PathLike, write: Any) -> Path:
    """Run ``write(tmp)`` into a hidden temporary folder beside ``folder`` and move the result
    into place: a new (or empty) folder appears at once, whole; into an existing folder every
    file is moved by an atomic rename, the report last. ``folder`` is returned."""
    folder = check_output_folder(folder)
    parent = folder.absolute().parent
    parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{folder.name}.partial-", dir=parent))
    try:
        write(tmp)
        if not folder.exists() or (folder.is_dir() and not any(folder.iterdir())):
            if folder.exists():
                folder.rmdir()
            os.replace(tmp, folder)
            return folder
        last = ("report.md", "report.html", "summary.json")
        entries = sorted(tmp.rglob("*"), key=lambda p: (p.name in last, last.index(p.name) if p.name in last else 0))
        for src in entries:
            if src.is_dir():
                continue
            dst = folder / src.relative_to(tmp)
            dst.parent.mkdir(parents=True, exist_ok=True)
            os.replace(src, dst)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    return folder


@dataclass
class Result:
    """Base of the typed results. ``summary``: the ``--json`` dict; ``config``: the full
    configuration (saved as config.json with the renderer ``kind``); ``figures``: name →
    Figure; ``artifacts``: file name → content (dict/list → JSON, str → text, bytes → as is,
    a pandas DataFrame → CSV); lines: the compact human summary a CLI run ends with."""

    kind: str
    summary: dict[str, Any]
    config: dict[str, Any] = field(default_factory=dict)
    figures: dict[str, Any] = field(default_factory=dict)
    artifacts: dict[str, Any] = field(default_factory=dict)
    lines: list[str] = field(default_factory=list)

    def save(self, folder: str | os.PathLike, report: bool = True) -> Path:
        """Write the result into ``folder`` (whole or not at all) and render its report."""
        def write(tmp: Path) -> None:
            self._write(tmp)
            if report:
                from workbench.report import renderers
                renderers.render_kind(tmp, self.kind)
        return write_folder(folder, write)

    def _write(self, folder: Path) -> None:
        atomic_write_json(folder / "config.json", {"kind": self.kind, **self.config, "figures": sorted(self.figures)})
        for name, content in self.artifacts.items():
            _write_artifact(folder / name, content)
        for name, fig in self.figures.items():
            atomic_write_bytes(folder / f"{name}.png", figure_png(fig))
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

    def _write(self, folder: Path) -> None:
        from workbench.loop.log import save_log
        for label, log in self.logs.items():
            save_log(log, folder, label if label.startswith("log") else f"log_{label}")
        super()._write(folder)
