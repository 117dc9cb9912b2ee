"""One report content, two formats: Markdown (figures as PNG files beside it) and one
self-contained HTML file (figures embedded), plus the number formatting every renderer shares."""
from __future__ import annotations

import base64
import html
import io
import platform
import re
from contextlib import contextmanager
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Iterable, Iterator, Sequence

import numpy as np
import pandas as pd

from workbench.core.io import atomic_write_bytes, atomic_write_text
from workbench.metrics.margin import tie

__all__ = ["Document", "GENERATED_PREFIX", "TOLERANCE_KEYS", "fmt", "us", "cell", "flatten",
           "dist_row", "machine_table", "fig_bytes", "speed_ratio", "duration", "folder_title"]

GENERATED_PREFIX = "generated "
TOLERANCE_KEYS = re.compile(r"(tol|eps|gtol|xtol|ftol|max_iter|alpha|a1|a2|beta)", re.I)


@dataclass
class Document:
    """A report as blocks, written both as Markdown (figures as PNG files beside it) and as one
    self-contained HTML file (figures embedded as base64)."""

    title: str
    blocks: list[tuple] = field(default_factory=list)

    def heading(self, text: str, level: int = 2) -> None:
        self.blocks.append(("h", level, text))

    def para(self, text: str) -> None:
        self.blocks.append(("p", text))

    def bullets(self, items: Iterable[str]) -> None:
        self.blocks.append(("ul", list(items)))

    def table(self, header: Sequence[str], rows: Iterable[Sequence[Any]]) -> None:
        self.blocks.append(("table", list(header), [[str(c) for c in r] for r in rows]))

    def code(self, text: str, lang: str = "") -> None:
        self.blocks.append(("code", text, lang))

    def figure(self, name: str, caption: str, png: bytes) -> None:
        self.blocks.append(("fig", name, caption, png))

    @contextmanager
    def collapsed(self, summary: str) -> Iterator[None]:
        """``with doc.collapsed("Options"): …``: the blocks added inside are one section a reader
        opens on demand (HTML ``<details>``, which Markdown viewers render too)."""
        self.blocks.append(("details", summary))
        try:
            yield
        finally:
            self.blocks.append(("/details",))

    def add_markdown(self, text: str, folder: Path | None = None, skip_title: bool = True) -> None:
        """Append a Markdown text written by someone else (headings, tables, lists, code, images,
        paragraphs), so its content appears in both formats; images are read from ``folder``."""
        lines = text.splitlines()
        i, para = 0, []

        def flush() -> None:
            if para:
                self.para(" ".join(para))
                para.clear()
        while i < len(lines):
            line = lines[i].rstrip()
            if not line.strip():
                flush()
            elif line.startswith("```"):
                flush()
                j = i + 1
                while j < len(lines) and not lines[j].startswith("```"):
                    j += 1
                self.code("\n".join(lines[i + 1:j]), line[3:].strip())
                i = j
            elif line.startswith("#"):
                flush()
                level = len(line) - len(line.lstrip("#"))
                if not (skip_title and level == 1):
                    self.heading(line[level:].strip(), min(level + 1, 6))
            elif line.startswith("|"):
                flush()
                rows = []
                while i < len(lines) and lines[i].startswith("|"):
                    cells = [c.strip() for c in lines[i].strip().strip("|").split("|")]
                    if not all(re.fullmatch(r":?-{2,}:?", c) for c in cells):
                        rows.append(cells)
                    i += 1
                i -= 1
                if rows:
                    self.table(rows[0], rows[1:])
            elif re.match(r"\s*[-*] ", line):
                flush()
                items = []
                while i < len(lines) and re.match(r"\s*[-*] ", lines[i]):
                    items.append(re.sub(r"^\s*[-*] ", "", lines[i]).strip())
                    i += 1
                i -= 1
                self.bullets(items)
            elif (m := re.fullmatch(r"!\[(.*)\]\((.+)\)", line.strip())) and folder is not None \
                    and (folder / m.group(2)).is_file():
                flush()
                self.figure(Path(m.group(2)).name, m.group(1), (folder / m.group(2)).read_bytes())
            else:
                para.append(line.strip())
            i += 1
        flush()

    def markdown(self, footer: str) -> str:
        out = [f"# {self.title}", ""]
        for b in self.blocks:
            if b[0] == "h":
                out += ["#" * b[1] + " " + b[2], ""]
            elif b[0] == "p":
                out += [b[1], ""]
            elif b[0] == "ul":
                out += [f"- {x}" for x in b[1]] + [""]
            elif b[0] == "table":
                out.append("| " + " | ".join(b[1]) + " |")
                out.append("|" + "---|" * len(b[1]))
                out += ["| " + " | ".join(c.replace("|", "\\|") for c in r) + " |" for r in b[2]]
                out.append("")
            elif b[0] == "code":
                out += [f"```{b[2]}", b[1].rstrip("\n"), "```", ""]
            elif b[0] == "fig":
                out += [f"![{b[2]}]({b[1]})", ""]
            elif b[0] == "details":
                out += [f"<details><summary>{html.escape(b[1])}</summary>", ""]
            elif b[0] == "/details":
                out += ["</details>", ""]
        out.append(f"_{footer}_")
        return "\n".join(out) + "\n"

    def html(self, footer: str) -> str:
        e = html.escape
        out = ["<!DOCTYPE html>", "<html lang=\"en\"><head><meta charset=\"utf-8\">", f"<title>{e(self.title)}</title>",
               "<style>body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;"
               "line-height:1.4}table{border-collapse:collapse;font-size:0.85em;margin:0.5em 0 1em}"
               "td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}td:first-child,th:first-child"
               "{text-align:left}th{background:#f0f0f0}pre{background:#f6f6f6;padding:0.6em;overflow-x:auto;"
               "font-size:0.8em}figure{margin:1em 0}img{max-width:100%}figcaption{font-size:0.9em;color:#444}"
               "details{margin:1em 0;border:1px solid #ddd;padding:0.3em 0.8em}summary{cursor:pointer;font-weight:600}"
               "</style></head><body>", f"<h1>{e(self.title)}</h1>"]
        for b in self.blocks:
            if b[0] == "h":
                out.append(f"<h{b[1]}>{e(b[2])}</h{b[1]}>")
            elif b[0] == "p":
                out.append(f"<p>{_inline(b[1])}</p>")
            elif b[0] == "ul":
                out.append("<ul>" + "".join(f"<li>{_inline(x)}</li>" for x in b[1]) + "</ul>")
            elif b[0] == "table":
                head = "".join(f"<th>{e(h)}</th>" for h in b[1])
                body = "".join("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in r) + "</tr>" for r in b[2])
                out.append(f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")
            elif b[0] == "code":
                out.append(f"<pre><code>{e(b[1])}</code></pre>")
            elif b[0] == "fig":
                data = base64.b64encode(b[3]).decode("ascii")
                out.append(f"<figure><img alt=\"{e(b[2])}\" src=\"data:image/png;base64,{data}\">"
                           f"<figcaption>{e(b[2])}</figcaption></figure>")
            elif b[0] == "details":
                out.append(f"<details><summary>{e(b[1])}</summary>")
            elif b[0] == "/details":
                out.append("</details>")
        out += [f"<p><em>{e(footer)}</em></p>", "</body></html>"]
        return "\n".join(out) + "\n"

    def write(self, folder: Path, stem: str = "report") -> Path:
        """Write STEM.md, STEM.html and the figures' PNG files; returns the Markdown path."""
        for b in self.blocks:
            if b[0] == "fig":
                atomic_write_bytes(folder / b[1], b[3])
        import matplotlib
        footer = (f"{GENERATED_PREFIX}{datetime.now(timezone.utc).strftime('%Y-%m-%d %H:%M UTC')} from the files "
                  f"in this folder (matplotlib {matplotlib.__version__})")
        atomic_write_text(folder / f"{stem}.html", self.html(footer))
        return atomic_write_text(folder / f"{stem}.md", self.markdown(footer))


def _inline(text: str) -> str:
    """Minimal Markdown inline → HTML: **bold** and `code` (everything else escaped)."""
    t = html.escape(text)
    t = re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", t)
    return re.sub(r"`(.+?)`", r"<code>\1</code>", t)


# ----------------------------------------------------------------------------- helpers
def fig_bytes(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100, bbox_inches="tight", metadata={"Software": None})
    return buf.getvalue()


def fmt(v, fmt: str) -> str:
    if v is None or isinstance(v, str):
        return "n/a" if v is None else v
    try:
        f = float(v)
    except (TypeError, ValueError):
        return str(v)
    if not np.isfinite(f):
        return "n/a"
    return fmt.format(v)


def us(v) -> str:
    return fmt(None if v is None else float(v) * 1e6, "{:.1f}")


def folder_title(folder: Path) -> str:
    """The folder's name as the reader will see it: ``Result.save`` renders inside the hidden
    ``.NAME.partial-XXXX`` folder it renames to ``NAME`` afterwards, so the title says NAME."""
    m = re.fullmatch(r"\.(.+)\.partial-[^.]+", folder.name)
    return m.group(1) if m else folder.name


def machine_table(doc: Document, machine: dict | None, note: str = "") -> None:
    doc.heading("Machine and library versions")
    if not machine:
        machine = render_machine()
        note = note or "the run did not record its machine: these are the versions of the rendering machine"
    if note:
        doc.para(note)
    doc.table(["item", "value"], [[k, "n/a" if v is None else v] for k, v in machine.items()])


def render_machine() -> dict[str, Any]:
    import os

    import casadi
    import scipy
    return {"python": platform.python_version(), "platform": platform.platform(), "cpu_count": os.cpu_count(),
            "casadi": casadi.__version__, "numpy": np.__version__, "scipy": scipy.__version__,
            "pandas": pd.__version__}




def read_config(folder: Path) -> dict[str, Any]:
    """A saved folder's config.json, an object (ValueError naming the file when it is missing,
    unreadable or of the wrong shape: :mod:`workbench.report.schemas`)."""
    from workbench.core.boundary.schemas import read_json as read
    from workbench.report.schemas import CONFIG

    path = Path(folder) / "config.json"
    if not path.is_file():
        raise ValueError(f"report: {folder} has no config.json (not a saved run)")
    return read(path, CONFIG, f"report: {path}")


def read_json(path: Path) -> Any:
    """A JSON file of a saved folder (ValueError naming the file when it is missing or unreadable)."""
    from workbench.core.boundary.schemas import read_json as read
    return read(path, None, f"report: {path}")


def flatten(d: dict, prefix: str = "") -> dict[str, Any]:
    """Nested dicts as dotted keys (lists kept as values)."""
    out: dict[str, Any] = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(flatten(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def cell(v) -> str:
    """A table cell: floats with 4 significant digits, lists element-wise, None as n/a."""
    if isinstance(v, float):
        return fmt(v, "{:.4g}")
    if isinstance(v, list):
        return "[" + ", ".join(cell(x) for x in v) + "]"
    return "n/a" if v is None else str(v)


def dist_row(label: str, v: np.ndarray) -> list[str]:
    """label, n, median, p95, min, max [µs] and total [s] of a timing signal."""
    v = v[np.isfinite(v)]
    if not v.size:
        return [label, "0", "n/a", "n/a", "n/a", "n/a", "n/a"]
    return [label, str(v.size), us(np.median(v)), us(np.percentile(v, 95)), us(v.min()), us(v.max()),
            fmt(float(v.sum()), "{:.3f}")]


def duration(seconds: float) -> str:
    """A time with a unit a reader takes in at once: 2.31 s, 4.5 ms, 9.03 µs."""
    if seconds >= 1:
        return f"{seconds:.2f} s"
    if seconds >= 1e-3:
        return f"{seconds * 1e3:.3g} ms"
    return f"{seconds * 1e6:.3g} µs"


def speed_ratio(time: float | None, reference: float | None) -> str:
    """How a time compares with a reference time, in words that cannot mislead:
    "17× faster", "300× slower", "as fast" (a tie under the margin rule, :func:`workbench.metrics.margin.tie`),
    "n/a"."""
    if not time or not reference or not np.isfinite(time) or not np.isfinite(reference) or time <= 0 or reference <= 0:
        return "n/a"
    r = reference / time
    if tie(time, reference):
        return "as fast"
    value = r if r > 1 else 1 / r
    digits = f"{value:.3g}" if value < 100 else f"{value:.0f}"
    return f"{digits}× {'faster' if r > 1 else 'slower'}"
