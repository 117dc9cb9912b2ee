"""One folder, one run: where results are written, and the rules that keep two runs apart.

* A results folder is new, empty, or replaced whole: :func:`check_output_folder` refuses an
  existing folder that holds files (naming it and a few of its files) unless ``overwrite``;
  :func:`write_folder` writes everything into a hidden temporary folder beside it and moves it
  into place with one rename — onto a folder that is absent or empty, or, with ``overwrite``,
  by exchanging the two folders atomically (``renameat2(RENAME_EXCHANGE)`` on Linux; elsewhere
  the old folder is first renamed aside) — so no folder ever holds files of two runs.
* A run that *resumes* in its folder (a study, a sweep, an experiment that runs a study) owns
  it: :func:`claim_folder` writes the owner (``kind``, ``name``) to :data:`OWNER_FILE` when the run
  starts, and a folder with the same owner is resumed, not refused.
* Two runs on one folder: :func:`claim_folder` holds a lock file beside the folder
  (``.NAME.lock``, created exclusively, holding the pid) for the whole run; a second run on the
  same folder is refused at its start with the pid of the first (a lock left by a killed run is
  recognised — its pid is gone — and taken over). The final rename refuses a folder that another
  process filled meanwhile, so even without the lock one run wins whole.
"""
from __future__ import annotations

import contextlib
import ctypes
import errno
import json
import os
import shutil
import socket
import tempfile
from pathlib import Path
from typing import Any, Callable, Iterator

from workbench.core.boundary import interrupt
from workbench.core.io import atomic_write_json

__all__ = ["check_output_folder", "claim_folder", "write_folder", "folder_owner", "adopt_folder", "replace_contents", "OWNER_FILE",
           "exchange"]

#: the file naming the run that owns a resumable folder: {"kind", "name"}
OWNER_FILE = ".workbench-owner.json"


def _entries(path: Path) -> list[str]:
    try:
        return sorted(p.name for p in path.iterdir())
    except OSError:
        return []


def folder_owner(folder: str | os.PathLike) -> tuple[str, str] | None:
    """(kind, name) of the resumable run that owns ``folder``, or None (no owner file, or unreadable)."""
    path = Path(folder) / OWNER_FILE
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if isinstance(data, dict) and isinstance(data.get("kind"), str) and isinstance(data.get("name"), str):
        return data["kind"], data["name"]
    return None


def adopt_folder(folder: str | os.PathLike, kind: str, name: str, name_key: str = "name") -> None:
    """Make a folder written before folders had owners this run's own: where it has no owner file
    and its config.json says ``kind`` and ``name`` (under ``name_key``), write the owner file."""
    folder = Path(folder)
    if folder_owner(folder) is None and (folder / "config.json").is_file():
        try:
            cfg = json.loads((folder / "config.json").read_text())
        except (OSError, ValueError):
            return
        if isinstance(cfg, dict) and cfg.get("kind") == kind and cfg.get(name_key) == name:
            atomic_write_json(folder / OWNER_FILE, {"kind": kind, "name": name})


def _lock_path(folder: Path) -> Path:
    folder = folder.absolute()
    return folder.parent / f".{folder.name}.lock"


def _lock_holder(lock: Path) -> str | None:
    """Who holds ``lock`` ("pid N on HOST"), or None when it is free or stale (its process is gone)."""
    try:
        data = json.loads(lock.read_text())
        pid, host = int(data["pid"]), str(data["host"])
    except (OSError, ValueError, KeyError, TypeError):
        return None if not lock.exists() else "another run"  # being written this instant, or foreign: busy
    if host != socket.gethostname():
        return f"pid {pid} on {host}"
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return None
    except PermissionError:
        pass
    return None if pid == os.getpid() else f"pid {pid}"


