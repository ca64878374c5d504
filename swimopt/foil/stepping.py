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

from collections.abc import Callable

from tqdm.auto import tqdm

from ._blas import single_threaded_blas

__all__ = ["PanelExtrapolation", "run_steps"]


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


class PanelExtrapolation:
    """First guess of the wake panel: the linear extrapolation of the last two panels.

    It starts the wake-panel iteration (or the coupled iteration of the free swimmer) about one
    iteration closer than the last panel does (measured on prescribed motion).
    """

    def __init__(self, previous: complex = 0j) -> None:
        self.previous = complex(previous)

    def next(self, current: complex, k: int) -> complex | None:
        """The guess for step ``k`` from the current (last accepted) panel, or ``None`` before
        two panels exist; remembers ``current`` for the next step."""
        guess = 2 * current - self.previous if (k >= 2 and self.previous != 0) else None
        self.previous = complex(current)
        return guess
