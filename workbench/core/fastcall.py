"""Buffered CasADi Function calls for hot loops (compilation lives in :mod:`workbench.core.compile`).

A plain ``Function.__call__`` from Python with NumPy arguments costs ≈ 10–40 µs of argument
conversion, far more than evaluating a small gradient. ``Function.buffer()`` binds
pre-allocated NumPy arrays once; each evaluation is then ≈ 1 µs. Outputs are dense arrays
owned by the wrapper and overwritten by the next call — copy what must be kept.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

__all__ = ["BufferedFunction", "compiler_available"]


def compiler_available() -> bool:
    """Whether :mod:`workbench.core.compile` finds a C compiler ($CC, gcc, cc or clang)."""
    from workbench.core.compile import find_compiler
    return find_compiler() is not None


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
