"""Compiled fixed-step integration of the sleigh: one C function marches many output samples.

The scheme is the 12-stage, 8th-order Dormand-Prince formula of scipy's DOP853 with a fixed
step, one step (or ``2^j`` steps) per output interval, written once as a CasADi SX Function,
accumulated over blocks of ``2^i`` steps (``mapaccum``) and code-generated to C. The C is
compiled once per machine with the system's ``cc`` and cached under the user cache directory
(``$XDG_CACHE_HOME/swimopt`` or ``~/.cache/swimopt``), keyed by a hash of the generated
source; without a compiler the same Functions run in CasADi's virtual machine, with a warning.

Why fixed steps: the sleigh is smooth and not stiff (its time scales ``m/c``, ``alpha/(m b
u)`` and ``1/Omega`` are of one order), and the output grid of
:func:`~swimopt.sleigh.simulate` (64 samples per period) is already finer than the step
DOP853 needs at rtol 1e-12, so a step per output interval costs no more than an adaptive
step and needs no dense output.
Why the error estimate: every step also evaluates DOP853's embedded 5th/3rd-order error
estimate with scipy's norm (``atol + rtol |y|``); if any step would have been rejected by
DOP853 at the caller's tolerances, the run is repeated with the steps halved (up to
:data:`MAX_REFINEMENTS` times), so the fixed step is never coarser than the adaptive one.

Why the augmented state ``(u_x, omega, x, y, theta, cos theta, sin theta)``: the pose
equations (9)-(10) need ``cos theta`` and ``sin theta`` at every stage; integrating them
(``d cos theta/dt = -omega sin theta``, ...) makes the right-hand side polynomial, and the
forcing phase ``Omega t`` at the 13 stage times comes from the step's start by the angle
addition with constants passed in: two transcendental calls per step instead of 52. The
exact solution is unchanged; the discretization differs at 8th order (tested against a
tight DOP853 reference in tests/sleigh/test_compiled.py).
"""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import threading
import warnings
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
from scipy.integrate import DOP853 as _DOP853

from .._ccompile import cache_directory, compile_shared
from .._symbolic import SLEIGH, velocity_rhs

__all__ = [
    "MAX_REFINEMENTS",
    "CompiledSleigh",
    "cache_directory",
    "compile_library",
    "compiled_sleigh",
]

#: the largest block of steps one compiled call marches (``2^BLOCK_BITS``); a run of ``n``
#: steps is the binary decomposition of ``n`` into blocks, at most ``BLOCK_BITS + 1`` calls
#: plus one per ``2^BLOCK_BITS`` steps
BLOCK_BITS = 12
#: the C compiler's flags: the machine's own instruction set (the libraries are cached per
#: machine, keyed by the CPU's features too)
NATIVE_FLAGS = ("-O3", "-march=native")
#: how many times a run is repeated with halved steps when DOP853's error estimate rejects
#: a step
MAX_REFINEMENTS = 4

_A = np.asarray(_DOP853.A)[:12, :12]
_B = np.asarray(_DOP853.B)
_C = np.asarray(_DOP853.C)[:12]
_E3 = np.asarray(_DOP853.E3)
_E5 = np.asarray(_DOP853.E5)
#: the state marched: the sleigh's five, the integrated cosine and sine of the heading, and
#: the quadratures ``int theta dt``, ``int u_x dt`` (the batch's per-period means)
N_STATE = 9
#: the step's inputs besides the state: the SLEIGH vector, h, the tolerances, and the
#: cosines and sines of Omega c_i h for the 12 stages and the step's end
AUX = SLEIGH.extend(("h", 1), ("rtol", 1), ("atol", 1), ("cos_c", 13), ("sin_c", 13))


def _rhs(z: Any, cw: Any, sw: Any, q: Any) -> Any:
    """Eqs. (7)-(11) on the augmented state at the forcing phase ``(cos, sin)(Omega t)``."""
    u_y = q.A_y * sw + q.B_y * cw  # eq. (12)
    du_y = q.Omega * (q.A_y * cw - q.B_y * sw)
    tau = q.A * cw + q.offset
    du_x, domega = velocity_rhs(z[0], z[1], tau, u_y, du_y, m=q.m, b=q.b, c=q.c, alpha=q.alpha)
    transverse = u_y + q.b * z[1]
    c, s = z[5], z[6]
    dx, dy = z[0] * c - transverse * s, z[0] * s + transverse * c  # eqs. (9)-(10)
    # the last two: the quadratures int theta dt and int u_x dt of the per-period means
    return ca.vertcat(du_x, domega, dx, dy, z[1], -z[1] * s, z[1] * c, z[4], z[0])


