"""Code-generate CasADi Functions to C, compile them with the system compiler, cache on disk.

``compile_cached(fn)`` returns a :class:`casadi.Function` with the same signature as ``fn``,
evaluated by compiled C code loaded through ``casadi.external``. The shared library is cached
in ``$WORKBENCH_CACHE`` (default ``~/.cache/ocp-workbench``) under a key that hashes

* the generated C source (so any change of the expression, its sparsity or its name changes
  the key — the C code *is* the expression),
* the compiler command and its version, the flags, the CasADi version and the machine,

so a second run with the same expression loads the library without recompiling. A library is
compiled to a temporary file in the cache folder and renamed into place (``os.replace``), so two
processes compiling the same key at once both end with a complete file and never load a half
written one.

Where no C compiler is found (``$CC``, then gcc / cc / clang on PATH) the Function is returned
unchanged — it runs in CasADi's virtual machine — with a warning, so nothing fails silently and
nothing pretends to be compiled. A compiler that exists but fails raises ``RuntimeError`` with
its output: that is a bug to fix, not something to hide.

Compile time is recorded apart (:data:`COMPILE_LOG`, :class:`CompileInfo`) and is never part
of a solve.

A *compile budget* (:func:`compile_budget`, per thread; :mod:`workbench.core.compile_budget`)
lets a caller compile only where it pays: a Function whose library is not cached is compiled only
if its estimated compile time fits in what is left of the budget; otherwise it stays in the
virtual machine (mode "vm", ``reason`` says why). A cached library is always loaded. :func:`cache_location` moves the cache for a block of code.
"""
from __future__ import annotations

import hashlib
import os
import platform
import shlex
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import warnings
from contextlib import contextmanager
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Callable, Sequence

import casadi as ca

from workbench.core.compile_budget import (C_PER_SERIALIZED, SYMBOLIC_LOCK, compile_budget, estimate_seconds,
                                           note_compile, over_budget, record_rate)
from workbench.core.io import atomic_write_text

__all__ = ["CompileInfo", "COMPILE_LOG", "CODE_FLAGS", "DEFAULT_FLAGS", "FAST_FLAGS", "JIT_FLAGS", "cache_dir", "find_compiler",
           "generate_source", "compile_function", "compile_cached", "compiled_if", "compiled_nlpsol", "cache_location",
           "compile_budget", "estimate_compile_time", "persistent_function", "SYMBOLIC_LOCK"]

#: held while the working directory is changed (CasADi's generate_dependencies writes there)
_CWD_LOCK = threading.Lock()

#: Flags for Functions the workbench compiles by default: fast to build, well optimised.
DEFAULT_FLAGS: tuple[str, ...] = ("-O2",)
#: Flags for the hot whole-solve Functions (-O3 -march=native measured fastest on them).
FAST_FLAGS: tuple[str, ...] = ("-O3", "-march=native")
#: Flags of the solvers' ``jit`` option (J, ∇J, ∇²J, Jacobians; IPOPT's and sqpmethod's NLP Functions).
JIT_FLAGS: tuple[str, ...] = ("-O1",)
#: Added to every compilation of generated C, whatever the flags: position-independent code for a
#: shared library, without what -fPIC costs CasADi's C by default. Its helpers (casadi_sq,
#: casadi_copy, …) are global functions, which in -fPIC code may be interposed by another
#: library, so gcc neither inlines them nor calls them directly: every x² was a call through the
#: PLT (306 sites, 1208 for casadi_copy in riccati-newton's Furuta solve). -fno-semantic-interposition
#: lets it inline them, -fno-math-errno turns sqrt() into the instruction (the generated C never
#: reads errno): 1.3× on that solve, results equal to rounding.
CODE_FLAGS: tuple[str, ...] = ("-fPIC", "-fno-semantic-interposition", "-fno-math-errno")


@dataclass
class CompileInfo:
    """How one Function was made executable.

    mode: "compiled" (built now), "cached" (loaded from disk), "memory" (already loaded in this
    process) or "vm" (CasADi virtual machine: no compiler, or not worth its compile time under a
    :func:`compile_budget` — ``reason`` says which); key: the cache key; path: the shared library;
    codegen_time / compile_time / load_time [s], never counted in a solve; source_bytes: the size
    of its C source.
    """

    name: str
    mode: str
    key: str = ""
    path: str = ""
    flags: tuple[str, ...] = ()
    codegen_time: float = 0.0
    compile_time: float = 0.0
    load_time: float = 0.0
    reason: str = ""
    source_bytes: int = 0

    @property
    def total_time(self) -> float:
        return self.codegen_time + self.compile_time + self.load_time


