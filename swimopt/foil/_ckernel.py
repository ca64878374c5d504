"""The Gaussian-core vortex sum in C, compiled once with the machine's compiler and cached.

:func:`~swimopt.foil.wake.direct_velocity` is the inner loop of the free swimmer (the wake at
the body in every trial pass, the young wake's mutual induction in every accepted one). In
numpy it costs about 7-10 ns per (target, vortex) pair: a dozen temporaries of the pair
matrix. The same arithmetic in one C loop keeps each pair in registers, the pairs beyond the
cores' reach four at a time: 81 targets by 300 vortices (a trial pass's young wake at the
body) 47 us against about 200 us in numpy, 2,000 by 256 (the old wake under the young one)
0.75 ms, 2,240 vortices on themselves 13 ms against 41 ms of CPU (measured, issue 22, loaded
machine); the same sums to 5e-15 relative, only the order of the additions differs.

The C source is below; it is compiled on first use with ``cc`` (``$CC``) into
``$XDG_CACHE_HOME/swimopt/`` (default ``~/.cache/swimopt/``), keyed by the hash of the source,
the flags and the CPU's features (``-march=native``), and loaded with ctypes. Without a
compiler, or if the build fails, or with ``SWIMOPT_FOIL_KERNEL=numpy`` in the environment,
:func:`vortex_kernel` returns ``None`` and the numpy path is used: results agree to round-off.
Nothing is downloaded; the README's install commands need no extra step.
"""

from __future__ import annotations

import ctypes
import os
import shutil
import subprocess
from functools import lru_cache
from typing import Any

import numpy as np

from .._ccompile import compile_shared

__all__ = ["KERNEL_SOURCE", "kernel_velocity", "vortex_kernel"]

#: no FMA contraction: the products and sums are those of the numpy path, rounded alike
FLAGS = ("-O3", "-march=native", "-ffp-contract=off")

KERNEL_SOURCE = r"""
#include <math.h>
/* Velocity u + i v at nt targets t of ns vortices s (complex arrays: interleaved re, im)
   with circulations g and the Gaussian core (1 - exp(-r^2 / delta^2)) / r^2; inv_d2 =
   1/delta^2; cut2 = (6 delta)^2, beyond which the core factor is 1 to round-off. The result
   goes to out (complex, interleaved). The pairs beyond the cut in 4 SIMD lanes (GCC vector
   extensions: no -ffast-math, so the sums are explicit and their order fixed), those within
   it in a second, scalar pass with expm1, as in the numpy path. */
typedef double v4 __attribute__((vector_size(32)));
typedef long v4l __attribute__((vector_size(32)));
void vortex_direct(long nt, const double* t, long ns, const double* s, const double* g,
                   double inv_d2, double cut2, double* out) {
  const double inv_2pi = 0.15915494309189535;
  long n4 = ns & ~3L;
  for (long i = 0; i < nt; i++) {
    double xi = t[2 * i], yi = t[2 * i + 1];
    v4 U = {0, 0, 0, 0}, V = {0, 0, 0, 0}, NEAR = {0, 0, 0, 0};
    v4 X = {xi, xi, xi, xi}, Y = {yi, yi, yi, yi}, C2 = {cut2, cut2, cut2, cut2};
    v4 ZERO = {0, 0, 0, 0}, ONE = {1, 1, 1, 1};
    for (long j = 0; j < n4; j += 4) {
      v4 sx = {s[2 * j], s[2 * j + 2], s[2 * j + 4], s[2 * j + 6]};
      v4 sy = {s[2 * j + 1], s[2 * j + 3], s[2 * j + 5], s[2 * j + 7]};
      v4 gg = {g[j], g[j + 1], g[j + 2], g[j + 3]};
      v4 dx = X - sx, dy = Y - sy;
      v4 r2 = dx * dx + dy * dy;
      v4l far = r2 >= C2;  /* all bits set in the lanes beyond the cores' reach */
      v4 safe = (v4)(((v4l)r2 & far) | ((v4l)ONE & ~far));  /* 1 in the near lanes */
      v4 f = (v4)((v4l)(-gg / safe) & far);
      U += dy * f;
      V -= dx * f;
      NEAR += (v4)((v4l)ONE & ~far);
    }
    double u = (U[0] + U[1]) + (U[2] + U[3]);
    double v = (V[0] + V[1]) + (V[2] + V[3]);
    double nnear = (NEAR[0] + NEAR[1]) + (NEAR[2] + NEAR[3]);
    for (long j = n4; j < ns; j++) {  /* the tail */
      double dx = xi - s[2 * j], dy = yi - s[2 * j + 1];
      double r2 = dx * dx + dy * dy;
      if (r2 >= cut2) { double f = -g[j] / r2; u += dy * f; v -= dx * f; } else nnear += 1;
    }
    if (nnear > 0) {  /* the pairs inside the cores' reach, exactly */
      for (long j = 0; j < ns; j++) {
        double dx = xi - s[2 * j], dy = yi - s[2 * j + 1];
        double r2 = dx * dx + dy * dy;
        if (r2 < cut2) {
          if (r2 < 1e-300) r2 = 1e-300;
          double f = expm1(-r2 * inv_d2) / r2 * g[j];
          u += dy * f;
          v -= dx * f;
        }
      }
    }
    out[2 * i] = u * inv_2pi;
    out[2 * i + 1] = v * inv_2pi;
  }
}
"""


@lru_cache(maxsize=1)
def vortex_kernel() -> Any:
    """The compiled ``vortex_direct`` (a ctypes function), or ``None`` (numpy path: no
    compiler, a failed build, or ``SWIMOPT_FOIL_KERNEL=numpy``)."""
    if os.environ.get("SWIMOPT_FOIL_KERNEL", "").lower() == "numpy":
        return None
    compiler = shutil.which(os.environ.get("CC", "cc"))
    if compiler is None:
        return None
    try:
        library = compile_shared(KERNEL_SOURCE, compiler, "foil_vortex", FLAGS, timeout=300)
        fn = ctypes.CDLL(str(library)).vortex_direct
    except (OSError, subprocess.SubprocessError):
        return None
    # raw pointers (ndpointer's per-argument checks cost more than a small sum, measured)
    fn.argtypes = [
        ctypes.c_long,
        ctypes.c_void_p,
        ctypes.c_long,
        ctypes.c_void_p,
        ctypes.c_void_p,
        ctypes.c_double,
        ctypes.c_double,
        ctypes.c_void_p,
    ]
    fn.restype = None
    return fn


def kernel_velocity(
    kernel: Any,
    targets: np.ndarray,
    sources: np.ndarray,
    gamma: np.ndarray,
    delta: float,
    cutoff: float,
) -> np.ndarray:
    """Velocity ``u + i v`` (complex, m/s) at ``targets`` (complex, m) of the vortices at
    ``sources`` (complex, m) with circulations ``gamma`` (m^2/s) and core radius ``delta``
    (m), by the compiled ``kernel``; ``cutoff``: core radii beyond which the core factor is 1."""
    t = np.ascontiguousarray(targets, dtype=complex)
    s = np.ascontiguousarray(sources, dtype=complex)
    g = np.ascontiguousarray(gamma, dtype=float)
    if g.size != s.size:
        raise ValueError(f"{s.size} sources but {g.size} circulations")
    out = np.empty(t.size, dtype=complex)
    kernel(
        t.size,
        t.ctypes.data,
        s.size,
        s.ctypes.data,
        g.ctypes.data,
        1.0 / delta**2,
        (cutoff * delta) ** 2,
        out.ctypes.data,
    )
    return out
