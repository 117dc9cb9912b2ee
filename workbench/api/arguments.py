"""The argument checks the API's functions share: a ValueError naming the argument, before
anything runs."""
from __future__ import annotations

import contextlib
import os
from pathlib import Path
from typing import Any, Mapping, Sequence

from workbench.experiments.folders import check_output_folder
from workbench.experiments.options import Options

__all__ = ["method_names", "typed_options", "path_argument", "flag", "results_folder", "no_folder",
           "problem_file_paths"]


def method_names(methods: "Sequence[str] | str | None") -> list[str] | None:
    if methods is None:
        return None
    if isinstance(methods, str):
        methods = [m.strip() for m in methods.split(",")]
    names = list(methods)
    if not names or any(not isinstance(m, str) or not m.strip() for m in names):
        raise ValueError(f"methods: expected method names such as 'constrained/ipopt', got {methods!r}")
    return [m.strip() for m in names]


def typed_options(cls: type[Options], options: Any, values: Mapping[str, Any], what: str) -> Options | None:
    """A typed options instance given as ``options=`` (checked: its class, no keywords beside it), or None."""
    if options is None:
        return None
    if values:
        raise ValueError(f"options: give the options of {what} either as one {cls.__name__} or as keywords, "
                         f"not both (got options= and {', '.join(sorted(values))})")
    if not isinstance(options, cls):
        raise ValueError(f"options: expected a {cls.__name__} (the options of {what}), got {type(options).__name__}")
    return options


def check_json_file(path: Path, what: str) -> Path:
    """``path`` as a file a JSON result can be written to (before a run that will write it): not a
    folder, its folder existing and writable; ValueError naming ``what`` (the argument) otherwise.
    path: a Path; what: the argument's name in the message (``path``, ``--json``)."""
    if str(path) == "" or path.is_dir():
        raise ValueError(f"{what}: {str(path)!r} is a folder; give a file name such as out.json")
    parent = path.absolute().parent
    if not parent.is_dir():
        raise ValueError(f"{what}: the folder {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK):
        raise ValueError(f"{what}: the folder {str(parent)!r} is not writable")
    return path


def path_argument(value: Any, what: str) -> Path:
    if not isinstance(value, (str, os.PathLike)) or not os.fspath(value).strip():
        raise ValueError(f"{what}: expected a path, got {value!r}")
    return Path(value)


def flag(value: Any, what: str) -> bool:
    if not isinstance(value, bool):
        raise ValueError(f"{what}: expected True or False, got {value!r}")
    return value


def results_folder(out: Any, overwrite: Any, owner: tuple[str, str] | None = None) -> Path | None:
    """``out`` checked and made absolute (a problem file that changes the working directory moves
    nothing), or None."""
    flag(overwrite, "overwrite")
    if out is None:
        return None
    return check_output_folder(out, overwrite=overwrite, owner=owner).absolute()


def no_folder():
    """No folder to hold: the context of a run without ``out``."""
    return contextlib.nullcontext()


def problem_file_paths(files: Any) -> tuple[str, ...]:
    if isinstance(files, (str, os.PathLike)):
        files = [files]
    if not isinstance(files, (list, tuple)):
        raise ValueError(f"problem_files: expected a list of paths to problem files, got {files!r}")
    return tuple(str(path_argument(f, "problem_files")) for f in files)
