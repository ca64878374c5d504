"""One integral gain for several plants: the law (19)-(20) that settles foil *and* surrogate.

Why
---
Fig. 13 applies one torque law to two plants, the foil and its surrogate sleigh, and asks that
both end near the target heading. They respond differently to a torque bias
(:mod:`swimopt.steering`): on the paper's foil the surrogate turns 1.6 times faster per unit
bias and lags by more than a period (an under-damped loop: it overshoots), while the foil has
no measurable lag but a gain that falls at small biases (a slow final creep). A ``K_I``
designed on either plant alone fails the other: on the surrogate (the paper's method) the foil
is still 2-4 degrees short 20 s after the turn; on the foil's response the surrogate overshoots
and rings for more than 20 s.

The design
----------
:func:`robust_integral_gain` scans ``K_I`` and, for every plant, predicts the settling time of
a ``step_deg`` step of the mean heading into the ``band_deg`` band:

- an identified steering response (:class:`~swimopt.steering.SteeringResponse`, e.g. the foil
  at two torque biases): the averaged heading model with the identified ``D`` and ``alpha``
  (:func:`swimopt.controllers.design.predicted_step_response`);
- the surrogate sleigh itself: a direct simulation (CVODES) of the step under the law, from
  its speed-tracking limit cycle, the period means of its heading.

It returns the gain with the shortest *worst-case* settling time over the plants (ties: the
shortest total), a minimax design over the identified spread of the plant.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ._settings import resolve_settings
from ._validation import check_array, check_int, check_positive, check_sequence
from .controllers import HeadingSchedule, IntegralHeading
from .controllers.design import predicted_step_response
from .controllers.robustness import turn_metrics_batch
from .errors import InvalidParameterError
from .periodic.limit_cycle import LimitCycle
from .sleigh import SleighParams, Slip, simulate
from .steering import SteeringResponse

if TYPE_CHECKING:  # annotations only: matplotlib is imported where a figure is drawn
    from matplotlib.figure import Figure

__all__ = [
    "RobustGainDesign",
    "RobustGainSettings",
    "robust_integral_gain",
    "sleigh_step_settling",
]


@dataclass(frozen=True)
class RobustGainDesign:
    """The minimax integral gain over several plants (:func:`robust_integral_gain`).

    Attributes
    ----------
    K_I
        The chosen gain [torque/(rad time)].
    plants
        The plants' names.
    settling_times
        Predicted settling time of each plant at ``K_I`` [time] (``inf``: not within the
        horizon).
    worst_settling_time
        Their maximum [time].
    gains, grid_settling
        The scanned gains and the settling times, shape ``(len(plants), len(gains))``.
    samples_per_period, step_deg, band_deg, horizon
        Design settings ([-], [deg], [deg], [time]).
    """

    K_I: float
    plants: tuple[str, ...]
    settling_times: dict[str, float]
    worst_settling_time: float
    gains: np.ndarray = field(repr=False)
    grid_settling: np.ndarray = field(repr=False)
    samples_per_period: int = 16
    step_deg: float = 90.0
    band_deg: float = 2.0
    horizon: float = 40.0

    def to_dict(self) -> dict:
        """The design as JSON-ready numbers (an unsettled plant's time is ``None``)."""

        def finite(x: float) -> float | None:
            return float(x) if math.isfinite(x) else None

        return {
            "K_I": self.K_I,
            "criterion": "minimax_settling",
            "plants": list(self.plants),
            "settling_times": {k: finite(v) for k, v in self.settling_times.items()},
            "worst_settling_time": finite(self.worst_settling_time),
            "samples_per_period": self.samples_per_period,
            "step_deg": self.step_deg,
            "band_deg": self.band_deg,
            "horizon": self.horizon,
        }

    def plot(self, ax=None) -> Figure:
        """Predicted settling time against ``K_I``, per plant and worst case; the figure."""
        import matplotlib.pyplot as plt

        if ax is None:
            fig, ax = plt.subplots(figsize=(6, 4))
        else:
            fig = ax.figure
        cap = 1.05 * self.horizon
        for name, row in zip(self.plants, self.grid_settling, strict=True):
            ax.semilogx(self.gains, np.minimum(row, cap), "-", lw=1, label=name)
        ax.semilogx(
            self.gains,
            np.minimum(self.grid_settling.max(axis=0), cap),
            "k-",
            lw=2,
            label="worst case",
        )
        ax.axvline(self.K_I, color="0.5", ls=":", lw=1)
        ax.set_xlabel("K_I")
        ax.set_ylabel(f"settling time into {self.band_deg:g} deg [s]")
        ax.set_title(f"minimax K_I = {self.K_I:.3g}")
        ax.legend(fontsize=8)
        return fig


@dataclass(frozen=True, kw_only=True)
class RobustGainSettings:
    """The step each plant is judged on, and the scanned gains (:func:`robust_integral_gain`,
    :func:`sleigh_step_settling`).

    Parameters
    ----------
    samples_per_period
        Samples per forcing period of the law (19), in [4, 512] (as
        :func:`~swimopt.controllers.design.integral_gain`'s).
    step_deg
        The heading step [deg], > 0.
    band_deg
        The settling band [deg], > 0 (:func:`swimopt.metrics.settling_time`).
    horizon
        How long after the step a plant may take to settle [time], > 0.
    gains
        The scanned ``K_I`` [torque/(rad time)], positive and finite; None: 41 gains,
        geometric, over ``[0.02, 2] D/T^2`` with the largest identified ``D``. Not used by
        :func:`sleigh_step_settling`.
    """

    samples_per_period: int = 16
    step_deg: float = 90.0
    band_deg: float = 2.0
    horizon: float = 40.0
    gains: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        N = check_int("samples_per_period", self.samples_per_period, low=4, high=512)
        set_(self, "samples_per_period", N)
        set_(self, "step_deg", check_positive("step_deg", self.step_deg))
        set_(self, "band_deg", check_positive("band_deg", self.band_deg))
        set_(self, "horizon", check_positive("horizon", self.horizon))
        if self.gains is not None:
            grid = check_array("gains", self.gains)
            if grid.ndim != 1 or grid.size == 0 or not np.all(np.isfinite(grid) & (grid > 0)):
                allowed = "a nonempty list of positive numbers"
                raise InvalidParameterError("gains", self.gains, allowed)
            set_(self, "gains", tuple(float(k) for k in grid))


def sleigh_step_settling(
    params: SleighParams,
    limit_cycle: LimitCycle,
    K_I: float,
    settings: RobustGainSettings | None = None,
    *,
    slip: Slip | None = None,
    **shorthand: Any,
) -> float:
    """Settling time [time] of a sleigh's mean heading after a heading step under the law (19).

    Simulated directly (CVODES) from the speed-tracking ``limit_cycle`` (mean heading 0), the
    step of ``settings.step_deg`` at the end of the second period; the settling time is
    measured on the period means of the heading: from the step until they stay within
    ``band_deg`` of the target (``inf`` when the last period is outside). ``settings``:
    :class:`RobustGainSettings` (its fields also as keywords, ``**shorthand``).
    """
    s = resolve_settings(RobustGainSettings, settings, shorthand, caller="sleigh_step_settling")
    if not isinstance(limit_cycle, LimitCycle) or limit_cycle.torque is None:  # None: an
        raise InvalidParameterError(  # AttributeError before
            "limit_cycle", limit_cycle, "a speed-tracking LimitCycle (with its torque)"
        )
    T = limit_cycle.period
    t_step = 2 * T
    schedule = HeadingSchedule.from_degrees([(0.0, 0.0), (t_step, s.step_deg)])
    ctrl = IntegralHeading(
        limit_cycle.torque, K_I=K_I, schedule=schedule, samples_per_period=s.samples_per_period
    )
    x0 = [
        float(limit_cycle.u_x(0.0)[0]),
        float(limit_cycle.omega(0.0)[0]),
        0.0,
        0.0,
        float(limit_cycle.heading_oscillation(0.0)[0]),
    ]
    n_periods = math.ceil(s.horizon / T)
    tr = simulate(
        params,
        ctrl,
        t_step + n_periods * T,
        slip=slip,
        x0=x0,
        points_per_period=max(64, s.samples_per_period),
    )
    pa = tr.period_averages()
    metrics = turn_metrics_batch(
        pa.t_end,
        pa.mean_heading,
        pa.mean_speed,
        target_deg=s.step_deg,
        t_switch=t_step,
        v_ref=limit_cycle.mean_speed,
        band_deg=s.band_deg,
    )
    return float(metrics["settling_time"][0])


def _check_plants(
    responses: object,
    surrogate: object,
    slip: object,
    names: Sequence[str] | None,
) -> tuple[list[SteeringResponse], tuple[str, ...]]:
    """The validated responses and the plants' names (responses first, then the surrogate)."""
    responses = check_sequence("responses", responses)  # None gave a TypeError
    if slip is not None and not isinstance(slip, Slip):  # "x" was accepted
        raise InvalidParameterError("slip", slip, "None or a swimopt Slip")
    for k, r in enumerate(responses):
        if not isinstance(r, SteeringResponse):
            raise InvalidParameterError(f"responses[{k}]", r, "a SteeringResponse")
    if surrogate is not None and not isinstance(surrogate, SleighParams):
        raise InvalidParameterError("surrogate", surrogate, "None or a SleighParams")
    n_plants = len(responses) + (surrogate is not None)
    if n_plants == 0:
        raise InvalidParameterError("responses", responses, "at least one plant")
    if names is None:
        names = [f"response {k}" for k in range(len(responses))]
        names += ["surrogate"] if surrogate is not None else []
    named = tuple(str(n) for n in names)
    if len(named) != n_plants:
        raise InvalidParameterError("names", named, f"{n_plants} names")
    return responses, named


def _settling_grid(
    limit_cycle: LimitCycle,
    responses: Sequence[SteeringResponse],
    grid: np.ndarray,
    s: RobustGainSettings,
    *,
    surrogate: SleighParams | None,
    slip: Slip | None,
) -> np.ndarray:
    """Predicted settling times, ``(plants, gains)``: the responses' averaged models, then
    the surrogate simulated (only where every response settles)."""
    times = np.empty((len(responses) + (surrogate is not None), grid.size))
    for j, K in enumerate(grid):
        for i, r in enumerate(responses):
            times[i, j] = predicted_step_response(
                limit_cycle,
                float(K),
                samples_per_period=s.samples_per_period,
                step_deg=s.step_deg,
                band_deg=s.band_deg,
                t_end=s.horizon,
                damping=r.damping,
                inertia=r.inertia,
                slow_mode=r.slow_mode,
            )["settling_time"]
        # a gain some identified plant does not settle with cannot be the minimax one
        if surrogate is not None and (not responses or np.isfinite(times[:-1, j]).all()):
            times[-1, j] = sleigh_step_settling(surrogate, limit_cycle, float(K), s, slip=slip)
        elif surrogate is not None:
            times[-1, j] = math.inf  # not simulated: another plant is already unsettled
    return times


def robust_integral_gain(
    limit_cycle: LimitCycle,
    responses: Sequence[SteeringResponse],
    settings: RobustGainSettings | None = None,
    *,
    surrogate: SleighParams | None = None,
    slip: Slip | None = None,
    names: Sequence[str] | None = None,
    **shorthand: Any,
) -> RobustGainDesign:
    """``K_I`` of the law (19) with the shortest worst-case settling time over several plants.

    Parameters
    ----------
    limit_cycle
        The surrogate's speed-tracking limit cycle of the maneuver (its torque, frequency,
        forward speed).
    responses
        Identified steering responses (:func:`swimopt.steering.identify_steering`) of the
        plants to be steered, each predicted by its averaged heading model.
    settings
        The step, the band, the horizon and the scanned gains (:class:`RobustGainSettings`).
    surrogate, slip
        The surrogate sleigh (and its slip), added as a plant simulated directly
        (:func:`sleigh_step_settling`); ``None`` leaves it out.
    names
        The plants' names, responses first, then ``"surrogate"`` (default ``"response k"``).
    **shorthand
        Fields of :class:`RobustGainSettings` (``samples_per_period=..., horizon=...``),
        replacing those of ``settings``.

    Returns
    -------
    RobustGainDesign
    """
    s = resolve_settings(RobustGainSettings, settings, shorthand, caller="robust_integral_gain")
    if not isinstance(limit_cycle, LimitCycle) or limit_cycle.torque is None:
        raise InvalidParameterError("limit_cycle", limit_cycle, "a speed-tracking LimitCycle")
    responses, names = _check_plants(responses, surrogate, slip, names)
    T = limit_cycle.period
    if s.gains is None:
        D = max([r.damping for r in responses] or [1.0])
        grid = np.geomspace(0.02, 2.0, 41) * D / T**2
    else:
        grid = np.array(s.gains, dtype=float)
    times = _settling_grid(limit_cycle, responses, grid, s, surrogate=surrogate, slip=slip)
    worst = times.max(axis=0)
    if not np.any(np.isfinite(worst)):
        raise InvalidParameterError(
            "horizon", s.horizon, "long enough for one gain to settle every plant (raise it)"
        )
    total = np.where(np.isfinite(times), times, 1e300).sum(axis=0)
    j = int(np.lexsort((total, worst))[0])
    return RobustGainDesign(
        K_I=float(grid[j]),
        plants=names,
        settling_times={n: float(times[i, j]) for i, n in enumerate(names)},
        worst_settling_time=float(worst[j]),
        gains=grid,
        grid_settling=times,
        samples_per_period=s.samples_per_period,
        step_deg=s.step_deg,
        band_deg=s.band_deg,
        horizon=s.horizon,
    )
