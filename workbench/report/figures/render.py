"""A saved folder's figures, drawn now from its files: the one way a report gets its figures.

The folder names its figure sets — ``config.json``'s ``"figures"`` (a study's ``study.json``'s)
— and :func:`folder_figures` looks them up in :data:`~workbench.report.figures.registry.FIGURES`
and draws them from the folder's data (:func:`~workbench.report.figures.data.read_result_data`).
A folder written before its figures were named this way (its ``"figures"`` lists file names)
keeps the PNG files it has.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Mapping, Sequence

from workbench.report.figures.data import read_result_data
from workbench.report.figures.registry import FIGURES, caption, draw_figures

__all__ = ["folder_figures", "figure_sets"]


def figure_sets(folder: Path, default: Sequence[str] = ()) -> list[str] | None:
    """The figure sets a folder names (``default`` where it names none); None for a folder that
    lists figure files instead (written before figures were drawn from the data)."""
    for name in ("config.json", "study.json"):
        path = folder / name
        if path.is_file():
            value = json.loads(path.read_text()).get("figures")
            if value is not None:
                names = [str(v) for v in value]
                return names if all(n in FIGURES for n in names) else None
    return list(default)


def folder_figures(folder: str | Path, default: Sequence[str] = (),
                   captions: Mapping[str, str] | None = None) -> list[tuple[str, str, bytes]]:
    """(file name, caption, PNG bytes) of every figure of a saved folder, in order: its figure
    sets (``default`` where it names none) drawn from its files; ``captions`` override the sets'."""
    from workbench.report.document import fig_bytes

    folder = Path(folder)
    names = figure_sets(folder, default)
    if names is None:  # a folder of figure files
        return [(p.name, p.stem.replace("_", " ").replace("-", " "), p.read_bytes())
                for p in sorted(folder.glob("*.png")) if not p.name.startswith(".")]
    figures = draw_figures(names, read_result_data(folder)) if names else {}
    return [(f"{n}.png", (captions or {}).get(n) or caption(names, n), fig_bytes(fig)) for n, fig in figures.items()]