def check_output_folder(folder: str | os.PathLike, what: str = "out", *, overwrite: bool = False,
                        owner: tuple[str, str] | None = None) -> Path:
    """``folder`` as a Path usable for results, or ValueError before any computation: not an
    existing file, its nearest existing parent a writable folder, not being written by another
    run, and — unless ``overwrite`` — either absent, empty or owned by ``owner`` (the
    (kind, name) of a run that resumes there). what: the argument's name in the message
    (``out``, ``--out``)."""
    if isinstance(folder, bool) or not isinstance(folder, (str, os.PathLike)):
        raise ValueError(f"{what}: expected a folder path, got {folder!r}")
    if not isinstance(overwrite, bool):
        raise ValueError(f"overwrite: expected True or False, got {overwrite!r}")
    if not os.fspath(folder).strip():
        raise ValueError(f"{what}: empty path")
    path = Path(folder)
    if path.exists() and not path.is_dir():
        raise ValueError(f"{what}: {str(path)!r} is a file, not a folder")
    parent = path if path.exists() else next((p for p in path.absolute().parents if p.exists()), None)
    if parent is None or not parent.is_dir():
        raise ValueError(f"{what}: {str(path)!r}: no existing parent folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ValueError(f"{what}: {str(parent)!r} is not writable")
    if path.exists() and not os.access(path, os.W_OK | os.X_OK):
        raise ValueError(f"{what}: {str(path)!r} is not writable")
    holder = _lock_holder(_lock_path(path))
    if holder is not None:
        raise ValueError(f"{what}: {str(path)!r} is being written by another run ({holder}); wait for it, or give "
                         "another folder")
    entries = _entries(path) if path.is_dir() else []
    if entries and not overwrite and not (owner is not None and folder_owner(path) == tuple(owner)):
        shown = ", ".join(entries[:4]) + (", …" if len(entries) > 4 else "")
        found = folder_owner(path)
        whose = f"a {found[0]} {found[1]!r}" if found else "files of another run"
        raise ValueError(f"{what}: {str(path)!r} already holds {whose} ({shown}); give a new folder, or replace it "
                         "whole with --overwrite (overwrite=True)")
    return path


@contextlib.contextmanager
def claim_folder(folder: str | os.PathLike, what: str = "out", *, overwrite: bool = False,
                 owner: tuple[str, str] | None = None) -> Iterator[Path]:
    """Hold ``folder`` for one run (see the module docstring): checked as by
    :func:`check_output_folder`, locked until the block ends; with ``owner`` (a resumable run)
    the folder is made now and its owner file written — after moving a folder of another run
    away whole when ``overwrite``."""
    path = check_output_folder(folder, what, overwrite=overwrite, owner=owner)
    lock = _lock_path(path)
    lock.parent.mkdir(parents=True, exist_ok=True)
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            break
        except FileExistsError:
            holder = _lock_holder(lock)
            if holder is not None:
                raise ValueError(f"{what}: {str(path)!r} is being written by another run ({holder}); wait for it, "
                                 "or give another folder") from None
            with contextlib.suppress(FileNotFoundError):
                lock.unlink()  # stale: its run is gone
    else:  # pragma: no cover - a third run took the stale lock between our two attempts
        raise ValueError(f"{what}: {str(path)!r} is being written by another run; give another folder")
    made = not path.exists()
    try:
        with os.fdopen(fd, "w") as fh:
            json.dump({"pid": os.getpid(), "host": socket.gethostname()}, fh)
        if owner is not None:
            if _entries(path) and folder_owner(path) != tuple(owner):  # overwrite: the old run goes, whole
                _remove_whole(path)
            path.mkdir(parents=True, exist_ok=True)
            if folder_owner(path) != tuple(owner):
                atomic_write_json(path / OWNER_FILE, {"kind": owner[0], "name": owner[1]})
        yield path
    except BaseException:
        if made and path.is_dir() and _only_bookkeeping(path):  # a run that stored nothing leaves no folder
            shutil.rmtree(path, ignore_errors=True)
        raise
    finally:
        with contextlib.suppress(OSError):
            lock.unlink()


def _only_bookkeeping(path: Path) -> bool:
    """Whether ``path`` holds nothing but its owner file and an empty runs/ (a run that stored nothing)."""
    for entry in path.iterdir():
        if entry.name == OWNER_FILE:
            continue
        if entry.name == "runs" and entry.is_dir() and not any(entry.iterdir()):
            continue
        return False
    return True


def _remove_whole(path: Path) -> None:
    """Rename ``path`` aside (one atomic step: it is gone whole), then delete it."""
    aside = Path(tempfile.mkdtemp(prefix=f".{path.name}.old-", dir=path.absolute().parent))
    os.rename(path, aside / path.name)
    shutil.rmtree(aside, ignore_errors=True)


def replace_contents(folder: str | os.PathLike) -> Path:
    """``folder`` made empty (an existing one is moved aside whole, then deleted) — for a run that
    writes in place, under :func:`claim_folder` with ``overwrite``."""
    path = Path(folder)
    if path.is_dir() and _entries(path):
        _remove_whole(path)
    path.mkdir(parents=True, exist_ok=True)
    return path


_RENAME_EXCHANGE = 2


def exchange(a: str | os.PathLike, b: str | os.PathLike) -> bool:
    """Swap two existing paths atomically (Linux ``renameat2(RENAME_EXCHANGE)``); False where
    the system cannot (then nothing was changed)."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd = -100
    rc = renameat2(at_fdcwd, os.fsencode(os.path.abspath(a)), at_fdcwd, os.fsencode(os.path.abspath(b)),
                   _RENAME_EXCHANGE)
    if rc != 0:
        err = ctypes.get_errno()
        if err in (errno.ENOSYS, errno.EINVAL, errno.EOPNOTSUPP):
            return False
        raise OSError(err, os.strerror(err), str(b))
    return True


def write_folder(folder: str | os.PathLike, write: Callable[[Path], Any], *, overwrite: bool = False,
                 keep: tuple[str, ...] = (), owner: tuple[str, str] | None = None) -> Path:
    """Run ``write(tmp)`` into a hidden temporary folder beside ``folder`` and move it into place
    whole (see the module docstring). keep: entries of the existing ``folder`` carried into the
    new one (a resumable run's ``runs/`` and owner file); owner: the run that owns ``folder``
    (which it then replaces as with ``overwrite``). A Ctrl-C before the move leaves ``folder``
    as it was. Returns ``folder``."""
    folder = check_output_folder(folder, overwrite=overwrite, owner=owner)
    parent = folder.absolute().parent
    parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{folder.name}.partial-", dir=parent))
    try:
        write(tmp)
        interrupt.check(interrupt.since())  # a run that saw Ctrl-C is not saved
        replace = overwrite or (owner is not None and folder_owner(folder) == tuple(owner))
        if folder.is_dir() and _entries(folder) and replace:
            for name in keep:
                if (folder / name).exists() and not (tmp / name).exists():
                    os.rename(folder / name, tmp / name)
            if not exchange(tmp, folder):
                aside = Path(tempfile.mkdtemp(prefix=f".{folder.name}.old-", dir=parent))
                os.rename(folder, aside / folder.name)
                os.rename(tmp, folder)
                tmp = aside
            return folder
        try:
            os.rename(tmp, folder)  # onto an absent or empty folder; refused when it holds files
        except OSError as exc:
            if exc.errno not in (errno.ENOTEMPTY, errno.EEXIST, errno.ENOTDIR):
                raise
            raise ValueError(f"out: {str(folder)!r} was filled by another run meanwhile; this run's results were not "
                             "saved (give each run its own folder)") from None
        return folder
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
