"""Problem collections for ``workbench benchmark``: named lists of (problem, scenario, horizon,
steps), and the sizes a benchmark runs at.

A collection is data: a :class:`ProblemCollection` of :class:`CollectionEntry` declared in a
module of the built-in problems as ``COLLECTIONS = [...]`` and read by the registry
:data:`COLLECTIONS` (its home is :mod:`workbench_problems`, so a new collection file needs no
list edited). A problem of the collection is one entry: a problem (a built-in name or the path
of a problem file) at one scenario, one horizon HL and a number of replayed steps; the same
problem at two horizons is two entries. A user's own problem files join a run with
``--problems FILE...`` (their default scenario, horizon and steps).
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any, Mapping

from workbench.core.registry import Registry

__all__ = ["CollectionEntry", "ProblemCollection", "COLLECTIONS", "Size", "SIZES", "NO_COLLECTION", "entry_key"]

#: the collection name that means "only the files given with --problems"
NO_COLLECTION = "none"


@dataclass(frozen=True)
class CollectionEntry:
    """One problem of a collection.

    problem: a built-in problem name (``workbench list``) or the path of a problem file;
    scenario: its scenario (None: the problem's default); horizon: HL of a horizon problem
    (None: the scenario's own; a static problem takes none); steps: receding-horizon
    instances replayed at full size (None: the scenario's; a static problem is solved
    ``steps`` times from its start point, default 20); source: where the problem comes from
    (a citation); thesis: whether it is one of the thesis' problems; sizes: the sizes whose
    runs include it (``tiny`` is the size the tests run); skip: method → why it is not run on
    this entry (e.g. a dense build that takes minutes at a long horizon) — such a method counts
    as not solving the problem, with that reason in the report.
    """

    problem: str
    scenario: str | None = None
    horizon: int | None = None
    steps: int | None = None
    source: str = ""
    thesis: bool = False
    sizes: tuple[str, ...] = ("quick", "full")
    skip: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.problem, str) or not self.problem.strip():
            raise ValueError(f"problem: expected a problem name or a path, got {self.problem!r}")
        if self.scenario is not None and (not isinstance(self.scenario, str) or not self.scenario):
            raise ValueError(f"scenario: expected a scenario name or None, got {self.scenario!r}")
        for what, value, least in (("horizon", self.horizon, 2), ("steps", self.steps, 1)):
            if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < least):
                raise ValueError(f"{what}: must be an integer ≥ {least} or None, got {value!r}")
        sizes = tuple(self.sizes)
        if not sizes or any(z not in SIZES for z in sizes):
            raise ValueError(f"sizes: expected a non-empty tuple of {', '.join(SIZES)}, got {self.sizes!r}")
        object.__setattr__(self, "sizes", sizes)
        if not isinstance(self.skip, Mapping) or not all(isinstance(k, str) and isinstance(v, str) and v
                                                          for k, v in self.skip.items()):
            raise ValueError(f"skip: expected {{method: reason}} with a reason for each, got {self.skip!r}")
        object.__setattr__(self, "skip", dict(self.skip))

    def name(self, problem: str | None = None, scenario: str | None = None) -> str:
        """``problem:scenario`` (``@HL<horizon>`` where the entry sets one): the problem's name
        in the rows and profiles. problem/scenario: the resolved names (a file's PROBLEM name,
        the default scenario's name)."""
        text = f"{problem or self.problem}:{scenario or self.scenario or 'default'}"
        return text + (f"@HL{self.horizon}" if self.horizon is not None else "")


def entry_key(name: str) -> str:
    """A problem name as a file name (``runs/<key>.json``)."""
    return re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("_") or "problem"


@dataclass(frozen=True)
class ProblemCollection:
    """A named collection of problems: ``ProblemCollection("standard", "…", [CollectionEntry(...), …])``."""

    name: str
    description: str
    entries: tuple[CollectionEntry, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not re.fullmatch(r"[a-z0-9][a-z0-9_-]*", self.name or ""):
            raise ValueError(f"name: a collection name is lower-case letters, digits, - and _, got {self.name!r}")
        if self.name == NO_COLLECTION:
            raise ValueError(f"name: {NO_COLLECTION!r} is reserved (it means: only the --problems files)")
        entries = tuple(self.entries)
        bad = [e for e in entries if not isinstance(e, CollectionEntry)]
        if bad:
            raise ValueError(f"entries: expected CollectionEntry objects, got {type(bad[0]).__name__}")
        names = [e.name() for e in entries]
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise ValueError(f"entries: {', '.join(twice)} listed twice in collection {self.name!r}")
        object.__setattr__(self, "entries", entries)


def _admit(collection: Any) -> None:
    if not isinstance(collection, ProblemCollection):
        raise TypeError(f"COLLECTIONS must hold ProblemCollection objects, got {type(collection).__name__}")


#: The collections the built-in problems declare (``COLLECTIONS = [...]`` in a module of problems/).
COLLECTIONS: Registry[ProblemCollection] = Registry("problem collection", home="workbench_problems",
                                                    declared="COLLECTIONS", admit=_admit)


@dataclass(frozen=True)
class Size:
    """How much of a collection a benchmark runs, and how often.

    steps: the most replayed instances per horizon problem (None: each entry's full count);
    repeats: solves of a static problem from its start point; rounds: timed passes of every
    method over the instances (interleaved, the order rotated each round); warmup: untimed
    solves of the first instance per method before any timing; jit: JIT compilation for every
    method that offers it (where a C compiler exists); limit_s: the time limit of one solve (a
    longer solve fails and the method is out of that problem, as in public solver benchmarks);
    resamples: bootstrap resamples of a speed ratio's interval.
    """

    name: str
    steps: int | None
    repeats: int
    rounds: int
    warmup: int
    jit: bool
    limit_s: float
    resamples: int = 2000


SIZES = {
    "tiny": Size("tiny", steps=3, repeats=1, rounds=1, warmup=1, jit=False, limit_s=2.0, resamples=500),
    "quick": Size("quick", steps=10, repeats=2, rounds=3, warmup=1, jit=True, limit_s=0.5),
    "full": Size("full", steps=None, repeats=5, rounds=5, warmup=2, jit=True, limit_s=10.0),
}


def check_size(size: str) -> Size:
    if size not in SIZES:
        raise ValueError(f"size: expected one of {', '.join(SIZES)}, got {size!r}")
    return SIZES[size]