#: Every compile_function call of this process, in order (benchmarks report it apart).
COMPILE_LOG: list[CompileInfo] = []
_LOADED: dict[str, ca.Function] = {}


_CACHE_OVERRIDE: list[Path] = []  # innermost cache_location() last (process-wide: builds run in threads)


def cache_dir() -> Path:
    """The compile cache: the innermost :func:`cache_location`, else ``$WORKBENCH_CACHE``, else
    ``~/.cache/ocp-workbench`` (created on first use)."""
    if _CACHE_OVERRIDE:
        return _CACHE_OVERRIDE[-1]
    root = os.environ.get("WORKBENCH_CACHE") or os.path.join(os.path.expanduser("~"), ".cache", "ocp-workbench")
    return Path(root)


@contextmanager
def cache_location(path: "str | os.PathLike | None"):
    """Use ``path`` as the compile cache inside the block (None: leave it where it is)."""
    if path is None:
        yield cache_dir()
        return
    folder = Path(path).expanduser()
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"cache_dir: {str(folder)!r} exists and is not a folder")
    _CACHE_OVERRIDE.append(folder)
    try:
        yield folder
    finally:
        _CACHE_OVERRIDE.remove(folder)


def _log(info: "CompileInfo") -> None:
    COMPILE_LOG.append(info)
    note_compile(info)


def estimate_compile_time(source_bytes: int, flags: Sequence[str], cache: "str | os.PathLike | None" = None) -> float:
    """Seconds the compiler is expected to take for ``source_bytes`` of C with ``flags`` on this
    machine (:func:`workbench.core.compile_budget.estimate_seconds`; cache: the folder keeping its
    measured throughput, default :func:`cache_dir`)."""
    return estimate_seconds(source_bytes, flags, Path(cache) if cache is not None else cache_dir())


def find_compiler() -> str | None:
    """The C compiler command: ``$CC`` if set and found, else gcc, cc or clang on PATH; None if none."""
    cc = os.environ.get("CC")
    if cc:
        exe = shlex.split(cc)[0] if cc.strip() else ""
        if exe and shutil.which(exe):
            return cc
    for name in ("gcc", "cc", "clang"):
        if shutil.which(name):
            return name
    return None


@lru_cache(maxsize=8)
def _compiler_version(cc: str) -> str:
    try:
        out = subprocess.run([*shlex.split(cc), "--version"], capture_output=True, text=True, timeout=30)
        return out.stdout.splitlines()[0] if out.stdout else ""
    except (OSError, subprocess.SubprocessError):
        return ""


def _check_flags(flags: Sequence[str]) -> tuple[str, ...]:
    if isinstance(flags, str):
        flags = shlex.split(flags)
    flags = tuple(str(f) for f in flags)
    for f in flags:
        if not f.startswith("-"):
            raise ValueError(f"flags: every compiler flag must start with '-', got {f!r}")
    return flags


def generate_source(fn: ca.Function) -> str:
    """The C source :func:`compile_function` compiles for ``fn`` (CasADi's code generator, double
    and long long int; the exported symbols carry ``fn``'s name)."""
    cg = ca.CodeGenerator(f"{fn.name()}_gen", {"with_header": False, "casadi_real": "double",
                                                "casadi_int": "long long int"})
    cg.add(fn)
    return cg.dump()


def _key(name: str, identity: str, cc: str, flags: tuple[str, ...]) -> str:
    """The cache key: a hash of the Function's identity (its serialization: the expression, its
    sparsity and its name), the compiler and its version, the flags, the CasADi version and the
    machine — so any change of the Function changes the key, and no code is generated to find it."""
    machine = platform.machine() + (f"|{platform.node()}" if any("native" in f for f in flags) else "")
    ident = "\n".join([identity, cc, _compiler_version(cc), " ".join((*flags, *CODE_FLAGS)), ca.__version__, machine])
    return f"{name}-{hashlib.sha256(ident.encode()).hexdigest()[:24]}"