@lru_cache(maxsize=2)
def _step(with_error: bool = True) -> ca.Function:
    """``(z[9], k, aux) -> (z_next[9], k + 1, err)``: one RK8 step from ``t = k h``, with
    DOP853's scaled error norm ``err`` of the step (accepted by DOP853 when <= 1)."""
    z, k, aux = ca.SX.sym("z", N_STATE), ca.SX.sym("k"), AUX.symbol("aux")
    a = AUX.unpack(aux)
    q = SLEIGH.unpack(aux[: SLEIGH.size])
    wt = q.Omega * k * a.h
    cw0, sw0 = ca.cos(wt), ca.sin(wt)

    def phase(i: int) -> tuple[Any, Any]:  # (cos, sin) of Omega (t + c_i h) by the angle addition
        return cw0 * a.cos_c[i] - sw0 * a.sin_c[i], sw0 * a.cos_c[i] + cw0 * a.sin_c[i]

    # restart cos, sin theta from theta at every step: carried across steps they drift from
    # theta by the local errors (linearly in time: 1.1e-6 of the mean speed after 20 periods
    # at 8 steps per period, against 6e-8 for the plain formula); two calls per step
    z_in = z
    z = ca.vertcat(z[:5], ca.cos(z[4]), ca.sin(z[4]), z[7:])
    K = [_rhs(z, cw0, sw0, q)]
    for i in range(1, 12):
        zi = z + a.h * sum(
            (_A[i, j] * K[j] for j in range(i) if _A[i, j] != 0), ca.SX.zeros(N_STATE)
        )
        K.append(_rhs(zi, *phase(i), q))
    z_next = z + a.h * sum((_B[i] * K[i] for i in range(12)), ca.SX.zeros(N_STATE))
    if not with_error:  # the batch's fixed step: no 13th stage, no norms (12% of the step)
        return ca.Function("sleigh_rk8_step_fixed", [z_in, k, aux], [z_next, k + 1, ca.SX(0)])
    K.append(_rhs(z_next, *phase(12), q))
    # scipy's DOP853 error norm over the five physical states
    scale = a.atol + a.rtol * ca.fmax(ca.fabs(z[:5]), ca.fabs(z_next[:5]))
    e5 = sum((_E5[i] * K[i][:5] for i in range(13) if _E5[i] != 0), ca.SX.zeros(5)) / scale
    e3 = sum((_E3[i] * K[i][:5] for i in range(13) if _E3[i] != 0), ca.SX.zeros(5)) / scale
    n5, n3 = ca.sumsqr(e5), ca.sumsqr(e3)
    err = ca.fabs(a.h) * n5 / ca.sqrt(5.0 * (n5 + 0.01 * n3) + 1e-300)
    return ca.Function("sleigh_rk8_step", [z_in, k, aux], [z_next, k + 1, err])


def _blocks() -> list[ca.Function]:
    """``block_i(z0[9], k0, aux) -> (Z[9, 2^i], K[1, 2^i], err[1, 2^i])``: ``2^i`` steps."""
    step = _step()
    out = []
    for i in range(BLOCK_BITS + 1):
        n = 2**i
        acc = step.mapaccum(f"sleigh_rk8_acc{i}", n, 2)
        z0, k0, aux = ca.MX.sym("z0", N_STATE), ca.MX.sym("k0"), ca.MX.sym("aux", AUX.size)
        Z, K, E = acc(z0, k0, ca.repmat(aux, 1, n))
        out.append(ca.Function(f"sleigh_rk8_block{i}", [z0, k0, aux], [Z, K, E]))
    return out


def compile_library(source: str, tag: str) -> Path | None:
    """A hand-written C ``source`` as a shared library (``-O3 -march=native``), compiled once
    per machine and cached like the integrators; ``None`` without a working ``cc`` (the
    caller then runs its numpy path)."""
    compiler = shutil.which(os.environ.get("CC", "cc"))
    if compiler is None:
        return None
    try:
        return compile_shared(source, compiler, tag, NATIVE_FLAGS)
    except (OSError, subprocess.SubprocessError):
        return None


