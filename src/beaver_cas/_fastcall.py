"""Call a CasADi Function on numpy arrays through its buffer, without DM conversions.

Converting numpy arrays to and from ``casadi.DM`` costs ~15 µs per argument in Python, more
than evaluating the model. `FastFunction` binds preallocated numpy arrays to the Function's
argument and result buffers once; a call copies the inputs in, evaluates, and copies results
out. Not thread-safe: use one instance per thread.
"""

from __future__ import annotations

import casadi as ca
import numpy as np


class FastFunction:
    """A dense-input, dense-output CasADi Function called on numpy arrays."""

    def __init__(self, function: ca.Function) -> None:
        self.function = function
        self._buffer, self._evaluate = function.buffer()
        self._args = []
        for i in range(function.n_in()):
            sp = function.sparsity_in(i)
            if not sp.is_dense():
                raise ValueError(f"input {i} of {function.name()} is not dense")
            arr = np.zeros(sp.numel())
            self._buffer.set_arg(i, memoryview(arr))
            self._args.append(arr)
        self._res = []
        for i in range(function.n_out()):
            sp = function.sparsity_out(i)
            if not sp.is_dense():
                raise ValueError(f"output {i} of {function.name()} is not dense")
            arr = np.zeros((sp.size2(), sp.size1()))  # CasADi is column-major
            self._buffer.set_res(i, memoryview(arr))
            self._res.append(arr)

    def __call__(self, *args: np.ndarray) -> list[np.ndarray]:
        for buf, value in zip(self._args, args, strict=True):
            buf[:] = np.ravel(value, order="F")
        self._evaluate()
        return [r.T.copy() for r in self._res]
