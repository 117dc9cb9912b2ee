"""What an export returns and writes (``export.json``): the folder, the sizes, the check against
the Python solve and the two times per solve."""
from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

__all__ = ["ExportResult", "CHECK_TOLERANCE"]

#: The largest |u_C − u_Python| over every control of every instance that counts as identical.
CHECK_TOLERANCE = 1e-10


def _us(seconds: float | None) -> str:
    return "n/a" if seconds is None else f"{seconds * 1e6:.2f} µs"


@dataclass
class ExportResult:
    """One exported method: ``folder`` holds the C, the instances and both solutions.

    ``c_time_*_s``: time per solve measured in C around ``<name>_solve`` (None when not built);
    ``python_time_*_s``: the Python-side end-to-end solve call of the same method on the same
    instances (what ``workbench compare`` reports as t_med). ``max_control_difference``: the
    largest |u_C − u_Python|; ``status_mismatches`` / ``iteration_mismatches``: instances where
    status or iteration counts differ; ``needed_libraries``: the binary's shared-library
    dependencies (readelf -d); ``allocation_symbols``: malloc-family symbols the solver's object
    files need (``nm -u``; empty: no dynamic allocation in the solve; None: nm missing);
    ``same_source_as_python``: the exported solve's C is the source the Python side compiled
    (its cache file; None where that is not on disk, e.g. jit=False).
    """

    folder: str
    name: str
    problem: str
    scenario: str
    method: str
    solver: str
    flags: list[str]
    instances: int
    layout: dict[str, Any]
    work_sizes: dict[str, int]
    work_bytes: int
    command: str
    python_time_median_s: float
    python_time_p95_s: float
    built: bool = False
    build_note: str = ""
    c_time_median_s: float | None = None
    c_time_p95_s: float | None = None
    max_control_difference: float | None = None
    status_mismatches: int | None = None
    iteration_mismatches: int | None = None
    needed_libraries: list[str] = field(default_factory=list)
    allocation_symbols: list[str] | None = field(default_factory=list)
    files: list[str] = field(default_factory=list)
    same_source_as_python: bool | None = None

    @property
    def matches(self) -> bool:
        """Every control within :data:`CHECK_TOLERANCE`, every status and iteration count equal."""
        return (self.built and self.max_control_difference is not None
                and self.max_control_difference <= CHECK_TOLERANCE
                and self.status_mismatches == 0 and self.iteration_mismatches == 0)

    @property
    def c_speedup(self) -> float | None:
        """Python-side time over C time (medians): the share of the call overhead made visible."""
        if not self.c_time_median_s or self.c_time_median_s <= 0:
            return None
        return self.python_time_median_s / self.c_time_median_s

    def to_json(self) -> dict[str, Any]:
        return {**asdict(self), "matches": self.matches, "c_speedup": self.c_speedup,
                "check_tolerance": CHECK_TOLERANCE}

    def text(self) -> str:
        """What ``workbench export`` prints."""
        lines = [f"exported {self.method} on {self.problem}/{self.scenario} to {self.folder}/ as {self.name}_solve "
                 f"({self.instances} instances)",
                 f"work space: {self.work_bytes} bytes, static (arg {self.work_sizes['arg']}, res "
                 f"{self.work_sizes['res']}, iw {self.work_sizes['iw']}, w {self.work_sizes['w']})"]
        if not self.built:
            lines.append(f"not built: {self.build_note}")
        else:
            alloc = ("not checked (nm missing)" if self.allocation_symbols is None
                     else ", ".join(self.allocation_symbols) or "none")
            lines.append(f"{self.build_note}: {Path(self.folder, self.name + '_example')} ({' '.join(self.flags)}); links "
                         f"{', '.join(self.needed_libraries) or 'nothing'}; allocation in the solve: "
                         f"{alloc}")
            verdict = "identical" if self.matches else "DIFFERENT"
            same = {True: "the same C source as the Python side's", False: "NOT the Python side's C source",
                    None: "Python side not compiled"}[self.same_source_as_python]
            lines.append(f"solve: {same}")
            lines.append(f"check against Python: {verdict} (max |u_C - u_Python| = {self.max_control_difference:.1e}, "
                         f"status differs on {self.status_mismatches}, iterations on {self.iteration_mismatches} "
                         f"of {self.instances})")
            ratio = self.c_speedup
            lines.append(f"C:      median {_us(self.c_time_median_s)}, p95 {_us(self.c_time_p95_s)} per solve")
        lines.append(f"Python: median {_us(self.python_time_median_s)}, p95 {_us(self.python_time_p95_s)} per solve "
                     f"(end-to-end call of the same method)")
        if self.built and self.c_speedup is not None:
            lines.append(f"Python-side time / C time = {ratio:.2f} (median)")
        return "\n".join(lines)