@dataclass(frozen=True)
class CompiledSleigh:
    """The block Functions (compiled C, or CasADi's VM) and how they were obtained."""

    blocks: tuple[ca.Function, ...]
    backend: str
    library: str | None
    _local: threading.local = field(default_factory=threading.local, compare=False, repr=False)

    def marcher(self) -> Marcher:
        """This thread's :class:`Marcher` (its buffers bind numpy memory: one per thread;
        made once, as binding the 13 buffers takes 10 ms)."""
        m = getattr(self._local, "marcher", None)
        if m is None:
            m = self._local.marcher = Marcher(self.blocks)
        return m


class Marcher:
    """Calls the block Functions through CasADi's zero-copy buffers.

    A plain call converts every numpy argument to a CasADi matrix (60-200 us a call,
    measured); the buffers bind numpy memory once, so a call costs about 1 us and the
    feedback runs, one call per controller sample, are not dominated by it.
    """

    def __init__(self, blocks: tuple[ca.Function, ...]) -> None:
        self._z = np.zeros(N_STATE)
        self._k = np.zeros(1)
        self._aux = np.zeros(AUX.size)
        self._err = np.zeros(2**BLOCK_BITS)
        self._k_out = np.zeros(2**BLOCK_BITS)
        self._calls = []
        for i, f in enumerate(blocks):
            buf, trigger = f.buffer()
            for j, a in enumerate((self._z, self._k, self._aux)):
                _bind(buf.set_arg, j, a)
            _bind(buf.set_res, 1, self._k_out[: 2**i])
            _bind(buf.set_res, 2, self._err[: 2**i])
            self._calls.append((buf, trigger))
        # the outputs of the small blocks, bound once (rebinding took 2-3 us a call) and
        # copied out; the large blocks of open-loop runs write into their result in place
        self._small: dict[int, np.ndarray] = {}
        self._loaded: tuple[float, ...] | None = None

    def march(self, z0: np.ndarray, k0: int, n: int, aux: np.ndarray) -> tuple[np.ndarray, float]:
        """``n`` steps from ``z0`` at step index ``k0`` (time ``k0 h``): the states
        ``(n, 9)`` after each step and the largest DOP853 error norm of the steps."""
        self._z[:] = z0
        self._aux[:] = aux
        self._loaded = None
        return self.march_loaded(k0, n)

    def load(self, s: np.ndarray, p: np.ndarray, h: float, rtol: float, atol: float) -> None:
        """Set the start ``(u_x, omega, x, y, theta)`` (augmented as :func:`_augment`) and the
        :func:`aux_vector` of ``p`` in the bound buffers, in place (once per controller
        sample: the two concatenations took a fifth of a feedback sample's time)."""
        z, a, n = self._z, self._aux, _N_SLEIGH
        z[:5] = s
        theta = float(s[4])
        z[5], z[6], z[7], z[8] = math.cos(theta), math.sin(theta), 0.0, 0.0
        a[:n] = p
        key = (h, rtol, atol, float(p[_OMEGA]) * h)
        if key != self._loaded:  # the step and its phases change rarely (a new Omega)
            a[n], a[n + 1], a[n + 2] = h, rtol, atol
            cos_c, sin_c = _phases(key[3])
            a[n + 3 : n + 16] = cos_c
            a[n + 16 :] = sin_c
            self._loaded = key

    def march_block(self, k0: int, i: int) -> tuple[np.ndarray, float]:
        """One block of ``2^i <= 2^_SMALL_BITS`` steps from the loaded buffers: its bound
        output ``(2^i, 9)`` (valid until the next call) and the largest error norm."""
        buf, trigger = self._calls[i]
        self._k[0] = k0
        out = self._small.get(i)
        if out is None:
            out = self._small[i] = np.empty((1 << i, N_STATE))
            _bind(buf.set_res, 0, out)
        trigger()
        return out, _block_max(self._err, 1 << i)

    def march_loaded(self, k0: int, n: int) -> tuple[np.ndarray, float]:
        """:meth:`march` from the state and parameters already in the buffers."""
        Z = np.empty((n, N_STATE))
        done, worst = 0, 0.0
        for i in _block_plan(n):
            size = 1 << i
            buf, trigger = self._calls[i]
            self._k[0] = k0 + done
            if i <= _SMALL_BITS:  # a block of a feedback sample: its own bound output
                out = self._small.get(i)
                if out is None:
                    out = self._small[i] = np.empty((size, N_STATE))
                    _bind(buf.set_res, 0, out)
                trigger()
                Z[done : done + size] = out
            else:
                out = Z[done : done + size]  # C order: each step's states contiguous
                _bind(buf.set_res, 0, out)
                trigger()
            worst = max(worst, _block_max(self._err, size))
            self._z[:] = out[-1]
            done += size
        return Z, worst


