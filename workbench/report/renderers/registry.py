"""The renderer registry: a folder's ``config.json`` names a *kind*, looked up here — never a
module or a function to import. A new renderer is one module of
:mod:`workbench.report.renderers` decorated with :func:`register_renderer`; the registry's home
is that package, so it is found without any import list."""
from __future__ import annotations

from pathlib import Path
from typing import Callable

from workbench.core.registry import Registry

__all__ = ["RENDERERS", "register_renderer"]

RENDERERS: Registry[Callable[[Path], Path]] = Registry("report kind", home="workbench.report.renderers")


def register_renderer(kind: str) -> Callable[[Callable[[Path], Path]], Callable[[Path], Path]]:
    """Decorator: ``@register_renderer("study") def render_study(folder) -> Path`` (the report path)."""
    def deco(fn: Callable[[Path], Path]) -> Callable[[Path], Path]:
        RENDERERS.add(kind, fn)
        return fn
    return deco
