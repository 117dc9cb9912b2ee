"""Figures by domain, drawn on matplotlib ``Figure`` objects made without pyplot (so making a
figure never switches the caller's backend and nothing global is left open)."""
from __future__ import annotations

from typing import Any

__all__ = ["new_figure"]


def new_figure(nrows: int = 1, ncols: int = 1, **kwargs: Any):
    """``(fig, axes)`` like ``plt.subplots`` but on a pyplot-free Figure (Agg canvas)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=kwargs.pop("figsize", None))
    return fig, fig.subplots(nrows, ncols, **kwargs)