def _block_max(err: np.ndarray, size: int) -> float:
    """``float(err[:size].max())`` (NaN if any is NaN), without numpy's reduction for the
    few steps of a feedback sample."""
    if size == 1:
        return float(err[0])
    if size > 4:
        return float(err[:size].max())
    vals = err[:size].tolist()
    return math.nan if any(v != v for v in vals) else max(vals)


@lru_cache(maxsize=256)
def _block_plan(n: int) -> tuple[int, ...]:
    """The blocks (``log2`` of their sizes) marching ``n`` steps: as many of the largest as
    fit, then one per binary digit of the rest (computed once per ``n``, not per call)."""
    plan = [BLOCK_BITS] * (n >> BLOCK_BITS)
    rest = n - (len(plan) << BLOCK_BITS)
    plan += [i for i in range(BLOCK_BITS - 1, -1, -1) if rest & (1 << i)]
    return tuple(plan)


def _bind(setter: Any, i: int, array: Any) -> None:
    """Bind a contiguous float64 array to argument or result ``i`` of a FunctionBuffer (the
    wrapper takes the size from the buffer; its stub's ``size`` argument is not passed)."""
    setter(i, memoryview(array))


@lru_cache(maxsize=1)
def compiled_sleigh() -> CompiledSleigh:
    """Build (once per process) the open-loop block Functions; compile them (once per
    machine)."""
    return _build(_blocks(), "sleigh_rk8")


def _build(blocks: list[ca.Function], tag: str) -> CompiledSleigh:
    """``blocks`` as one compiled library (cached by source hash), or in the VM."""
    compiler = shutil.which(os.environ.get("CC", "cc"))
    if compiler is None:
        warnings.warn(
            "no C compiler (cc) found: swimopt's sleigh integrator runs in CasADi's virtual "
            "machine, about 20x slower",
            RuntimeWarning,
            stacklevel=3,
        )
        return CompiledSleigh(tuple(blocks), "casadi-vm", None)
    gen = ca.CodeGenerator(f"{tag}.c", {"with_header": False})
    for f in blocks:
        gen.add(f)
    try:
        # -O3 -march=native: 19% less time per step than -O2 (FMA; measured), the cache key
        # carries the CPU's features
        library = compile_shared(gen.dump(), compiler, tag, NATIVE_FLAGS)
    except (OSError, subprocess.SubprocessError) as exc:
        warnings.warn(
            f"compiling swimopt's sleigh integrator failed ({exc}); running in CasADi's "
            "virtual machine",
            RuntimeWarning,
            stacklevel=3,
        )
        return CompiledSleigh(tuple(blocks), "casadi-vm", None)
    external = tuple(ca.external(f.name(), str(library)) for f in blocks)
    return CompiledSleigh(external, "compiled-c", str(library))


def aux_vector(p: np.ndarray, h: float, rtol: float, atol: float) -> np.ndarray:
    """The :data:`AUX` vector of a :data:`~swimopt._symbolic.SLEIGH` vector ``p`` and a step
    ``h`` [time] (concatenated in :data:`AUX`'s order: this runs once per controller sample)."""
    cos_c, sin_c = _phases(float(p[_OMEGA]) * h)
    return np.concatenate([p, [h, rtol, atol], cos_c, sin_c])


_OMEGA = SLEIGH.position("Omega")
_N_SLEIGH = SLEIGH.size  # a property summing the layout's sizes: read once
#: blocks of up to 2^_SMALL_BITS steps keep a bound output buffer (:meth:`Marcher.march_loaded`)
_SMALL_BITS = 6


@lru_cache(maxsize=64)
def _phases(omega_h: float) -> tuple[np.ndarray, np.ndarray]:
    """``cos, sin`` of ``Omega c_i h`` for the 12 stages and the step's end."""
    c = np.append(_C, 1.0) * omega_h
    return np.cos(c), np.sin(c)


def _augment(s0: np.ndarray) -> np.ndarray:
    """``(u_x, omega, x, y, theta)`` -> the marched state with ``cos theta, sin theta``."""
    return np.concatenate([s0, [np.cos(s0[4]), np.sin(s0[4]), 0.0, 0.0]])


