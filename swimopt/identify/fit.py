"""Fitting the harmonics of a converged limit cycle to a measured or simulated record.

The paper (Sect. 5) finds ``(u_c, A_x, B_x, A_w, B_w)`` by an iterative search on the
amplitudes. The ansatz (13)-(14) is *linear* in its coefficients, so the best fit in the
least-squares sense over whole periods is one linear least-squares solve; that is what
:func:`fit_limit_cycle` does, for any number of harmonics ``K`` in the layout of
:class:`~swimopt.periodic.HarmonicLayout` (``u_x`` even, ``omega`` odd multiples of
``Omega``). Whether the record has reached its limit cycle is checked by fitting each of
the last periods on its own and looking for a trend across them (the drift).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._settings import resolve_settings
from .._validation import check_int, enforce_accuracy
from ..errors import ConvergenceError, InvalidParameterError, NotPeriodicWarning
from ..periodic import HarmonicLayout, LimitCycle
from ..sleigh import CosineTorque, Slip
from ..torque import check_amplitude, check_frequency
from .settings import DEFAULT_DRIFT_TOL, FIT_MAX_RESIDUAL, FIT_MAX_TRANSIENT, FitSettings

__all__ = [
    "DEFAULT_DRIFT_TOL",
    "FIT_MAX_RESIDUAL",
    "FIT_MAX_TRANSIENT",
    "InsufficientDataError",
    "fit_limit_cycle",
]

MIN_SAMPLES_PER_PERIOD_FACTOR = 2
"""Each fitted period needs more than ``2 (4K + 1)`` samples, twice the unknowns, so the
per-period fits behind the drift check are overdetermined."""


class InsufficientDataError(InvalidParameterError):
    """The record is too short or too sparse for the requested fit.

    A subclass of :class:`~swimopt.errors.InvalidParameterError` (and so of
    ``ValueError``), naming the argument at fault.
    """


def _check_series(t, u_x, omega, u_y=None) -> tuple[np.ndarray | None, ...]:
    """Validate the record: 1-D, finite, same length, strictly increasing time."""
    arrays = {}
    for name, v in (("t", t), ("u_x", u_x), ("omega", omega), ("u_y", u_y)):
        if v is None and name == "u_y":  # optional; t, u_x, omega are not (KeyError)
            continue
        if v is None or isinstance(v, str) or np.iscomplexobj(v):  # complex lost its .imag
            raise InvalidParameterError(name, v, "an array of real numbers")
        try:
            a = np.asarray(v, dtype=float)
        except (TypeError, ValueError):
            raise InvalidParameterError(name, v, "an array of real numbers") from None
        if a.ndim != 1:
            raise InvalidParameterError(name, f"array of shape {a.shape}", "1-dimensional")
        bad = ~np.isfinite(a)
        if bad.any():
            i = int(np.argmax(bad))
            raise InvalidParameterError(
                name, f"non-finite value {a[i]!r} at index {i}", "finite everywhere"
            )
        arrays[name] = a
    n = arrays["t"].size
    for name, a in arrays.items():
        if a.size != n:
            raise InvalidParameterError(name, f"{a.size} samples", f"as many samples as t ({n})")
    steps = np.diff(arrays["t"])
    if steps.size and np.any(steps <= 0):
        i = int(np.argmax(steps <= 0))
        raise InvalidParameterError(
            "t",
            f"t[{i}]={arrays['t'][i]!r}, t[{i + 1}]={arrays['t'][i + 1]!r}",
            "strictly increasing",
        )
    return tuple(arrays.get(k) for k in ("t", "u_x", "omega", "u_y"))


def _drift(per_period: np.ndarray, nx: int, scale_x: float, scale_w: float):
    """Trend of the single-period fits: ``(drift, stderr, consecutive, significant)``.

    Each coefficient, relative to its velocity's RMS, is regressed on the period index;
    ``drift`` is the largest slope (relative change per period), ``stderr`` the standard
    error of that slope (0 for two periods), ``consecutive`` the largest change between
    consecutive periods. The trend is ``significant`` when it exceeds three standard
    errors: tracking noise scatters the single-period fits without a trend, a transient
    moves them steadily.
    """
    n = per_period.shape[0]
    if n < 2:
        return math.nan, math.nan, math.nan, False
    Z = per_period.copy()
    Z[:, :nx] /= scale_x
    Z[:, nx:] /= scale_w
    consecutive = float(np.abs(np.diff(Z, axis=0)).max())
    if n == 2:
        slope = np.abs(Z[1] - Z[0])
        j = int(np.argmax(slope))
        return float(slope[j]), 0.0, consecutive, True
    k = np.arange(n) - (n - 1) / 2.0
    slope = k @ (Z - Z.mean(axis=0)) / (k @ k)
    resid = Z - Z.mean(axis=0) - np.outer(k, slope)
    stderr = np.sqrt((resid**2).sum(axis=0) / (n - 2) / (k @ k))
    j = int(np.argmax(np.abs(slope)))
    significant = bool(abs(slope[j]) > 3.0 * stderr[j])
    return float(abs(slope[j])), float(stderr[j]), consecutive, significant


def _transient_error(per_period: np.ndarray, z: np.ndarray, K: int) -> tuple[float, float]:
    """How far the window's fit ``z`` may be from the periodic state the record converges
    to: ``(transient_error, ratio)``.

    A transient decays geometrically from period to period (the slowest Floquet mode):
    the single-period fits ``Z_k = Z_inf + c mu^k``. ``mu`` is the least-squares ratio
    of consecutive differences of the fits, and Aitken's extrapolation gives
    ``Z_inf = Z_n + d_n mu / (1 - mu)``. ``transient_error`` is the largest relative
    difference of ``z`` from ``Z_inf`` in the reported ``u_c``, ``A_x + i B_x`` and
    ``A_w + i B_w``, with a margin of 50 % for the extrapolation (on transient records of
    the Fig. 2 sleigh and the robot it matched the true error to 2 %); ``inf`` when the
    fits move without decaying (``mu >= 0.98``). Noise has differences of alternating
    sign (``mu <= 0``): 0. Needs three periods (NaN).
    """
    if per_period.shape[0] < 3:
        return math.nan, math.nan
    d = np.diff(per_period, axis=0)
    den = float(np.sum(d[:-1] ** 2))
    if den == 0.0:
        return 0.0, 0.0
    mu = float(np.sum(d[:-1] * d[1:]) / den)
    if mu <= 0.0:
        return 0.0, mu
    if mu >= 0.98:
        return math.inf, mu
    z_inf = per_period[-1] + d[-1] * mu / (1.0 - mu)
    n1 = 2 * K + 1

    def reported(v: np.ndarray) -> np.ndarray:
        return np.array([v[0], complex(v[1], v[2]), complex(v[n1], v[n1 + 1])])

    q, q_inf = reported(z), reported(z_inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.abs(q - q_inf) / np.abs(q_inf)
    rel = np.where(np.abs(q - q_inf) == 0.0, 0.0, rel)
    return 1.5 * float(np.max(rel)), mu


def _design(layout: HarmonicLayout, phase: np.ndarray):
    Ux, _, W, _ = layout.basis(phase)
    return Ux, W


def _fit_window(
    layout: HarmonicLayout,
    phase: np.ndarray,
    u_x: np.ndarray,
    omega: np.ndarray,
    u_y: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray, np.ndarray]:
    """Least-squares coefficients on one window: ``(z, slip, fitted u_x, fitted omega)``."""
    Ux, W = _design(layout, phase)
    cx = np.linalg.lstsq(Ux, u_x, rcond=None)[0]
    cw = np.linalg.lstsq(W, omega, rcond=None)[0]
    z = np.concatenate([cx, cw])
    slip = None
    if u_y is not None:
        S = np.column_stack([np.sin(phase), np.cos(phase)])  # eq. (12)
        slip = np.linalg.lstsq(S, u_y, rcond=None)[0]
    return z, slip, Ux @ cx, W @ cw


def fit_limit_cycle(
    t,
    u_x,
    omega,
    Omega: float,
    settings: FitSettings | None = None,
    *,
    A: float | None = None,
    u_y=None,
    **shorthand: Any,
) -> LimitCycle:
    """The harmonics of the converged orbit in a record, by linear least squares.

    The last ``periods`` whole forcing periods of the record (ending at its last
    sample) are fitted with the ``K``-harmonic ansatz (13)-(14),

        u_x   = u_c + sum_k A_x,k sin(2k Omega t) + B_x,k cos(2k Omega t)
        omega =       sum_k A_w,k sin((2k-1) Omega t) + B_w,k cos((2k-1) Omega t)

    which replaces the paper's iterative amplitude search (Sect. 5) by one linear
    solve. The times must be on the torque's clock, ``tau = A cos(Omega t)``: the sine
    and cosine amplitudes are phase-referenced to it. Samples need not be uniform.

    Parameters
    ----------
    t
        Sample times [time], strictly increasing.
    u_x, omega
        Longitudinal velocity [length/time] and angular velocity [rad/time] at ``t``.
    Omega
        Forcing frequency [rad/time], > 0.
    settings
        The fit's settings (:class:`~swimopt.identify.settings.FitSettings`: the harmonics
        ``K``, the fitted periods, the drift check and the accuracy contract); None: the
        defaults.
    A
        The torque amplitude, if known; stored in the result's ``torque`` so that the
        result can be handed to :func:`~swimopt.identify.identify_surrogate` without a
        torque. ``None``: the result's ``torque`` is ``None`` (only ``Omega`` is known).
    u_y
        Optional measured slip (transverse velocity of the contact point) [length/time];
        its ``Omega`` harmonics (12) become the result's ``slip``.
    **shorthand
        Fields of :class:`~swimopt.identify.settings.FitSettings` as keywords (``harmonics=3``,
        ``periods=4``,
        ``drift_tol=None``, ...), replacing those of ``settings``. ``drift_tol`` bounds the
        drift per period (see Returns). The accuracy contract: when ``fit_residual``
        (:attr:`LimitCycle.accuracy <swimopt.periodic.LimitCycle.accuracy>`) exceeds
        ``max_residual`` (default :data:`FIT_MAX_RESIDUAL`), ``"raise"``
        (:class:`~swimopt.errors.AccuracyError`), ``"warn"`` (default,
        :class:`~swimopt.errors.AccuracyWarning`) or ``"ignore"``; ``transient_error``
        above ``max_transient`` (default :data:`FIT_MAX_TRANSIENT`, 1 %), a record not yet
        periodic, warns :class:`~swimopt.errors.NotPeriodicWarning`.

    Returns
    -------
    LimitCycle
        ``params = None``; ``stats`` holds ``status`` (``"converged"``), ``solver``
        (``"lstsq"``), ``periods``, ``samples``, ``t_start``/``t_end`` of the window,
        ``fit_residual`` (RMS of data minus fit over the window relative to the RMS of
        the data, the larger of ``u_x`` and ``omega``; also per velocity as
        ``fit_residual_u_x`` / ``fit_residual_omega``), ``omega_mean_relative`` (the mean
        of ``omega`` relative to its RMS: zero on the symmetric limit cycle), ``drift``
        (the largest trend of the single-period fits, per period, each velocity's
        coefficients relative to that velocity's RMS; ``nan`` for one period),
        ``drift_stderr`` (its standard error from the scatter of the single-period fits),
        ``drift_consecutive`` (the largest change between consecutive periods),
        ``transient_error`` (bounds the relative error of ``u_c`` and the harmonics
        against the periodic state, see :func:`_transient_error`), ``transient_ratio``,
        ``per_period`` (the single-period coefficient vectors) and ``wall_time_s``.

    Raises
    ------
    InvalidParameterError
        Bad arrays (not 1-D, non-finite, different lengths, non-increasing ``t``) or
        arguments, naming the argument.
    InsufficientDataError
        Fewer whole periods than requested, or too few samples in a period.
    ConvergenceError
        ``status = "not_converged"`` when the drift exceeds ``drift_tol`` and three
        standard errors (a trend, not noise).
    AccuracyError
        With ``accuracy="raise"``, when ``fit_residual`` exceeds ``max_residual``.
    """
    wall = time.perf_counter()
    st = resolve_settings(FitSettings, settings, shorthand, caller="fit_limit_cycle")
    t, u_x, omega, u_y = _check_series(t, u_x, omega, u_y)
    Omega = check_frequency("Omega", Omega)
    A_val = None if A is None else check_amplitude("A", A)
    K, drift_tol, periods = st.harmonics, st.drift_tol, st.periods
    mode, max_residual, max_transient = st.accuracy, st.max_residual, st.max_transient
    layout = HarmonicLayout(K)
    T = 2.0 * math.pi / Omega
    _check_samples(t, layout)
    periods = _window_periods(t, T, periods, drift_tol)
    win = _windowed(layout, t, u_x, omega, u_y, Omega=Omega, periods=periods)
    z, slip_coef, ux_fit, w_fit = _fit_window(layout, win.phase, win.u_x, win.omega, win.u_y)
    stats, drift, significant = _fit_stats(win, ux_fit, w_fit, K=K, drift_tol=drift_tol)
    stats["transient_error"], stats["transient_ratio"] = _transient_error(win.per_period, z, K)
    stats["wall_time_s"] = time.perf_counter() - wall
    if drift_tol is not None and periods >= 2 and drift > drift_tol and significant:
        _raise_not_converged(drift, drift_tol, stats)
    _enforce_fit_accuracy(stats, K, periods, max_residual, mode)
    _enforce_periodic(stats, K, periods, max_transient, mode)
    slip = Slip() if slip_coef is None else Slip(A_y=slip_coef[0], B_y=slip_coef[1])
    return LimitCycle(
        coefficients=z,
        harmonics=K,
        torque=None if A_val is None else CosineTorque(A=A_val, Omega=Omega),
        slip=slip,
        params=None,
        stats=stats,
        Omega=Omega,
    )


@dataclass(frozen=True)
class _Window:
    """The fitted window of a record: its last ``periods`` whole periods."""

    t_start: float
    t_end: float
    periods: int
    phase: np.ndarray  # Omega t of the samples [rad]
    u_x: np.ndarray
    omega: np.ndarray
    u_y: np.ndarray | None
    per_period: np.ndarray  # the single-period fits (rows), for the drift check


def _windowed(
    layout: HarmonicLayout,
    t: np.ndarray,
    u_x: np.ndarray,
    omega: np.ndarray,
    u_y: np.ndarray | None,
    *,
    Omega: float,
    periods: int,
) -> _Window:
    """The fitted window of the record, its gaps checked."""
    T = 2.0 * math.pi / Omega
    t_start, t_end, eps, inside = _window(t, T, periods)
    ph = Omega * t[inside]
    ux_w, w_w = u_x[inside], omega[inside]
    uy_w = None if u_y is None else u_y[inside]
    _check_gaps(t, t_start, eps, T, layout.K)
    per_period = _per_period_fits(
        layout, t[inside], ph, ux_w, w_w, t_start=t_start, T=T, periods=periods, eps=eps
    )
    return _Window(
        t_start=t_start,
        t_end=t_end,
        periods=periods,
        phase=ph,
        u_x=ux_w,
        omega=w_w,
        u_y=uy_w,
        per_period=per_period,
    )


def _window(t: np.ndarray, T: float, periods: int):
    """``(t_start, t_end, eps, inside)`` of the last ``periods`` periods of ``t``."""
    t_end = t[-1]
    t_start = t_end - periods * T
    # a sample sitting on the window start (to round-off) is one period after another
    # sample on the window end: keep only one of the two so no phase is counted twice
    eps = 1e-9 * T
    return t_start, t_end, eps, t > t_start + eps


def _check_samples(t: np.ndarray, layout: HarmonicLayout) -> None:
    min_per_period = MIN_SAMPLES_PER_PERIOD_FACTOR * layout.size + 1
    if t.size < min_per_period:
        raise InsufficientDataError("t", f"{t.size} samples", f"at least {min_per_period}")


def _enforce_fit_accuracy(stats: dict, K: int, periods: int, max_residual: float, mode: str):
    """The fit's accuracy contract on ``stats["fit_residual"]``."""
    enforce_accuracy(
        f"limit-cycle fit (K={K}, {periods} periods)",
        stats["fit_residual"],
        max_residual,
        mode,
        hint="more harmonics, the right Omega (the record's forcing), or less noisy data",
    )


def _enforce_periodic(stats: dict, K: int, periods: int, max_transient: float, mode: str):
    """The fit's periodicity contract on ``stats["transient_error"]`` (NaN: unchecked)."""
    if math.isnan(stats["transient_error"]):
        return
    enforce_accuracy(
        f"limit-cycle fit (K={K}, {periods} periods): the record is not yet periodic "
        f"(single-period fits still converging, ratio {stats['transient_ratio']:.3g} per "
        "period)",
        stats["transient_error"],
        max_transient,
        mode,
        hint="fit the periods at the end of a longer record (the default periods= fits "
        "the last half)",
        warning=NotPeriodicWarning,
    )


def _raise_not_converged(drift: float, drift_tol: float, stats: dict) -> None:
    raise ConvergenceError(
        f"the record has not converged to a limit cycle: the fitted harmonics drift by "
        f"{drift:.3g} (relative) per period, above drift_tol={drift_tol:g}",
        status="not_converged",
        hint="use a longer record, fit fewer periods at its end, or raise drift_tol for noisy data",
        stats=stats,
    )


def _window_periods(t: np.ndarray, T: float, periods: int | None, drift_tol) -> int:
    """The whole periods to fit at the end of the record (default: half of them, 2 to 10)."""
    span = t[-1] - t[0]
    # whole periods available, tolerant to the round-off of a grid aligned with T
    n_whole = math.floor(span / T + 1e-9)
    if periods is None:
        if n_whole < 1:
            raise InsufficientDataError(
                "t",
                f"a record of {span:.6g} time units",
                f"at least one whole forcing period T={T:.6g}",
            )
        periods = min(10, max(2, n_whole // 2)) if n_whole >= 2 else 1
    else:
        periods = check_int("periods", periods, low=1)
        if periods > n_whole:
            raise InsufficientDataError(
                "periods",
                periods,
                f"<= {n_whole}, the whole periods of T={T:.6g} in the record",
            )
    if drift_tol is not None and periods < 2:
        # one period cannot show a trend: the drift check would silently be NaN
        raise InsufficientDataError(
            "periods",
            f"{periods} (of {n_whole} whole periods of T={T:.6g} in the record)",
            ">= 2 for the convergence check drift_tol; use a longer record, or pass "
            "drift_tol=None to fit one period unchecked",
        )
    return periods


def _check_gaps(t: np.ndarray, t_start: float, eps: float, T: float, K: int) -> None:
    """Reject a fitted window with a gap that leaves the highest harmonic undetermined."""
    # a gap longer than the Nyquist interval of the highest harmonic (2K Omega) leaves
    # that harmonic undetermined there, however many samples the rest of the period has
    t_win = t[t >= t_start - eps]
    gaps = np.diff(t_win)
    max_gap = T / (4 * K)
    if gaps.size and gaps.max() > max_gap:
        i = int(np.argmax(gaps))
        raise InsufficientDataError(
            "t",
            f"a gap of {gaps[i]:.6g} between t={t_win[i]:.6g} and t={t_win[i + 1]:.6g}",
            f"sampled without gaps longer than T/(4K) = {max_gap:.6g} in the fitted window "
            "(interpolate short gaps, or fit periods after the gap)",
        )


def _per_period_fits(
    layout: HarmonicLayout,
    t_in: np.ndarray,
    ph: np.ndarray,
    ux_w: np.ndarray,
    w_w: np.ndarray,
    *,
    t_start: float,
    T: float,
    periods: int,
    eps: float,
) -> np.ndarray:
    """The single-period fits of the window (rows), for the drift check."""
    K = layout.K
    min_per_period = MIN_SAMPLES_PER_PERIOD_FACTOR * layout.size + 1
    rows: list[np.ndarray] = []
    for p in range(periods):
        lo, hi = t_start + p * T, t_start + (p + 1) * T
        sel = (t_in > lo + eps) & (t_in <= hi + eps)
        n_sel = int(sel.sum())
        if n_sel < min_per_period:
            raise InsufficientDataError(
                "t",
                f"{n_sel} samples in period [{lo:.6g}, {hi:.6g}]",
                f"at least {min_per_period} samples per period for K={K} (a gap, or a "
                "sampling too sparse for the harmonics)",
            )
        zp, _, _, _ = _fit_window(layout, ph[sel], ux_w[sel], w_w[sel])
        rows.append(zp)
    per_period = np.array(rows)
    return per_period


def _fit_stats(
    win: _Window,
    ux_fit: np.ndarray,
    w_fit: np.ndarray,
    *,
    K: int,
    drift_tol: float | None,
) -> tuple[dict[str, Any], float, bool]:
    """The fit's statistics (see :func:`fit_limit_cycle`), the drift and its significance."""
    ux_w, w_w, per_period = win.u_x, win.omega, win.per_period

    def rms(v) -> float:
        # data near the float limit overflow here: an infinite residual fails the
        # accuracy contract, which says so; numpy's RuntimeWarning would only be noise
        with np.errstate(over="ignore", invalid="ignore"):
            return float(np.sqrt(np.mean(v**2)))

    scale_x, scale_w = max(rms(ux_w), 1e-300), max(rms(w_w), 1e-300)
    res_x = rms(ux_w - ux_fit) / scale_x
    res_w = rms(w_w - w_fit) / scale_w
    nx = 2 * K + 1
    drift, drift_stderr, drift_consecutive, significant = _drift(per_period, nx, scale_x, scale_w)
    stats = {
        "solver": "lstsq",
        "status": "converged",
        "periods": win.periods,
        "samples": int(ux_w.size),
        "t_start": float(win.t_start),
        "t_end": float(win.t_end),
        "fit_residual": max(res_x, res_w),
        "fit_residual_u_x": res_x,
        "fit_residual_omega": res_w,
        # a mean angular velocity is a transient of the heading (or an asymmetric robot):
        # the symmetric ansatz (14) has none, so it shows here and in fit_residual_omega
        "omega_mean_relative": float(abs(np.mean(w_w)) / scale_w),
        "drift": drift,
        "drift_stderr": drift_stderr,
        "drift_consecutive": drift_consecutive,
        "drift_tol": drift_tol,
        "per_period": per_period.tolist(),
    }
    return stats, drift, significant
