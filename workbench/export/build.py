"""Build, run and inspect an exported folder with the system tools (make, cc, nm, readelf).

Nothing here is hidden: a failing ``make`` or example run raises ``RuntimeError`` with the
tool's output; a missing compiler or ``make`` is reported by :func:`why_not_buildable`.
"""
from __future__ import annotations

import re
import shlex
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd

from workbench.core.compile import find_compiler
from workbench.export.example import build_steps

__all__ = ["why_not_buildable", "build", "run_example", "read_solutions", "linked_libraries", "allocation_symbols",
           "compare_solutions"]

_ALLOCATORS = {"malloc", "calloc", "realloc", "free", "aligned_alloc", "posix_memalign", "memalign", "valloc",
               "pvalloc", "reallocarray"}
_TIMES = re.compile(r"median ([0-9.eE+-]+) µs, p95 ([0-9.eE+-]+) µs per solve")


def why_not_buildable() -> str | None:
    """None where a C compiler exists, else why nothing can be built."""
    if find_compiler() is None:
        return "no C compiler found (set $CC or install gcc/clang)"
    return None


def _run(cmd: list[str], cwd: Path, what: str, timeout: float = 600) -> str:
    out = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout)
    if out.returncode != 0:
        raise RuntimeError(f"{what} failed ({' '.join(cmd)} in {cwd}, exit {out.returncode}):\n"
                           f"{(out.stdout + out.stderr)[-4000:]}")
    return out.stdout


def build(folder: Path, name: str, flags: tuple[str, ...], use_make: bool = True) -> tuple[Path, str]:
    """``make`` in ``folder`` with the compiler :func:`workbench.core.compile.find_compiler` finds
    (the Makefile's ``cc`` where that is the one); where ``make`` is missing (or not ``use_make``)
    the Makefile's recipes run directly (:func:`build_steps`). Returns the example binary and how
    it was built."""
    cc = find_compiler()
    if use_make and shutil.which("make"):
        _run(["make", "-s", f"CC={cc}", f"{name}_example"], folder, "building the exported solver")
        return folder / f"{name}_example", "make"
    for args in build_steps(name, flags):
        _run([*shlex.split(cc), *args], folder, "building the exported solver")
    return folder / f"{name}_example", "the Makefile's recipes run directly (no make)"


def run_example(folder: Path, name: str, repeats: int = 1) -> tuple[float, float, str]:
    """Run ``./<name>_example instances.csv solutions.csv repeats``: (median, p95) per solve in
    seconds as it printed them, and its output."""
    text = _run([f"./{name}_example", "instances.csv", "solutions.csv", str(int(repeats))], folder,
                "running the exported example")
    found = _TIMES.search(text)
    if found is None:
        raise RuntimeError(f"the example printed no 'median X µs, p95 Y µs per solve' line:\n{text}")
    return float(found.group(1)) * 1e-6, float(found.group(2)) * 1e-6, text


def read_solutions(path: Path) -> pd.DataFrame:
    return pd.read_csv(path, keep_default_na=False, na_values=[])


def compare_solutions(c: pd.DataFrame, python: pd.DataFrame, n_controls: int) -> tuple[float, int, int]:
    """(max |u_C − u_Python|, instances whose status differs, instances whose iterations differ);
    a non-finite difference counts as infinite."""
    if len(c) != len(python):
        raise RuntimeError(f"the example wrote {len(c)} solutions for {len(python)} instances")
    cols = [f"u[{i}]" for i in range(n_controls)]
    diff = np.abs(c[cols].to_numpy(float) - python[cols].to_numpy(float))
    worst = float(np.max(np.where(np.isfinite(diff), diff, np.inf), initial=0.0))
    status = int((c["status"].astype(str).to_numpy() != python["status"].astype(str).to_numpy()).sum())
    its = int(((c["iterations"].to_numpy(int) != python["iterations"].to_numpy(int))
               | (c["outer_iterations"].to_numpy(int) != python["outer_iterations"].to_numpy(int))).sum())
    return worst, status, its


def linked_libraries(binary: Path) -> list[str]:
    """The NEEDED entries of ``binary`` (readelf -d; ldd where readelf is missing)."""
    if shutil.which("readelf"):
        text = _run(["readelf", "-d", str(binary)], binary.parent, "readelf")
        return re.findall(r"\(NEEDED\)\s+Shared library: \[([^\]]+)\]", text)
    if shutil.which("ldd"):
        text = _run(["ldd", str(binary)], binary.parent, "ldd")
        return [line.split()[0] for line in text.splitlines() if "=>" in line]
    return []


def allocation_symbols(objects: list[Path]) -> list[str] | None:
    """The malloc-family symbols the object files need (``nm -u``); None where nm is missing."""
    if not shutil.which("nm"):
        return None
    found: set[str] = set()
    for obj in objects:
        text = _run(["nm", "-u", str(obj)], obj.parent, "nm")
        found |= {line.split()[-1].split("@")[0] for line in text.splitlines() if line.strip()} & _ALLOCATORS
    return sorted(found)
