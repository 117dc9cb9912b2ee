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
import time
import warnings
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Sequence

import casadi as ca

from workbench.core.io import atomic_write_text

__all__ = ["CompileInfo", "COMPILE_LOG", "DEFAULT_FLAGS", "FAST_FLAGS", "JIT_FLAGS", "cache_dir", "find_compiler",
           "generate_source", "compile_function", "compile_cached", "compiled_if", "compiled_nlpsol"]

#: Flags for Functions the workbench compiles by default: fast to build, well optimised.
DEFAULT_FLAGS: tuple[str, ...] = ("-O2",)
#: Flags for the hot whole-solve Functions (the issue measured -O3 -march=native fastest).
FAST_FLAGS: tuple[str, ...] = ("-O3", "-march=native")
#: Flags of the solvers' ``jit`` option (J, ∇J, ∇²J, Jacobians; IPOPT's and sqpmethod's NLP Functions).
JIT_FLAGS: tuple[str, ...] = ("-O1",)


@dataclass
class CompileInfo:
    """How one Function was made executable.

    mode: "compiled" (built now), "cached" (loaded from disk), "memory" (already loaded in this
    process) or "vm" (no compiler: CasADi virtual machine); key: the cache key; path: the
    shared library; codegen_time / compile_time / load_time [s], never counted in a solve.
    """

    name: str
    mode: str
    key: str = ""
    path: str = ""
    flags: tuple[str, ...] = ()
    codegen_time: float = 0.0
    compile_time: float = 0.0
    load_time: float = 0.0

    @property
    def total_time(self) -> float:
        return self.codegen_time + self.compile_time + self.load_time


#: Every compile_function call of this process, in order (benchmarks report it apart).
COMPILE_LOG: list[CompileInfo] = []
_LOADED: dict[str, ca.Function] = {}


def cache_dir() -> Path:
    """``$WORKBENCH_CACHE`` or ``~/.cache/ocp-workbench`` (created on first use)."""
    root = os.environ.get("WORKBENCH_CACHE") or os.path.join(os.path.expanduser("~"), ".cache", "ocp-workbench")
    return Path(root)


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


def _library(name: str, source: str, cc: str, flags: tuple[str, ...], cache) -> tuple[Path, str, str, float]:
    """The shared library of C ``source`` in the cache: (path, key, mode, compile time); compiles
    it (atomically) unless a library with the same key is there. The key hashes the source, the
    compiler and its version, the flags, the CasADi version and the machine."""
    machine = platform.machine() + (f"|{platform.node()}" if any("native" in f for f in flags) else "")
    ident = "\n".join([source, cc, _compiler_version(cc), " ".join(flags), ca.__version__, machine])
    key = f"{name}-{hashlib.sha256(ident.encode()).hexdigest()[:24]}"
    folder = Path(cache) if cache is not None else cache_dir()
    lib = folder / f"{key}.so"
    if str(lib) in _LOADED:
        return lib, key, "memory", 0.0
    if lib.exists():
        return lib, key, "cached", 0.0
    folder.mkdir(parents=True, exist_ok=True)
    c_file = folder / f"{key}.c"
    atomic_write_text(c_file, source)
    fd, tmp = tempfile.mkstemp(prefix=f".{key}.", suffix=".so.tmp", dir=folder)
    os.close(fd)
    cmd = [*shlex.split(cc), *flags, "-fPIC", "-shared", str(c_file), "-o", tmp, "-lm"]
    if len(source) > 1_000_000:  # say why nothing happens for a while (once: then it is cached)
        print(f"compiling {name} ({len(source) / 1e6:.1f} MB of C, {' '.join(flags)}); cached afterwards in "
              f"{folder}", file=sys.stderr, flush=True)
    t1 = time.perf_counter()
    try:
        out = subprocess.run(cmd, capture_output=True, text=True)
        if out.returncode != 0:
            raise RuntimeError(f"compiling CasADi Function {name!r} failed ({' '.join(cmd)}):\n{out.stderr[-4000:]}")
        os.replace(tmp, lib)  # atomic: readers see no library or a complete one
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return lib, key, "compiled", time.perf_counter() - t1


