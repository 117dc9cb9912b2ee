"""A report opened in a real headless browser (Debian's ``chromium``; ``.ci/run`` installs it):
which images loaded, which links point nowhere, and the page's section order.

The page is a copy of the report with one script appended that waits for the load event and
writes what it found into the DOM; ``chromium --dump-dom`` prints the DOM after loading, so no
driver library is needed. The launch flags are those this machine's Chromium needs as root and
without network (no sandbox, no background networking, a fresh profile folder).
"""
from __future__ import annotations

import html
import json
import re
import shutil
import subprocess
import tempfile
from pathlib import Path
from urllib.parse import unquote, urlparse

__all__ = ["chromium", "open_in_browser", "broken_links"]

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--disable-dev-shm-usage", "--virtual-time-budget=10000"]

_PROBE = """<script>
window.addEventListener('load', () => {
  const images = [...document.images].map(i => ({alt: i.alt, ok: i.complete && i.naturalWidth > 0,
                                                 width: i.naturalWidth, height: i.naturalHeight}));
  const links = [...document.querySelectorAll('a[href]')].map(a => a.getAttribute('href'));
  const ids = [...document.querySelectorAll('[id]')].map(e => e.id);
  const order = [...document.querySelectorAll('h2, figure, details')].map(e =>
      e.tagName === 'H2' ? 'h2:' + e.textContent : (e.tagName === 'FIGURE' ? 'figure' : 'details'));
  const out = document.createElement('pre');
  out.id = 'wb-browser-probe';
  out.textContent = JSON.stringify({images, links, ids, order, title: document.title});
  document.body.appendChild(out);
});
</script>"""


def chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")


def open_in_browser(report: Path, timeout: float = 120.0) -> dict:
    """Load ``report`` (an HTML file) in headless Chromium; returns {"images": [{alt, ok, width,
    height}], "links": [href], "ids": [...], "order": [section order], "title"}."""
    exe = chromium()
    if exe is None:
        raise RuntimeError("chromium is not installed")
    text = report.read_text(encoding="utf-8")
    with tempfile.TemporaryDirectory(prefix="wb-browser-") as tmp:
        page = report.parent / f".browser-probe-{report.stem}.html"  # beside the report: relative links resolve
        page.write_text(text.replace("</body>", _PROBE + "</body>") if "</body>" in text else text + _PROBE,
                        encoding="utf-8")
        try:
            run = subprocess.run([exe, *FLAGS, f"--user-data-dir={tmp}", "--dump-dom", page.resolve().as_uri()],
                                 capture_output=True, text=True, timeout=timeout)
        finally:
            page.unlink(missing_ok=True)
    found = re.search(r'<pre id="wb-browser-probe">(.*?)</pre>', run.stdout, re.S)
    if found is None:
        raise RuntimeError(f"chromium printed no probe result (exit {run.returncode}): {run.stderr[-2000:]}")
    return json.loads(html.unescape(found.group(1)))


def broken_links(report: Path, page: dict) -> list[str]:
    """Links of a loaded page that lead nowhere: an anchor without its element, a relative path
    to a missing file, or any address off this machine (a report must be readable offline)."""
    bad = []
    for href in page["links"]:
        url = urlparse(href)
        if href.startswith("#"):
            if unquote(href[1:]) not in page["ids"]:
                bad.append(f"{href}: no element with that id")
        elif url.scheme in ("http", "https", "ftp") or href.startswith("//"):
            bad.append(f"{href}: off this machine")
        elif url.scheme in ("", "file"):
            target = Path(unquote(url.path)) if url.scheme == "file" else report.parent / unquote(url.path)
            if not target.exists():
                bad.append(f"{href}: no such file")
    return bad
