"""The time-stepping loop shared by prescribed motion and free swimming.

Both drivers (:func:`~swimopt.foil.simulate.simulate_prescribed` and
:func:`~swimopt.foil.free_swimming.simulate_free`) step the panel method the same way:

* BLAS pinned to one thread for the whole loop (see :mod:`~swimopt.foil._blas`: a step makes
  dozens of small dense products, for which BLAS threads only cost);
* a tqdm progress bar (off unless asked for), resumable from a later step;
* the wake panel's first guess extrapolated from the last two steps (:class:`PanelExtrapolation`);
* the per-step values written into preallocated series (:class:`~swimopt.foil.record.SeriesRecord`).

What differs, the work of one step, is the ``step(k)`` callable that :func:`run_steps` calls.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from tqdm.auto import tqdm

from ..errors import InvalidParameterError
from ._blas import single_threaded_blas

__all__ = [
    "MAX_STEPS",
    "PanelExtrapolation",
    "check_steps",
    "extrapolation_weights",
    "periodic_extrapolation",
    "run_steps",
]

#: the most time steps of one foil run (prescribed or free swimming): its record holds
#: about 30 floats a step, and one step costs milliseconds (1e12 steps asked for 7 TiB:
#: MemoryError). Raise it (``swimopt.foil.stepping.MAX_STEPS = ...``) for a longer run.
MAX_STEPS = 10_000_000


def check_steps(n_steps: float, t_final: float, dt: float) -> None:
    """Raise :class:`InvalidParameterError` naming ``t_final`` if its ``n_steps`` steps of
    ``dt`` are more than :data:`MAX_STEPS`."""
    if n_steps > MAX_STEPS:
        raise InvalidParameterError(
            "t_final",
            t_final,
            f"<= {MAX_STEPS * dt:.6g} ({MAX_STEPS} steps of dt = {dt:.3g}; "
            "raise swimopt.foil.stepping.MAX_STEPS for more)",
        )


def run_steps(
    step: Callable[[int], bool],
    n_steps: int,
    *,
    start: int = 0,
    progress: bool = False,
    desc: str = "foil",
) -> int:
    """Call ``step(k)`` for ``k = start, ..., n_steps - 1`` (the step from ``t_k`` to
    ``t_{k+1}``) with BLAS on one thread and a progress bar.

    ``step`` returns True to stop after it (an interruption, e.g. ``stop_after``). Returns the
    number of steps done since ``t_0``: ``n_steps``, or less if stopped.
    """
    k = start
    with (
        single_threaded_blas(),
        tqdm(total=n_steps, initial=start, desc=desc, unit="step", disable=not progress) as bar,
    ):
        while k < n_steps:
            stop = step(k)
            k += 1
            bar.update(1)
            if stop:
                break
    return k


def extrapolation_weights(order: int) -> tuple[int, ...]:
    """Weights of the last ``order + 1`` values (newest first) in the polynomial extrapolation
    of degree ``order`` one step ahead: ``(2, -1)``, ``(3, -3, 1)``, ``(4, -6, 4, -1)``, ..."""
    return tuple((-1) ** j * math.comb(order + 1, j + 1) for j in range(order + 1))


class PanelExtrapolation:
    """First guess of the wake panel: the polynomial extrapolation of the last panels.

    ``order=1`` (linear, the last two panels) starts the wake-panel iteration of prescribed
    motion about one iteration closer than the last panel does (measured). The free swimmer's
    strong coupling uses ``order=4`` (the last five panels; the extrapolation error of a smooth
    history falls like ``(Omega dt)^(order + 1)``). Measured on a 10 s maneuver, the linear
    panel guess leaves a first Newton correction of about 5e-3 of ``U dt`` on the limit cycle,
    the quadratic one 1e-3 to 3e-3; the flow solves per step move little with the order alone (5.74,
    5.61, 5.67, 5.84 for orders 2 to 5, velocities and panel alike): the coupling's rate is set
    by its Jacobian (see ``free_swimming._Stepper``).

    With ``period`` (steps per forcing period) the guess is periodic instead, once
    ``period + order + 1`` panels exist (:func:`periodic_extrapolation`, degree ``order``),
    and the polynomial extrapolation of degree ``fallback_order`` (default ``order``) before.
    """

    def __init__(
        self,
        previous: complex = 0j,
        *,
        order: int = 1,
        history: tuple[complex, ...] = (),
        period: int | None = None,
        fallback_order: int | None = None,
    ) -> None:
        self.order = order
        # periodic prediction (see next) keeps one period and order + 1 panels more; before
        # that many exist, the polynomial extrapolation of degree fallback_order
        self.period = period
        self.fallback = order if fallback_order is None else fallback_order
        self.keep = max(order, self.fallback) if period is None else period + order + 1
        # the accepted panels, newest first (``previous`` alone for the linear order)
        self.history = [complex(h) for h in history] or ([complex(previous)] if previous else [])

    @property
    def previous(self) -> complex:
        """The last remembered panel (0 before any)."""
        return self.history[0] if self.history else 0j

    def next(self, current: complex, k: int) -> complex | None:
        """The guess for step ``k`` from the current (last accepted) panel, or ``None`` before
        two panels exist; remembers ``current`` for the next step."""
        guess = None
        hist = [complex(current), *self.history]
        N = self.period
        if N is not None and k > N + self.order and len(hist) > N + self.order:
            guess = periodic_extrapolation(hist, N, self.order)
        elif k >= 2 and len(hist) >= 2 and hist[1] != 0:
            n = min(self.fallback, len(hist) - 1, k - 1)
            weights = extrapolation_weights(n)
            guess = complex(sum(w * h for w, h in zip(weights, hist, strict=False)))
        self.history = hist[: self.keep]
        return guess


def periodic_extrapolation(history, period: int, order: int):
    """One step ahead of a nearly periodic sequence: the value one period earlier plus the
    polynomial extrapolation (degree ``order``) of the differences over a period,
    ``x_{k+1} ~ x_{k+1-N} + sum_j w_j (x_{k-j} - x_{k-j-N})``.

    ``history`` holds ``x_k, x_{k-1}, ...`` (newest first, at least ``period + order + 1``
    entries; numbers or arrays). On a limit cycle the difference over a period varies slowly,
    so this is far closer than extrapolating ``x`` itself: on the 30 s maneuver the first
    correction of the free swimmer's coupling fell from a median 4e-3 (quartic extrapolation,
    relative to the velocity scales) to 3e-5 with ``order=2`` (measured, issue 22).
    """
    w = extrapolation_weights(order)
    return history[period - 1] + sum(
        wj * (history[j] - history[j + period]) for j, wj in enumerate(w)
    )