def open_loop(
    p: np.ndarray, s0: np.ndarray, n_out: int, dt: float, rtol: float, atol: float
) -> tuple[np.ndarray, int] | None:
    """``n_out`` output intervals of length ``dt`` [time] from ``s0`` at ``t = 0``.

    Returns the states ``(n_out + 1, 5)`` at ``t = k dt`` and the steps per output
    interval, or ``None`` when even ``2^MAX_REFINEMENTS`` steps per interval leave a step
    that DOP853 at ``rtol, atol`` would reject (the caller then uses CVODES).
    """
    marcher = compiled_sleigh().marcher()
    z0 = _augment(s0)
    for j in range(MAX_REFINEMENTS + 1):
        sub = 2**j
        Z, worst = marcher.march(z0, 0, n_out * sub, aux_vector(p, dt / sub, rtol, atol))
        # a non-finite state is refined too: an explicit step too long for the dynamics
        # (slow forcing: output intervals of several time units) overflows while the
        # sleigh itself does not; CVODES then tells a true divergence (SimulationError)
        # (the compiled maximum of the error ratios skips NaN: test the states themselves)
        if worst <= 1.0 and np.isfinite(Z).all():
            return np.vstack([s0, Z[sub - 1 :: sub, :5]]), sub
    return None


class FeedbackStepper:
    """One controller sample after another: ``sub`` output intervals of ``step / sub``.

    Parameters
    ----------
    step
        The controller's sample time [time].
    sub
        Output intervals per sample, >= 1.
    rtol, atol
        DOP853's tolerances for the error estimate of each step (the steps per interval
        double, for the rest of the run, when a sample's estimate exceeds them).
    """

    def __init__(self, step: float, sub: int, rtol: float, atol: float) -> None:
        self.step, self.sub, self.rtol, self.atol = step, sub, rtol, atol
        self.refinement = 0
        self._marcher = compiled_sleigh().marcher()
        self.tolerance_met = True
        self.finite = True

    def __call__(self, s: np.ndarray, k: int, p: np.ndarray) -> np.ndarray:
        """The states ``(sub, 5)`` at the output instants of sample ``k`` (from ``k step``;
        a view valid until the next call); :attr:`finite` tells whether they are all
        finite."""
        marcher = self._marcher
        while True:
            per = 1 << self.refinement
            n = self.sub * per
            marcher.load(s, p, self.step / n, self.rtol, self.atol)
            plan = _block_plan(n)
            if len(plan) == 1 and plan[0] <= _SMALL_BITS:  # a power of two: no copy
                Z, worst = marcher.march_block(k * n, plan[0])
            else:
                Z, worst = marcher.march_loaded(k * n, n)
            # the compiled max skips NaN; a finite sum has no NaN or inf (one reduction)
            self.finite = finite = math.isfinite(Z.sum()) or bool(np.isfinite(Z).all())
            if (worst <= 1.0 and finite) or self.refinement >= MAX_REFINEMENTS:
                self.tolerance_met &= bool(worst <= 1.0 and finite)
                return Z[per - 1 :: per, :5]
            self.refinement += 1


def batch_open_loop(
    P: np.ndarray, S0: np.ndarray, n_periods: int, spp: int
) -> tuple[np.ndarray, float]:
    """Open-loop sleighs one after another in compiled code, ``spp`` steps per own period.

    Parameters
    ----------
    P
        ``(n, 9)``: each set's :data:`~swimopt._symbolic.SLEIGH` vector.
    S0
        ``(5, n)``: the initial states.
    n_periods, spp
        Periods and fixed steps per period.

    Returns
    -------
    boundary
        ``(n_periods + 1, 7, n)``: the state and the quadratures of ``theta`` and ``u_x`` at
        each period boundary (the layout of the numpy march).
    worst
        The largest DOP853 error norm of any step at rtol 1e-8, atol 1e-10 (not enforced:
        the batch's step is the caller's), NaN from the lane kernel, which skips it.
    """
    kernel = _lane_kernel()
    if kernel is not None:
        return _batch_lanes(kernel, P, S0, n_periods, spp)
    marcher = compiled_sleigh().marcher()
    n = P.shape[0]
    boundary = np.empty((n_periods + 1, 7, n))
    keep = [0, 1, 2, 3, 4, 7, 8]
    worst = 0.0
    for i in range(n):
        h = 2.0 * np.pi / float(P[i, _OMEGA]) / spp
        z0 = _augment(S0[:, i])
        Z, w = marcher.march(z0, 0, n_periods * spp, aux_vector(P[i], h, 1e-8, 1e-10))
        worst = max(worst, w)
        boundary[0, :, i] = z0[keep]
        boundary[1:, :, i] = Z[spp - 1 :: spp][:, keep]
    return boundary, worst


