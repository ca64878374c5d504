"""Time-domain metrics of a response, each defined once for the whole package.

Settling time
-------------
A sampled signal ``y(t_k)`` has *settled* into the band ``|y - target| <= band`` at the
first sample of its final run inside the band: the last entry into the band after which it
stays. :func:`settling_time` returns that sample's time minus ``t_start`` (the time of the
step, or of the switch of the reference), looking only at the samples strictly after
``t_start``:

* ``0`` when no sample after ``t_start`` is outside the band (settled at once);
* ``inf`` when the last sample is outside (not settled within the record); a NaN or
  infinite sample counts as outside (a diverged response has not settled);
* otherwise ``t[k + 1] - t_start``, ``k`` the last sample outside.

The callers differ only in the signal they pass, never in the rule:

* the heading controllers (:func:`~swimopt.controllers.comparison.turn_metrics`,
  :func:`~swimopt.controllers.robustness.turn_robustness`, the ``maneuver`` runner,
  :func:`~swimopt.robust_gain.sleigh_step_settling`) pass the per-period mean heading
  (:class:`~swimopt.sleigh.PeriodAverages`), each mean stamped with the *end* of its
  window ``[t_end - T, t_end]``, the time the mean is known: a mean heading settles at the
  end of the first period whose mean is inside for good;
* the optimal-turn comparisons (:func:`~swimopt.optimal.turn_tracking.settling_time`,
  :func:`~swimopt.optimal.turn_comparison.compare_turn`) pass the one-period sliding mean
  (:func:`sliding_period_mean`), also stamped with the end of its window;
* the averaged heading model (:func:`~swimopt.controllers.design.predicted_step_response`)
  passes the samples of its discrete step response.

A first-order step response ``1 - exp(-t / tau)`` sampled finely has the 2 % settling time
``tau ln 50`` (tests/test_metrics.py checks this and the sampled edge cases).
"""

from __future__ import annotations

import math

import numpy as np

from ._validation import check_array, check_int, check_positive, check_real
from .errors import InvalidParameterError

__all__ = ["lead_time", "settling_time", "sliding_period_mean"]

#: samples within this fraction of ``max(1, |t_start|)`` after ``t_start`` count as at
#: ``t_start`` (a period end computed as ``k T`` may exceed the switch ``k T`` by rounding)
_T_START_ROUNDING = 1e-9


def _signal(name: str, value: object) -> np.ndarray:
    """``value`` as a real float array, NaN and inf allowed (they count as outside)."""
    raw = np.asarray(value) if value is not None and not isinstance(value, str | bytes) else None
    if raw is None or raw.dtype.kind not in "biuf" or raw.ndim == 0:
        raise InvalidParameterError(
            name, type(value).__name__, "an array of real numbers (NaN counts as outside)"
        )
    return raw.astype(float)


def settling_time(
    t: object,
    y: object,
    *,
    target: float,
    band: float,
    t_start: float = 0.0,
) -> float | np.ndarray:
    """Time from ``t_start`` until ``y`` enters ``|y - target| <= band`` for good.

    The definition of the module docstring: the first sample of the final run inside the
    band, among the samples strictly after ``t_start``.

    Parameters
    ----------
    t
        Sample times [time], increasing along the last axis, shape ``(k,)`` or broadcastable
        to ``y``'s shape (e.g. ``(n, k)`` period ends of ``n`` runs); finite.
    y
        The signal, shape ``(k,)`` or ``(n, k)`` (``n`` signals, settled each along the last
        axis) [unit of ``target``]; NaN and inf count as outside the band.
    target
        The value settled to [unit of ``y``], finite.
    band
        Half-width of the band [unit of ``y``], > 0 (inclusive: ``|y - target| == band``
        is inside).
    t_start
        The time of the step [time], finite; samples at or before it are not looked at.

    Returns
    -------
    float or numpy.ndarray
        The settling time [time], ``>= 0``, ``inf`` when the last sample is outside; a float
        for a 1-D ``y``, else an array of shape ``y.shape[:-1]``.

    Raises
    ------
    InvalidParameterError
        For a non-real ``y``, non-finite ``t``, shapes that do not broadcast, a band <= 0, or
        no sample after ``t_start``.
    """
    sig = _signal("y", y)
    times = check_array("t", t)
    target = check_real("target", target)
    band = check_positive("band", band)
    t_start = check_real("t_start", t_start)
    try:
        times = np.broadcast_to(times, sig.shape)
    except ValueError:
        raise InvalidParameterError(
            "t", f"shape {times.shape}", f"broadcastable to {sig.shape}"
        ) from None
    after = times > t_start + _T_START_ROUNDING * max(1.0, abs(t_start))
    if not np.all(after.any(axis=-1)):
        raise InvalidParameterError("t", "no sample after t_start", f"samples after {t_start:g}")
    with np.errstate(invalid="ignore"):
        inside = np.abs(sig - target) <= band  # NaN: False, i.e. outside
    outside = after & ~inside
    k = sig.shape[-1]
    last = k - 1 - np.argmax(outside[..., ::-1], axis=-1)  # last sample outside
    entry = np.take_along_axis(times, np.minimum(last + 1, k - 1)[..., None], axis=-1)[..., 0]
    settle = np.where(outside.any(axis=-1), entry - t_start, 0.0)
    settle = np.where(outside[..., -1], math.inf, settle)
    return float(settle) if sig.ndim == 1 else settle