def _library(name: str, identity: str, est_bytes: float, make_source: Callable[[], str], cc: str,
             flags: tuple[str, ...], cache) -> tuple[Path, str, str, float, float, int]:
    """The shared library of a Function in the cache: (path, key, mode, compile time, codegen time,
    source bytes). Loads it where the key is there ("memory": already in this process, "cached"); else —
    unless a :func:`compile_budget` its estimated compile time exceeds (mode "vm: <reason>", no code
    generated) — generates the C (``make_source``) and compiles it atomically ("compiled")."""
    key = _key(name, identity, cc, flags)
    folder = Path(cache) if cache is not None else cache_dir()
    lib = folder / f"{key}.so"
    if str(lib) in _LOADED:
        return lib, key, "memory", 0.0, 0.0, 0
    if lib.exists():
        return lib, key, "cached", 0.0, 0.0, 0
    reason = over_budget(est_bytes, flags, folder)
    if reason:
        return lib, key, f"vm: {reason}", 0.0, 0.0, 0
    t0 = time.perf_counter()
    source = make_source()
    codegen_time = time.perf_counter() - t0
    folder.mkdir(parents=True, exist_ok=True)
    c_file = folder / f"{key}.c"
    atomic_write_text(c_file, source)
    fd, tmp = tempfile.mkstemp(prefix=f".{key}.", suffix=".so.tmp", dir=folder)
    os.close(fd)
    cmd = [*shlex.split(cc), *flags, *CODE_FLAGS, "-shared", str(c_file), "-o", tmp, "-lm"]
    if len(source) > 1_000_000:  # say why nothing happens for a while (once: then it is cached)
        print(f"compiling {name} ({len(source) / 1e6:.1f} MB of C, {' '.join(flags)}, an estimated "
              f"{estimate_compile_time(len(source), flags, folder):.0f} s); cached afterwards in {folder}",
              file=sys.stderr, flush=True)
    t1 = time.perf_counter()
    try:
        with SYMBOLIC_LOCK.released():  # gcc touches no CasADi object: other builds may go on meanwhile
            out = subprocess.run(cmd, capture_output=True, text=True)
        if out.returncode != 0:
            raise RuntimeError(f"compiling CasADi Function {name!r} failed ({' '.join(cmd)}):\n{out.stderr[-4000:]}")
        os.replace(tmp, lib)  # atomic: readers see no library or a complete one
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    elapsed = time.perf_counter() - t1
    record_rate(folder, flags, len(source), elapsed)
    return lib, key, "compiled", elapsed, codegen_time, len(source)


def compile_function(fn: ca.Function, flags: Sequence[str] = DEFAULT_FLAGS,
                     cache: str | os.PathLike | None = None) -> tuple[ca.Function, CompileInfo]:
    """Compile ``fn`` (cached on disk) and return ``(compiled Function, CompileInfo)``.

    flags: compiler flags, e.g. ``("-O3", "-march=native")``; cache: the cache folder (default
    :func:`cache_dir`). Without a C compiler — or under a :func:`compile_budget` it does not fit —
    ``fn`` itself is returned with mode "vm" (a warning where there is no compiler).
    """
    if not isinstance(fn, ca.Function):
        raise ValueError(f"fn: expected a casadi.Function, got {type(fn).__name__}")
    flags = _check_flags(flags)
    name = fn.name()
    cc = find_compiler()
    if cc is None:
        warnings.warn(f"no C compiler found (set $CC or install gcc/clang): CasADi Function {name!r} "
                      "runs in the virtual machine, uncompiled", RuntimeWarning, stacklevel=2)
        info = CompileInfo(name, "vm", flags=flags, reason="no C compiler")
        _log(info)
        return fn, info
    t0 = time.perf_counter()
    identity = fn.serialize()
    key_time = time.perf_counter() - t0
    lib, key, mode, compile_time, codegen_time, size = _library(
        name, identity, C_PER_SERIALIZED * len(identity), lambda: generate_source(fn), cc, flags, cache)
    if mode.startswith("vm"):
        info = CompileInfo(name, "vm", key, "", flags, key_time, reason=mode[4:])
        _log(info)
        return fn, info
    if mode == "memory":
        info = CompileInfo(name, "memory", key, str(lib), flags, key_time)
        _log(info)
        return _LOADED[str(lib)], info
    t2 = time.perf_counter()
    compiled = ca.external(name, str(lib))
    load_time = time.perf_counter() - t2
    _LOADED[str(lib)] = compiled
    info = CompileInfo(name, mode, key, str(lib), flags, key_time + codegen_time, compile_time, load_time,
                       source_bytes=size)
    _log(info)
    return compiled, info


