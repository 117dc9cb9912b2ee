"""Figure sets by name: every figure is drawn from the data a result saves, never made at run time.

A *figure set* is ``draw(data) -> {name: Figure}`` registered under a name with
:func:`register_figures` in a module of :mod:`workbench.report.figures` (the registry's home;
no import list). ``data`` is a :class:`~workbench.report.figures.data.ResultData` — the summary,
configuration, logs and artifacts of a result, in memory or read back from its folder — so the
same function draws a notebook's ``result.figures`` and the PNGs of ``workbench report FOLDER``.
A result names its figure sets in its configuration (``config.json``'s ``"figures"``); the
renderer looks them up here (a folder never names code to import) and draws them from the
folder's files, so deleting the PNGs and rendering again brings them back.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

from workbench.core.registry import Registry

__all__ = ["FigureSet", "FIGURES", "register_figures", "draw_figures", "caption"]


@dataclass(frozen=True)
class FigureSet:
    """name: the registered name; draw(data) -> {figure name: Figure} (only what the data allows:
    a figure whose signals the run did not log is left out); captions: figure name → caption in
    the report (else the name in words)."""

    name: str
    draw: Callable[[Any], dict[str, Any]]
    captions: Mapping[str, str] = field(default_factory=dict)


FIGURES: Registry[FigureSet] = Registry("figure set", home="workbench.report.figures")


def register_figures(name: str, captions: Mapping[str, str] | None = None) -> Callable:
    """Decorator: ``@register_figures("closed-loop") def draw(data) -> {name: Figure}``."""
    def deco(fn: Callable[[Any], dict[str, Any]]) -> Callable[[Any], dict[str, Any]]:
        FIGURES.add(name, FigureSet(name, fn, dict(captions or {})))
        return fn
    return deco


def draw_figures(names: Sequence[str], data: Any) -> dict[str, Any]:
    """Every figure of the figure sets ``names`` drawn from ``data``, in order (an unknown name is a
    ValueError listing the registered ones)."""
    out: dict[str, Any] = {}
    for name in names:
        out.update(FIGURES.get(name).draw(data))
    return out


def caption(names: Sequence[str], figure: str) -> str:
    """The caption of ``figure`` in the first of the figure sets ``names`` that gives one, else
    its name in words."""
    for name in names:
        text = FIGURES.get(name).captions.get(figure)
        if text:
            return text
    return re.sub(r"[_-]+", " ", figure)
