"""Benchmark of the exported C code: ns per f in a C loop, and f from Python, compiled vs CasADi's VM.

Run: ``python bench/bench_codegen.py`` (needs gcc).  The baseline, measured in the same run, is
the same graph evaluated by CasADi's virtual machine (``model.f``).  Every evaluation is at (or, in
the C loop, within 1e-6 rad in alpha of) the bundled example point, `beaver_cas.codegen.example_point`.
"""

from __future__ import annotations

import statistics
import subprocess
import tempfile
import timeit
from pathlib import Path

import casadi as ca
import numpy as np

import beaver_cas as bc
from beaver_cas.codegen import compile_library

LOOP_C = r"""
#include <stdio.h>
#include <time.h>
#include "beaver.h"
#include "beaver_sizes.h"
int main(void) {
    static const casadi_real x0[12] = {@X0@};
    static const casadi_real u0[12] = {@U0@};
    casadi_real x[12], xdot[12], acc = 0;
    const casadi_real* arg[BEAVER_F_SZ_ARG]; casadi_real* res[BEAVER_F_SZ_RES]; casadi_int iw[BEAVER_F_SZ_IW]; casadi_real w[BEAVER_F_SZ_W];
    long n = 2000000, k; int i; struct timespec a, b;
    for (i = 0; i < 12; ++i) x[i] = x0[i];
    arg[0] = x; arg[1] = u0; res[0] = xdot;
    clock_gettime(CLOCK_MONOTONIC, &a);
    for (k = 0; k < n; ++k) { x[1] = x0[1] + 1e-9 * (k & 1023); beaver_f(arg, res, iw, w, 0); acc += xdot[0]; }
    clock_gettime(CLOCK_MONOTONIC, &b);
    printf("%.3f %g\n", ((b.tv_sec - a.tv_sec) * 1e9 + (b.tv_nsec - a.tv_nsec)) / n, acc);
    return 0;
}
"""


def c_array(values: np.ndarray) -> str:
    """The values as the body of a C array initialiser, exact (repr of each float)."""
    return ", ".join(repr(float(v)) for v in values)


def median(stmt, number: int, repeat: int = 7) -> float:  # type: ignore[no-untyped-def]
    return statistics.median(timeit.repeat(stmt, number=number, repeat=repeat)) / number


def main() -> None:
    model = bc.default_model()
    point = bc.codegen.example_point(model)
    x0, u0 = point.x, point.u
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        bc.export(out, model, ["f"])
        (out / "loop.c").write_text(LOOP_C.replace("@X0@", c_array(x0)).replace("@U0@", c_array(u0)))
        subprocess.run(
            ["gcc", "-O2", str(out / "beaver.c"), str(out / "loop.c"), "-lm", "-o", str(out / "loop")], check=True
        )
        c_ns = statistics.median(
            float(subprocess.run([str(out / "loop")], capture_output=True, text=True, check=True).stdout.split()[0])
            for _ in range(5)
        )
        lib = compile_library(out, out / "libbeaver.so")
        ext = ca.external("beaver_f", str(lib))
        N = 100_000
        X = ca.DM(np.repeat(x0[:, None], N, axis=1))
        U = ca.DM(np.repeat(u0[:, None], N, axis=1))
        vm_map, ext_map = model.f.map(N), ext.map(N)
        vm_map(X, U)
        ext_map(X, U)
        t_vm1 = median(lambda: model.f(x0, u0), 2000)
        t_ext1 = median(lambda: ext(x0, u0), 2000)
        t_vm = median(lambda: vm_map(X, U), 1) / N
        t_ext = median(lambda: ext_map(X, U), 1) / N
    print(f"f in a C loop (gcc -O2):                          median {c_ns:8.1f} ns per evaluation")
    print(f"f from Python, one call: VM {t_vm1 * 1e6:.1f} us, compiled (external) {t_ext1 * 1e6:.1f} us")
    print(
        f"f over 1e5 points (map, DM in): VM {t_vm * 1e9:.0f} ns/point, compiled {t_ext * 1e9:.0f} ns/point,"
        f" ratio VM / compiled {t_vm / t_ext:.1f}x"
    )


if __name__ == "__main__":
    main()