# --------------------------------------------------------------------------- integral law
#: samples per compiled block of the integral-law march: 2^0 ... 2^SAMPLE_BITS
SAMPLE_BITS = 10
_OFFSET = SLEIGH.position("offset")


@lru_cache(maxsize=8)
def _integral_sample(window: int, steps: int) -> ca.Function:
    """One sample of the integral heading law (19)-(20) and ``steps`` RK8 steps under it.

    ``(z[9], e[window + 1], count, k, aux, gain, theta_r) -> (z, e, count, k, Z[9, steps],
    offset, err)``: the error ``theta - theta_r`` joins the window ``e`` of the last
    ``window + 1`` samples (``count`` of them filled), ``offset = -gain * (sum(e) - (e_first +
    e_last) / 2)`` (trapezoidal over the filled part, ``gain = K_I * sample_time``: the law of
    :class:`~swimopt.controllers.IntegralHeading`), held over the steps.
    """
    step = _step()
    z, e = ca.SX.sym("z", N_STATE), ca.SX.sym("e", window + 1)
    count, k, gain, ref = ca.SX.sym("count"), ca.SX.sym("k"), ca.SX.sym("gain"), ca.SX.sym("r")
    aux = AUX.symbol("aux")
    new = ca.vertcat(e[1:], z[4] - ref)
    n = ca.fmin(count + 1, window + 1)
    first = window + 1 - n  # index of the oldest filled entry
    total = sum(ca.if_else(j >= first, new[j], 0) for j in range(window + 1))
    oldest = sum(ca.if_else(j == first, new[j], 0) for j in range(window + 1))
    offset = -gain * (total - 0.5 * (oldest + new[window]))  # eq. (19); 0 with one sample
    held = ca.vertcat(aux[:_OFFSET], offset, aux[_OFFSET + 1 :])
    zz, kk, worst, Z = z, k, ca.SX(0), []
    for _ in range(steps):
        zz, kk, err = step(zz, kk, held)
        Z.append(zz)
        worst = ca.fmax(worst, err)
    return ca.Function(
        "sleigh_integral_sample",
        [z, e, count, k, aux, gain, ref],
        [zz, new, n, kk, ca.horzcat(*Z), offset, worst],
    )


@lru_cache(maxsize=8)
def integral_blocks(window: int, steps: int) -> CompiledSleigh:
    """The integral-law march over ``2^i`` samples, compiled (cached like the open loop)."""
    sample = _integral_sample(window, steps)
    fns = []
    for i in range(SAMPLE_BITS + 1):
        m = 2**i
        acc = sample.mapaccum(f"sleigh_integral_acc{i}", m, 4)
        ins = [ca.MX.sym(sample.name_in(j), sample.sparsity_in(j)) for j in range(6)]
        refs = ca.MX.sym("refs", 1, m)
        outs = acc.call([*ins[:4], ca.repmat(ins[4], 1, m), ca.repmat(ins[5], 1, m), refs])
        fns.append(ca.Function(f"sleigh_integral_{window}_{steps}_b{i}", [*ins, refs], outs))
    return _build(fns, f"sleigh_integral_{window}_{steps}")