def compile_function(fn: ca.Function, flags: Sequence[str] = DEFAULT_FLAGS,
                     cache: str | os.PathLike | None = None) -> tuple[ca.Function, CompileInfo]:
    """Compile ``fn`` (cached on disk) and return ``(compiled Function, CompileInfo)``.

    flags: compiler flags, e.g. ``("-O3", "-march=native")``; cache: the cache folder (default
    :func:`cache_dir`). Without a C compiler ``fn`` itself is returned with mode "vm" and a warning.
    """
    if not isinstance(fn, ca.Function):
        raise ValueError(f"fn: expected a casadi.Function, got {type(fn).__name__}")
    flags = _check_flags(flags)
    name = fn.name()
    cc = find_compiler()
    if cc is None:
        warnings.warn(f"no C compiler found (set $CC or install gcc/clang): CasADi Function {name!r} "
                      "runs in the virtual machine, uncompiled", RuntimeWarning, stacklevel=2)
        info = CompileInfo(name, "vm", flags=flags)
        COMPILE_LOG.append(info)
        return fn, info
    t0 = time.perf_counter()
    source = generate_source(fn)
    codegen_time = time.perf_counter() - t0
    lib, key, mode, compile_time = _library(name, source, cc, flags, cache)
    if mode == "memory":
        info = CompileInfo(name, "memory", key, str(lib), flags, codegen_time)
        COMPILE_LOG.append(info)
        return _LOADED[str(lib)], info
    t2 = time.perf_counter()
    compiled = ca.external(name, str(lib))
    load_time = time.perf_counter() - t2
    _LOADED[str(lib)] = compiled
    info = CompileInfo(name, mode, key, str(lib), flags, codegen_time, compile_time, load_time)
    COMPILE_LOG.append(info)
    return compiled, info


def compiled_nlpsol(name: str, plugin: str, problem: dict, options: dict, jit: bool = True,
                    flags: Sequence[str] = JIT_FLAGS, cache: str | os.PathLike | None = None) -> ca.Function:
    """``casadi.nlpsol(name, plugin, problem, options)`` whose NLP Functions (objective,
    gradient, constraint Jacobian, Lagrangian Hessian — whatever the plugin uses) are
    code-generated (``generate_dependencies``), compiled and cached on disk like
    :func:`compile_function`, and loaded by ``nlpsol(name, plugin, library)``; without ``jit``
    or without a compiler (warning) the plain nlpsol in the virtual machine."""
    solver = ca.nlpsol(name, plugin, problem, options)
    if not jit:
        return solver
    flags = _check_flags(flags)
    cc = find_compiler()
    if cc is None:
        warnings.warn(f"no C compiler found: the NLP Functions of {name!r} run in the virtual machine",
                      RuntimeWarning, stacklevel=2)
        COMPILE_LOG.append(CompileInfo(name, "vm", flags=flags))
        return solver
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        here = os.getcwd()
        os.chdir(tmp)  # generate_dependencies writes into the working directory
        try:
            solver.generate_dependencies(f"{name}_deps.c")
            source = Path(tmp, f"{name}_deps.c").read_text()
        finally:
            os.chdir(here)
    codegen_time = time.perf_counter() - t0
    lib, key, mode, compile_time = _library(f"{name}_deps", source, cc, flags, cache)
    t2 = time.perf_counter()
    loaded = ca.nlpsol(name, plugin, str(lib), options)
    info = CompileInfo(name, mode, key, str(lib), flags, codegen_time, compile_time, time.perf_counter() - t2)
    _LOADED.setdefault(str(lib), loaded)
    COMPILE_LOG.append(info)
    return loaded


def compiled_if(fn: ca.Function, jit: bool, flags: Sequence[str] = JIT_FLAGS) -> ca.Function:
    """``fn`` compiled and disk-cached where ``jit`` (a solver's ``jit`` option), else ``fn``."""
    return compile_function(fn, flags)[0] if jit else fn


def compile_cached(fn: ca.Function, flags: Sequence[str] = DEFAULT_FLAGS) -> ca.Function:
    """``fn`` compiled to C and loaded from the on-disk cache (VM fallback with a warning).

    A drop-in for a solver's ``jit`` option: ``f = compile_cached(ca.Function(...))``.
    """
    return compile_function(fn, flags)[0]
