"""What a figure set draws from: the data a result saves, in memory or read back from its folder.

:class:`ResultData` holds a result's ``summary``, ``config``, ``logs`` (label → RunLog; the
label is the file stem without ``log_``: ``log_adaptive.nc`` → ``adaptive``, ``log.nc`` →
``log``) and ``artifacts`` (file name → content). :meth:`ResultData.artifact` reads an
artifact the same way from either source — JSON as dicts and lists, CSV as a DataFrame, a NumPy
archive as a dict of arrays, text as a string — so a figure set never knows whether the run is
still in memory. :func:`read_result_data` reads a saved folder lazily (a log or an artifact is
read when first asked for).
"""
from __future__ import annotations

import io
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator

__all__ = ["ResultData", "read_result_data", "log_label"]


def log_label(name: str) -> str:
    """The label of a log saved as ``NAME.nc``: NAME without its ``log_`` prefix."""
    return name.removeprefix("log_")


class _Lazy(Mapping):
    """A mapping whose values are read on first access."""

    def __init__(self, keys: list[str], load: Callable[[str], Any]) -> None:
        self._keys, self._load, self._cache = list(keys), load, {}

    def __getitem__(self, key: str) -> Any:
        if key not in self._keys:
            raise KeyError(key)
        if key not in self._cache:
            self._cache[key] = self._load(key)
        return self._cache[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._keys)

    def __len__(self) -> int:
        return len(self._keys)


def _decode(name: str, content: Any) -> Any:
    """An artifact's content as a figure set reads it (see the module docstring)."""
    import numpy as np
    import pandas as pd

    suffix = Path(name).suffix
    if isinstance(content, (bytes, bytearray)):
        if suffix == ".npz":
            with np.load(io.BytesIO(bytes(content))) as z:
                return {k: z[k] for k in z.files}
        if suffix == ".csv":
            return pd.read_csv(io.BytesIO(bytes(content)))
        if suffix == ".json":
            return json.loads(bytes(content))
        return bytes(content)
    if isinstance(content, str) and suffix == ".csv":
        return pd.read_csv(io.StringIO(content))
    if isinstance(content, str) and suffix == ".json":
        return json.loads(content)
    return content


@dataclass
class ResultData:
    """summary, config, logs and artifacts of one result; folder: where it is saved (None: in memory)."""

    summary: Mapping[str, Any] = field(default_factory=dict)
    config: Mapping[str, Any] = field(default_factory=dict)
    logs: Mapping[str, Any] = field(default_factory=dict)
    artifacts: Mapping[str, Any] = field(default_factory=dict)
    folder: Path | None = None

    def artifact(self, name: str, default: Any = None) -> Any:
        """The artifact ``name`` decoded (``default`` if the result has none)."""
        if name not in self.artifacts:
            return default
        return _decode(name, self.artifacts[name])

    def runs(self) -> list[dict]:
        """The run records of a grid: the artifact ``runs.json``, else a folder's ``runs/KEY.json``
        for the keys of the summary's ``case_keys`` (every file of runs/ where it names none)."""
        if "runs.json" in self.artifacts or self.folder is None or not (self.folder / "runs").is_dir():
            return list(self.artifact("runs.json", []))
        runs = self.folder / "runs"
        keys = self.summary.get("case_keys")
        paths = ([runs / f"{k}.json" for k in keys] if keys is not None else
                 [p for p in sorted(runs.glob("*.json")) if not p.name.startswith(".")])
        return [json.loads(p.read_text()) for p in paths if p.is_file()]


def read_result_data(folder: str | Path) -> ResultData:
    """The data of a saved folder: summary.json (a study's study.json), config.json, every
    ``NAME.nc`` log and every other file as an artifact — each read when first used."""
    from workbench.loop.log import load_log

    folder = Path(folder)

    def read(name: str) -> Any:
        path = folder / name
        return path.read_bytes()

    def read_json(name: str) -> dict:
        path = folder / name
        return json.loads(path.read_text()) if path.is_file() else {}

    files = sorted(p.name for p in folder.iterdir() if p.is_file() and not p.name.startswith(".")
                   and p.suffix not in (".png", ".nc") and not p.name.endswith(".config.json")
                   and p.name not in ("report.md", "report.html"))
    logs = sorted(p.stem for p in folder.glob("*.nc") if not p.name.startswith("."))
    summary = read_json("summary.json") or read_json("study.json")
    return ResultData(summary, read_json("config.json"),
                      _Lazy([log_label(n) for n in logs], lambda label: load_log(
                          folder, next(n for n in logs if log_label(n) == label))),
                      _Lazy(files, read), folder)