def _march_integral(
    fns: tuple[ca.Function, ...],
    z0: np.ndarray,
    refs: np.ndarray,
    aux: np.ndarray,
    *,
    window: int,
    steps: int,
    gain: float,
) -> tuple[np.ndarray, np.ndarray, float]:
    """All samples through the binary blocks; the states after every step, the offsets."""
    n = refs.size
    big = 2**SAMPLE_BITS
    args = [z0.copy(), np.zeros(window + 1), np.zeros(1), np.zeros(1), aux, np.array([gain])]
    scratch = [np.zeros(N_STATE * big), np.zeros((window + 1) * big), np.zeros(big), np.zeros(big)]
    err = np.zeros(big)
    Z, offsets = np.empty((n * steps, N_STATE)), np.empty(n)
    done, worst = 0, 0.0
    for i in range(SAMPLE_BITS, -1, -1):
        m = 2**i
        buf, trigger = fns[i].buffer()
        for j, a in enumerate(args):
            _bind(buf.set_arg, j, a)
        for j, a in enumerate(scratch):
            _bind(buf.set_res, j, a[: a.size // big * m])
        _bind(buf.set_res, 6, err[:m])
        while n - done >= m:
            args[3][0] = done * steps
            _bind(buf.set_arg, 6, refs[done : done + m])
            _bind(buf.set_res, 4, Z[done * steps : (done + m) * steps])
            _bind(buf.set_res, 5, offsets[done : done + m])
            trigger()
            worst = max(worst, float(err[:m].max()))
            for a, out in zip(args[:3], scratch[:3], strict=True):
                a[:] = out[(m - 1) * a.size : m * a.size]
            done += m
            if i < SAMPLE_BITS:
                break
    return Z, offsets, worst


def integral_heading(
    p: np.ndarray,
    s0: np.ndarray,
    refs: np.ndarray,
    *,
    sample_time: float,
    sub: int,
    gain: float,
    rtol: float,
    atol: float,
) -> tuple[np.ndarray, np.ndarray] | None:
    """The integral heading law (19)-(20) and the sleigh, all samples in compiled code.

    Parameters
    ----------
    p
        The :data:`~swimopt._symbolic.SLEIGH` vector (its ``offset`` is the law's).
    s0
        The initial state ``(u_x, omega, x, y, theta)``.
    refs
        The reference heading at each sampling instant [rad]; ``refs.size`` samples.
    sample_time
        The controller's sample time [time]; the window is ``round(T / sample_time)``.
    sub
        Output intervals per sample.
    gain
        ``K_I * sample_time`` [torque/rad].
    rtol, atol
        DOP853's error test of every step (steps halved up to MAX_REFINEMENTS times).

    Returns
    -------
    The states ``(refs.size * sub + 1, 5)`` at the outputs and the held offsets
    ``(refs.size,)``, or ``None`` when the steps cannot meet the tolerances.
    """
    Omega = float(p[_OMEGA])
    window = round(2.0 * np.pi / Omega / sample_time)
    for j in range(MAX_REFINEMENTS + 1):
        per = 2**j
        steps = sub * per
        built = integral_blocks(window, steps)
        aux = aux_vector(p, sample_time / steps, rtol, atol)
        Z, offsets, worst = _march_integral(
            built.blocks, _augment(s0), refs, aux, window=window, steps=steps, gain=gain
        )
        if worst <= 1.0 or not np.isfinite(worst):
            return np.vstack([s0, Z[per - 1 :: per, :5]]), offsets
    return None


# --------------------------------------------------------------------------- batch lanes
#: sets marched together in the batch kernel: every operation of the step is a loop over
#: LANES sets, which the C compiler turns into SIMD instructions
LANES = 4
_C_BINARY = {
    "ADD": "{a} + {b}",
    "SUB": "{a} - {b}",
    "MUL": "{a} * {b}",
    "DIV": "{a} / {b}",
    "FMAX": "fmax({a}, {b})",
    "FMIN": "fmin({a}, {b})",
}
_C_UNARY = {
    "SQ": "{a} * {a}",
    "FABS": "fabs({a})",
    "SIN": "sin({a})",
    "COS": "cos({a})",
    "SQRT": "sqrt({a})",
    "NEG": "-{a}",
    "TWICE": "2.0 * {a}",
    "ASSIGN": "{a}",
    "INV": "1.0 / {a}",
}


def _lane_statements(F: ca.Function) -> list[str]:
    """The SX step's instructions as C statements over LANES sets (``w[work][lane]``)."""
    ops = {getattr(ca, n): n[3:] for n in dir(ca) if n.startswith("OP_")}
    out = []
    for i in range(F.n_instructions()):
        op, o, ins = ops[F.instruction_id(i)], F.instruction_output(i), F.instruction_input(i)
        a = f"w[{ins[0]}][l]" if ins else ""
        if op == "CONST":
            lhs, rhs = f"w[{o[0]}][l]", repr(float(F.instruction_constant(i)))
        elif op == "INPUT":
            lhs, rhs = f"w[{o[0]}][l]", (f"z[{ins[1]}][l]", "kk", f"aux[{ins[1]}][l]")[ins[0]]
        elif op == "OUTPUT":
            if o[0] == 1:  # k + 1: the driver counts
                continue
            lhs, rhs = (f"zn[{o[1]}][l]", "", "err[l]")[o[0]], a
        elif op in _C_BINARY:
            lhs, rhs = f"w[{o[0]}][l]", _C_BINARY[op].format(a=a, b=f"w[{ins[1]}][l]")
        elif op in _C_UNARY:
            lhs, rhs = f"w[{o[0]}][l]", _C_UNARY[op].format(a=a)
        else:  # pragma: no cover - an operation the step does not use today
            raise NotImplementedError(f"SX operation {op} in the lane kernel")
        out.append(f"  for (l = 0; l < L; l++) {lhs} = {rhs};")
    return out


_LANE_DRIVER = """
/* n sets (a multiple of L), Z0: n x NS, AUXS: n x NA, out: n x (n_periods + 1) x NS */
void sleigh_batch(int n, int n_periods, int spp, const double* Z0, const double* AUXS,
                  double* out, double* worst) {
  int g, l, i, k, p;
  for (g = 0; g < n; g += L) {
    double z[NS][L], zn[NS][L], aux[NA][L], err[L];
    for (l = 0; l < L; l++) {
      for (i = 0; i < NS; i++) z[i][l] = Z0[(g + l) * NS + i];
      for (i = 0; i < NA; i++) aux[i][l] = AUXS[(g + l) * NA + i];
      for (i = 0; i < NS; i++) out[((g + l) * (n_periods + 1)) * NS + i] = z[i][l];
    }
    for (k = 0; k < n_periods * spp; k++) {
      step(z, (double)k, aux, zn, err);
      for (i = 0; i < NS; i++) for (l = 0; l < L; l++) z[i][l] = zn[i][l];
      for (l = 0; l < L; l++) if (!(err[l] <= *worst)) *worst = err[l];
      if ((k + 1) % spp == 0) {
        p = (k + 1) / spp;
        for (l = 0; l < L; l++) for (i = 0; i < NS; i++)
          out[((g + l) * (n_periods + 1) + p) * NS + i] = z[i][l];
      }
    }
  }
}
"""


def _lane_source() -> str:
    """C of the batch kernel: the RK8 step of :func:`_step` over LANES sets, and a driver
    marching groups of LANES sets through all periods (generated from the SX instructions,
    so the equations stay those of :mod:`swimopt._symbolic`)."""
    F = _step(with_error=False)
    head = (
        f"#include <math.h>\n#define L {LANES}\n#define NS {N_STATE}\n#define NA {AUX.size}\n"
        "static void step(double z[NS][L], double kk, double aux[NA][L], double zn[NS][L], "
        f"double err[L]) {{\n  double w[{F.sz_w()}][L];\n  int l;\n"
    )
    return head + "\n".join(_lane_statements(F)) + "\n}\n" + _LANE_DRIVER


@lru_cache(maxsize=1)
def _lane_kernel() -> Any:
    """The compiled batch kernel (ctypes), or ``None`` without a working compiler."""
    import ctypes

    compiler = shutil.which(os.environ.get("CC", "cc"))
    if compiler is None:
        return None
    try:
        # -march=native: the FMA and AVX units (3.1x the CasADi march, against 2.0x with
        # SSE2 only; measured); the cache key carries the CPU's features
        library = compile_shared(_lane_source(), compiler, "sleigh_batch", NATIVE_FLAGS)
    except (OSError, subprocess.SubprocessError):
        return None
    fn = ctypes.CDLL(str(library)).sleigh_batch
    arr = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")
    fn.argtypes = [ctypes.c_int] * 3 + [arr, arr, arr, arr]
    fn.restype = None
    return fn


def _batch_lanes(kernel: Any, P: np.ndarray, S0: np.ndarray, n_periods: int, spp: int):
    n = P.shape[0]
    padded = -(-n // LANES) * LANES  # the last group filled with copies of the last set
    rows = np.minimum(np.arange(padded), n - 1)
    Z0 = np.ascontiguousarray(np.vstack([_augment(S0[:, i]) for i in range(n)])[rows])
    h = 2.0 * np.pi / P[:, _OMEGA] / spp
    AUXS = np.ascontiguousarray(
        np.vstack([aux_vector(P[i], h[i], 1e-8, 1e-10) for i in range(n)])[rows]
    )
    out = np.empty((padded, n_periods + 1, N_STATE))
    worst = np.zeros(1)
    kernel(padded, n_periods, spp, Z0, AUXS, out, worst)  # worst stays 0: no estimate
    keep = [0, 1, 2, 3, 4, 7, 8]
    return np.ascontiguousarray(out[:n][:, :, keep].transpose(1, 2, 0)), float("nan")