def compiled_nlpsol(name: str, plugin: str, problem: dict, options: dict, jit: bool = True,
                    flags: Sequence[str] = JIT_FLAGS, cache: str | os.PathLike | None = None) -> ca.Function:
    """``casadi.nlpsol(name, plugin, problem, options)`` whose NLP Functions (objective,
    gradient, constraint Jacobian, Lagrangian Hessian — whatever the plugin uses) are
    code-generated (``generate_dependencies``), compiled and cached on disk like
    :func:`compile_function` (keyed by the problem's expressions, the plugin and its options), and
    loaded by ``nlpsol(name, plugin, library)``; without ``jit``, without a compiler (warning) or
    under a :func:`compile_budget` it does not fit, the plain nlpsol in the virtual machine."""
    solver = ca.nlpsol(name, plugin, problem, options)
    if not jit:
        return solver
    flags = _check_flags(flags)
    cc = find_compiler()
    if cc is None:
        warnings.warn(f"no C compiler found: the NLP Functions of {name!r} run in the virtual machine",
                      RuntimeWarning, stacklevel=2)
        _log(CompileInfo(name, "vm", flags=flags, reason="no C compiler"))
        return solver
    t0 = time.perf_counter()
    expressions = ca.Function("nlp", [problem["x"], problem.get("p", ca.SX(0, 1))],
                              [problem.get("f", 0), problem.get("g", ca.SX(0, 1))])
    identity = "\n".join([expressions.serialize(), plugin, repr(sorted(options.items(), key=lambda kv: kv[0]))])
    key_time = time.perf_counter() - t0

    def deps_source() -> str:
        # generate_dependencies writes into the working directory (a path is not a valid name):
        # the directory is the process's, and builds run in parallel threads, so one at a time
        with _CWD_LOCK, tempfile.TemporaryDirectory() as tmp:
            here = os.getcwd()
            os.chdir(tmp)
            try:
                solver.generate_dependencies(f"{name}_deps.c")
                return Path(tmp, f"{name}_deps.c").read_text()
            finally:
                os.chdir(here)
    # the derivatives it generates (gradient, Jacobian, Hessian) are ≈ 4× the expressions' size
    lib, key, mode, compile_time, codegen_time, size = _library(
        f"{name}_deps", identity, 4 * C_PER_SERIALIZED * len(identity), deps_source, cc, flags, cache)
    if mode.startswith("vm"):
        _log(CompileInfo(name, "vm", key, "", flags, key_time, reason=mode[4:]))
        return solver
    t2 = time.perf_counter()
    loaded = ca.nlpsol(name, plugin, str(lib), options)
    info = CompileInfo(name, mode, key, str(lib), flags, key_time + codegen_time, compile_time,
                       time.perf_counter() - t2, source_bytes=size)
    _LOADED.setdefault(str(lib), loaded)
    _log(info)
    return loaded


def persistent_function(name: str, identity: str, build: Callable[[], ca.Function],
                        cache: str | os.PathLike | None = None, min_build_s: float = 1.0) -> tuple[ca.Function, str]:
    """(the Function, "loaded" | "built"): a symbolic Function whose construction is slow (the dense
    Newton whole solve of a 21-state chain takes 7–10 s to build, 1–2 s to load), kept in the cache
    folder as CasADi's serialization under a hash of ``identity`` — which must name everything the
    Function depends on (the NLP's expressions, the options, the code that builds it) — and the
    CasADi version. Only a build slower than ``min_build_s`` is kept (a quick one is not worth the
    disk). A file that cannot be read is rebuilt (and rewritten)."""
    folder = Path(cache) if cache is not None else cache_dir()
    digest = hashlib.sha256("\n".join([identity, ca.__version__]).encode()).hexdigest()[:24]
    path = folder / f"{name}-{digest}.casadi"
    if path.exists():
        try:
            return ca.Function.load(str(path)), "loaded"
        except RuntimeError:
            pass
    t0 = time.perf_counter()
    fn = build()
    if time.perf_counter() - t0 < min_build_s:
        return fn, "built"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
        os.close(fd)
        try:
            fn.save(tmp)
            os.replace(tmp, path)
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
    except OSError:  # a read-only cache still builds; it just does not keep it
        pass
    return fn, "built"


def compiled_if(fn: ca.Function, jit: bool, flags: Sequence[str] = JIT_FLAGS) -> ca.Function:
    """``fn`` compiled and disk-cached where ``jit`` (a solver's ``jit`` option), else ``fn``."""
    return compile_function(fn, flags)[0] if jit else fn


def compile_cached(fn: ca.Function, flags: Sequence[str] = DEFAULT_FLAGS) -> ca.Function:
    """``fn`` compiled to C and loaded from the on-disk cache (VM fallback with a warning).

    A drop-in for a solver's ``jit`` option: ``f = compile_cached(ca.Function(...))``.
    """
    return compile_function(fn, flags)[0]