def sliding_period_mean(
    t: object, y: object, samples_per_period: int
) -> tuple[np.ndarray, np.ndarray]:
    """The one-period sliding mean of a uniformly sampled signal, stamped with its window's end.

    ``mean(t_j) = (1 / (t_j - t_{j-n})) int_{t_{j-n}}^{t_j} y dt`` (trapezoid rule), for
    ``j >= n = samples_per_period``: the mean heading of the paper's (18) taken over a sliding
    rather than a fixed window.

    Parameters
    ----------
    t, y
        Times [time] and the signal, 1-D, the same length, more than ``samples_per_period``
        samples, uniform in time, finite.
    samples_per_period
        Samples per period, >= 2.

    Returns
    -------
    tuple of numpy.ndarray
        The window ends ``t[n:]`` [time] and the means there [unit of ``y``].
    """
    times, sig = check_array("t", t, ndim=1), check_array("y", y, ndim=1)
    n = check_int("samples_per_period", samples_per_period, low=2)
    if times.shape != sig.shape or times.size <= n:
        raise InvalidParameterError(
            "t/y", (times.shape, sig.shape), f"equal shapes, more than {n} samples"
        )
    C = np.concatenate([[0.0], np.cumsum(0.5 * (sig[1:] + sig[:-1]) * np.diff(times))])
    return times[n:], (C[n:] - C[:-n]) / (times[n:] - times[:-n])


def lead_time(
    t: object,
    y: object,
    *,
    reference: float,
    band: float,
    t_start: float,
    since: float = -math.inf,
) -> float:
    """How long before ``t_start`` the signal first leaves ``|y - reference| <= band``.

    A controller with preview starts a maneuver before the reference switches at
    ``t_start``: the lead is ``t_start - t_k`` of the first sample outside the band of the
    old ``reference`` among the samples in ``(since, t_start]``; 0 when none is.

    Parameters
    ----------
    t, y
        Sample times [time] and the signal, 1-D, the same length; ``t`` finite, a NaN ``y``
        counts as outside.
    reference
        The value held before the switch [unit of ``y``], finite.
    band
        Half-width of the band [unit of ``y``], > 0.
    t_start
        The switch [time], finite.
    since
        Samples at or before it are not looked at [time] (``-inf``: none left out).

    Returns
    -------
    float
        The lead [time], >= 0.
    """
    sig = _signal("y", y)
    times = check_array("t", t, ndim=1)
    if sig.shape != times.shape:
        raise InvalidParameterError("t/y", (times.shape, sig.shape), "equal shapes")
    reference = check_real("reference", reference)
    band = check_positive("band", band)
    t_start = check_real("t_start", t_start)
    since = since if since == -math.inf else check_real("since", since)
    with np.errstate(invalid="ignore"):
        outside = ~(np.abs(sig - reference) <= band)
    left = np.nonzero((times > since) & (times <= t_start) & outside)[0]
    return float(t_start - times[left[0]]) if left.size else 0.0
