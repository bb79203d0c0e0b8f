"""Call a CasADi Function on numpy arrays through its buffer, without DM conversions.

Converting numpy arrays to and from ``casadi.DM`` costs ~15 µs per argument in Python, more
than evaluating the model. `FastFunction` binds preallocated numpy arrays to the Function's
argument buffers and fresh result arrays to its result buffers; a call copies the inputs in,
evaluates, and returns the results without copying them.
Each thread gets its own buffers (made on its first call), so one instance may be shared by
threads: the cost is one thread-local look-up per call (about 0.1 µs).
"""

from __future__ import annotations

import threading
from collections.abc import Sequence

import casadi as ca
import numpy as np


class _Buffers:
    """One thread's argument and result arrays bound to the Function's buffer."""

    def __init__(self, function: ca.Function) -> None:
        self.buffer, self.evaluate = function.buffer()
        self.args = []
        for i in range(function.n_in()):
            arr = np.zeros(function.sparsity_in(i).numel())
            # CasADi's stub also lists the C size argument, which SWIG takes from the buffer itself
            self.buffer.set_arg(i, arr.data)  # type: ignore[call-arg]
            self.args.append(arr)
        self.shapes = [
            (function.sparsity_out(i).size2(), function.sparsity_out(i).size1())  # CasADi is column-major
            for i in range(function.n_out())
        ]


class FastFunction:
    """A dense-input, dense-output CasADi Function called on numpy arrays; safe across threads.

    A Function with a sparse input or output is a bug of the package (it builds only dense ones): a ``RuntimeError``.
    """

    def __init__(self, function: ca.Function) -> None:
        for kind, n, sparsity in (
            ("input", function.n_in(), function.sparsity_in),
            ("output", function.n_out(), function.sparsity_out),
        ):
            for i in range(n):
                if not sparsity(i).is_dense():
                    raise RuntimeError(f"{kind} {i} of {function.name()} is not dense")
        self.function = function
        self._local = threading.local()

    def __call__(self, *args: np.ndarray) -> list[np.ndarray]:
        bufs: _Buffers | None = getattr(self._local, "buffers", None)
        if bufs is None:
            bufs = self._local.buffers = _Buffers(self.function)
        for buf, value in zip(bufs.args, args, strict=True):
            buf[:] = np.ravel(value, order="F")
        results = [np.empty(shape) for shape in bufs.shapes]  # fresh arrays: returned without a copy
        for i, arr in enumerate(results):
            bufs.buffer.set_res(i, arr.data)  # type: ignore[call-arg]  # the size comes from the buffer (see _Buffers)
        bufs.evaluate()
        return [r.T for r in results]

    def into(self, outs: Sequence[np.ndarray], *args: np.ndarray) -> None:
        """Evaluate on ``args`` with the results written straight into ``outs``: C-contiguous float arrays of the
        results' sizes, each laid out as the transpose of its result (CasADi is column-major), e.g. (n, size) for a
        (size, n) result. A wrong array is a bug of the package: a ``RuntimeError``."""
        bufs: _Buffers | None = getattr(self._local, "buffers", None)
        if bufs is None:
            bufs = self._local.buffers = _Buffers(self.function)
        for buf, value in zip(bufs.args, args, strict=True):
            buf[:] = np.ravel(value, order="F")
        for i, (arr, shape) in enumerate(zip(outs, bufs.shapes, strict=True)):
            if arr.dtype != np.float64 or not arr.flags.c_contiguous or arr.size != shape[0] * shape[1]:
                raise RuntimeError(f"result {i} of {self.function.name()} needs a C-contiguous float array of {shape}")
            bufs.buffer.set_res(i, arr.data)  # type: ignore[call-arg]
        bufs.evaluate()
