"""Buffered CasADi Function calls for hot loops.

A plain ``Function.__call__`` from Python with NumPy arguments costs ≈ 10–40 µs of argument
conversion, far more than evaluating a small gradient. ``Function.buffer()`` binds
pre-allocated NumPy arrays once; each evaluation is then ≈ 1 µs. Outputs are dense arrays
owned by the wrapper and overwritten by the next call — copy what must be kept.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

__all__ = ["BufferedFunction", "jit_options", "compiler_available", "in_jit_directory"]


def compiler_available() -> bool:
    """Whether CasADi's 'shell' JIT can find a C compiler (gcc/cc/clang) on PATH."""
    import shutil
    return any(shutil.which(c) for c in ("gcc", "cc", "clang"))


def jit_options(jit: bool) -> dict:
    """CasADi Function options for JIT compilation; {} (the virtual machine) when ``jit`` is
    False or no C compiler exists (then with a warning, so nothing fails silently)."""
    if not jit:
        return {}
    if not compiler_available():
        import warnings
        warnings.warn("no C compiler found: CasADi functions run in the virtual machine (jit ignored)")
        return {}
    # jit_cleanup off: the whole scratch folder is removed at exit instead (CasADi's own clean-up
    # would run after that, at interpreter shutdown, and warn about files already gone)
    return {"jit": True, "compiler": "shell", "jit_cleanup": False,
            "jit_options": {"flags": ["-O1"], "verbose": False, "directory": _jit_directory()}}


_JIT_DIR: str | None = None


class in_jit_directory:
    """Context manager: run a construction (nlpsol with jit) inside the JIT scratch folder,
    because nlpsol writes its generated C source to the working directory."""

    def __init__(self, active: bool = True) -> None:
        self.active = active

    def __enter__(self) -> None:
        import os
        if self.active:
            self._cwd = os.getcwd()
            os.chdir(_jit_directory())

    def __exit__(self, *exc) -> None:
        import os
        if self.active:
            os.chdir(self._cwd)


def _jit_directory() -> str:
    """One scratch folder per process for CasADi's JIT sources and objects (they would otherwise
    land in the user's working directory); removed when the process exits."""
    global _JIT_DIR
    if _JIT_DIR is None:
        import atexit
        import shutil
        import tempfile
        _JIT_DIR = tempfile.mkdtemp(prefix="workbench-jit-")
        atexit.register(shutil.rmtree, _JIT_DIR, True)
    return _JIT_DIR


class BufferedFunction:
    """``bf = BufferedFunction(fn); out0, out1 = bf(x, p)`` with preallocated buffers."""

    def __init__(self, fn: ca.Function) -> None:
        if all(fn.sparsity_out(i).is_dense() for i in range(fn.n_out())):
            dense = fn
        else:  # the buffer writes nonzeros only: densify the outputs once, symbolically
            sym = ca.SX if fn.is_a("SXFunction") else ca.MX
            ins = [sym.sym(f"a{i}", fn.sparsity_in(i)) for i in range(fn.n_in())]
            dense = ca.Function(f"{fn.name()}_dense", ins, [ca.densify(o) for o in fn.call(ins)])
        self.fn = dense
        self._buf, self._eval = dense.buffer()
        self.args = [np.zeros(dense.nnz_in(i)) for i in range(dense.n_in())]
        self._flat = [np.zeros(dense.numel_out(i)) for i in range(dense.n_out())]
        self.outputs = []
        for i, flat in enumerate(self._flat):
            r, c = dense.size_out(i)
            self.outputs.append(flat.reshape((r, c), order="F") if c > 1 else flat)
        for i, a in enumerate(self.args):
            self._buf.set_arg(i, memoryview(a))
        for i, o in enumerate(self._flat):
            self._buf.set_res(i, memoryview(o))

    def __call__(self, *inputs) -> list[np.ndarray]:
        for a, v in zip(self.args, inputs):
            a[:] = np.ravel(v, order="F") if np.ndim(v) > 1 else v
        self._eval()
        return self.outputs
