"""One look per method, the same in every figure and every report.

:func:`method_style` maps a method's name to matplotlib keyword arguments (colour, marker, line
style) from the name alone — never from its position in a figure — so a method is drawn the
same way in a comparison, a sweep and a benchmark. The formulation sets the line style
(constrained solid, embedded dashed, single-constraint dotted) and the solver the marker, so a
line says what it is even in grey; the known formulation × solver pairs each have a colour of
their own (no two alike). A name outside the table (a labelled variant, a peer, a user's
solver) takes the line style of its formulation where the name starts with one, and a colour
and marker derived from a hash of the name (stable across runs and machines).
"""
from __future__ import annotations

import hashlib
from typing import Any

__all__ = ["method_style", "PALETTE", "KNOWN"]

#: distinct colours (Kelly's colours of maximum contrast, white and near-greys left out, plus black)
PALETTE = ("#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf",
           "#bcbd22", "#000000", "#0b3d91", "#f6a600", "#b3446c", "#848482", "#008856", "#e68fac",
           "#0067a5", "#f99379", "#604e97", "#882d17", "#8db600", "#654522", "#2b3d26", "#dcd300")

LINESTYLES = {"constrained": "-", "embedded": "--", "single-constraint": ":"}
MARKERS = {"ipopt": "o", "sqp-osqp": "s", "sqp-hpipm": "D", "fatrop": "^", "reduced-gradient": "v",
           "gradient-newton": "P", "gradient-descent": "X", "newton-compiled": "*", "riccati-newton": "h",
           "do-mpc": "p"}
_MORE_MARKERS = ("o", "s", "D", "^", "v", "P", "X", "*", "h", "p", "<", ">", "d", "H", "8")

#: the colour of every known pair (each different)
KNOWN = {f"{f}/{s}": PALETTE[i] for i, (f, s) in enumerate(
    [("constrained", s) for s in ("ipopt", "fatrop", "sqp-osqp", "sqp-hpipm", "reduced-gradient", "do-mpc")]
    + [("embedded", s) for s in ("riccati-newton", "newton-compiled", "gradient-newton", "ipopt", "sqp-osqp",
                                 "gradient-descent")]
    + [("single-constraint", s) for s in ("reduced-gradient", "ipopt", "sqp-osqp")]
    + [("constrained", s) for s in ("gradient-newton", "gradient-descent", "newton-compiled", "riccati-newton")]
    + [("embedded", s) for s in ("fatrop", "sqp-hpipm", "reduced-gradient", "do-mpc")])}


def method_style(name: str) -> dict[str, Any]:
    """``{"color", "marker", "linestyle"}`` for the method ``name`` (see the module docstring):
    pass as ``ax.plot(x, y, **method_style(m), label=m)``."""
    text = str(name)
    formulation, _, solver = text.partition("/")
    linestyle = next((ls for f, ls in LINESTYLES.items() if formulation.startswith(f)), "-.")
    if text in KNOWN:
        return {"color": KNOWN[text], "marker": MARKERS.get(solver, "o"), "linestyle": linestyle}
    h = int.from_bytes(hashlib.sha1(text.encode()).digest()[:8], "big")
    base = solver.split(" ")[0]
    marker = MARKERS.get(base) if any(formulation.startswith(f) for f in LINESTYLES) else None
    return {"color": PALETTE[h % len(PALETTE)], "marker": marker or _MORE_MARKERS[(h // len(PALETTE)) % len(_MORE_MARKERS)],
            "linestyle": linestyle}
