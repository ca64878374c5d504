"""The optimal turn closed loop: its torque as feedforward, the integral law about its plan.

An :class:`~swimopt.optimal.turn.OptimalTurn` is an open-loop plan computed on a model (a
surrogate sleigh); played open loop on another plant (the panel-method foil) it turns by
what that plant's steering response gives, not by the planned angle (the foil turns
0.435 rad/s per N m of torque offset where its surrogate turns 0.683, ratio 0.64,
:mod:`swimopt.steering`). :func:`tracked_turn` closes the loop around the plan:

    tau(t) = a_k cos(Omega t) + s u_k  -  K_I int_{t-T}^{t} (theta(s') - theta_p(s')) ds',

the plan's amplitude ``a_k`` and offset ``u_k`` on sample interval ``k`` (the offset
optionally scaled by ``s``, e.g. by the ratio of the model's steering gain to the plant's),
plus the integral law (19) acting on the heading error about the *planned* heading
``theta_p`` (the model's heading under the plan, which ends at the turned cruise), all
saturated at the plan's ``|tau| <= tau_max`` (:class:`~swimopt.controllers.saturation.TorqueLimit`).
Before and after the maneuver the plan is the cruise cosine, so the law is then the
integral law (19)-(20) itself, holding the old and the new heading.

:class:`FoilTurnCheck` holds the numbers of the foil check that plays a surrogate's plan on
the foil (``studies/optimal_gaits.py``; the ``[foil_check]`` table of a ``turn_optimal``
problem file).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._settings import resolve_settings
from .._validation import check_array, check_int, check_positive, check_real
from ..controllers.heading import HeadingSchedule, IntegralHeading
from ..controllers.saturation import TorqueLimit
from ..errors import InvalidParameterError
from ..metrics import settling_time as _settling_time
from ..metrics import sliding_period_mean
from ..sleigh.params import CosineTorque, require
from ..sleigh.simulate import simulate
from ..torque import PlantState, TorqueCommand
from .turn import OptimalTurn, TurnPlayer

__all__ = [
    "FoilTurnCheck",
    "PlanFeedback",
    "TrackedTurnSettings",
    "planned_heading",
    "settling_time",
    "tracked_turn",
]


@dataclass(frozen=True, kw_only=True)
class FoilTurnCheck:
    """The foil check of a turn plan (``studies/optimal_gaits.py``): the foil's surrogate's
    optimal turn played on the foil open loop and closed loop (:func:`tracked_turn`), beside
    the integral law (19)-(20) alone, both laws with ``K_I`` designed on the foil's steering
    response (:mod:`swimopt.steering`), the limit ``|tau| <=`` the foil's ``A``.

    Parameters
    ----------
    cruise_periods
        Periods of cruise from rest before the turn, >= 4 (default 10).
    after_periods
        Periods simulated after the turn starts, >= 4 (default 20).
    steering_offset
        Torque offset of the foil's steering experiment, whose identified response gives
        ``K_I`` of both laws [N m per metre of span], > 0 (default 0.5).
    """

    cruise_periods: int = 10
    after_periods: int = 20
    steering_offset: float = 0.5

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "cruise_periods", check_int("cruise_periods", self.cruise_periods, low=4))
        set_(self, "after_periods", check_int("after_periods", self.after_periods, low=4))
        set_(self, "steering_offset", check_positive("steering_offset", self.steering_offset))


def planned_heading(turn: OptimalTurn, t_start: float, t_final: float) -> HeadingSchedule:
    """The model's heading under the plan, sampled at the turn's sample times (a schedule).

    The model (the turn's sleigh and slip) starts on its cruise limit cycle at
    ``t_start - (whole periods)`` with mean heading 0 and plays
    ``turn.controller(t_start)`` up to ``t_final``; the schedule holds the heading
    ``theta_p(t_k)`` of each sample time ``t_k = k T / n_s`` from half a sample before it,
    so that a feedback law sampled at ``t_k`` reads exactly ``theta_p(t_k)``.

    Parameters
    ----------
    turn
        The optimal turn.
    t_start
        When the maneuver starts [time], a whole number (>= 0) of periods.
    t_final
        End of the schedule [time], > t_start.
    """
    require("turn", turn, OptimalTurn)
    T = turn.period
    t_start = check_real("t_start", t_start, low=0.0)
    n0 = round(t_start / T)
    if abs(n0 * T - t_start) > 1e-9 * max(T, t_start):
        raise InvalidParameterError("t_start", t_start, f"a whole number of periods T = {T:.6g}")
    t_final = check_real("t_final", t_final, low=t_start, low_open=True)
    n_s = turn.samples_per_period
    h = T / n_s
    # the model runs from t = 0 on its cruise cycle (the cycle's phase at t = 0 is that of
    # the cosine, the plan's phase too); whole periods before t_start change nothing
    n_out = math.ceil(t_final / h - 1e-9) + 1
    tr = simulate(
        turn.params,
        turn.controller(t_start),
        n_out * h,
        slip=turn.slip,
        x0=turn.cruise_state,
        points_per_period=n_s,
    )
    theta = np.asarray(tr.theta)[:n_out]
    times = (0.0, *((np.arange(1, n_out) - 0.5) * h))
    return HeadingSchedule(times=times, headings=tuple(float(x) for x in theta))


class PlanFeedback:
    """Feedforward plan plus feedback: the sum of two sampled torque laws.

    ``command = feedforward.command + feedback.command`` (amplitudes and offsets add), the
    feedforward's offset scaled by ``offset_scale``. Both laws are sampled at the same
    times (the feedforward's ``sample_time`` must equal the feedback's).

    Parameters
    ----------
    feedforward
        The plan (:class:`~swimopt.optimal.turn.TurnPlayer`).
    feedback
        A feedback law speaking :class:`swimopt.torque.Controller` (an
        :class:`~swimopt.controllers.IntegralHeading` with zero amplitude: its offset only).
    offset_scale
        Factor on the plan's offsets ``u_k`` (> 0).
    """

    def __init__(
        self, feedforward: TurnPlayer, feedback: Any, *, offset_scale: float = 1.0
    ) -> None:
        require("feedforward", feedforward, TurnPlayer)
        ts = getattr(feedback, "sample_time", None)
        if ts is None or abs(ts - feedforward.sample_time) > 1e-12 * feedforward.sample_time:
            raise InvalidParameterError(
                "feedback.sample_time", ts, f"the plan's {feedforward.sample_time:.6g}"
            )
        self.feedforward = feedforward
        self.feedback = feedback
        self.offset_scale = check_positive("offset_scale", offset_scale)
        self.Omega = feedforward.Omega
        self.sample_time = feedforward.sample_time

    def reset(self) -> None:
        self.feedforward.reset()
        self.feedback.reset()

    def command(self, state: PlantState) -> TorqueCommand:
        ff = self.feedforward.command(state)
        fb = self.feedback.command(state)
        return TorqueCommand(
            ff.amplitude + fb.amplitude, self.Omega, self.offset_scale * ff.offset + fb.offset
        )

    def __repr__(self) -> str:
        return (
            f"PlanFeedback({self.feedforward!r}, {self.feedback!r}, "
            f"offset_scale={self.offset_scale:.6g})"
        )


@dataclass(frozen=True, kw_only=True)
class TrackedTurnSettings:
    """The settings of :func:`tracked_turn`.

    Parameters
    ----------
    K_I
        Gain of the integral law (19) on the error about the planned heading
        [torque/(rad time)], >= 0 (0: the plan open loop, saturated).
    offset_scale
        Factor on the plan's offsets (e.g. the model's steering gain over the plant's), > 0
        (default 1).
    subdivisions
        Of the saturation (:class:`~swimopt.controllers.saturation.TorqueLimit`), in [1, 64]
        (default 2): its sample time is ``T / (n_s subdivisions)``, which a foil must resolve
        with whole time steps.
    """

    K_I: float
    offset_scale: float = 1.0
    subdivisions: int = 2

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "K_I", check_real("K_I", self.K_I, low=0.0))
        set_(self, "offset_scale", check_positive("offset_scale", self.offset_scale))
        set_(self, "subdivisions", check_int("subdivisions", self.subdivisions, low=1, high=64))


def tracked_turn(
    turn: OptimalTurn,
    settings: TrackedTurnSettings | None = None,
    *,
    t_start: float,
    t_final: float,
    **shorthand: Any,
) -> TorqueLimit:
    """The optimal turn closed loop (see the module's docstring), saturated at its limit.

    Parameters
    ----------
    turn
        The plan (computed on the model).
    settings
        The law's :class:`TrackedTurnSettings` (``K_I``, ``offset_scale``, ``subdivisions``).
    t_start
        When the maneuver starts [time], a whole number of periods.
    t_final
        The end of the run the controller is for [time] (the plan is sampled up to it).
    **shorthand
        Fields of :class:`TrackedTurnSettings` as keywords, replacing those of ``settings``
        (``tracked_turn(turn, t_start=t0, t_final=tf, K_I=0.5)``).

    Returns
    -------
    TorqueLimit
        ``|tau| <= turn.tau_max`` around :class:`PlanFeedback`.
    """
    s = resolve_settings(TrackedTurnSettings, settings, shorthand, caller="tracked_turn")
    require("turn", turn, OptimalTurn)
    schedule = planned_heading(turn, t_start, t_final)
    feedback = IntegralHeading(
        CosineTorque(A=0.0, Omega=turn.Omega),
        K_I=s.K_I,
        schedule=schedule,
        samples_per_period=turn.samples_per_period,
    )
    law = PlanFeedback(turn.controller(t_start), feedback, offset_scale=s.offset_scale)
    return TorqueLimit(law, turn.tau_max, subdivisions=s.subdivisions)


def settling_time(
    t: Any,
    theta: Any,
    *,
    samples_per_period: int,
    t_switch: float,
    target: float,
    band_deg: float = 2.0,
) -> float:
    """When the one-period sliding mean of the heading enters the band for good.

    :func:`swimopt.metrics.settling_time` of the sliding mean
    (:func:`swimopt.metrics.sliding_period_mean`), as in
    :func:`~swimopt.optimal.turn_comparison.compare_turn`, for any record sampled uniformly
    with ``samples_per_period`` samples per period (a sleigh's
    :class:`~swimopt.sleigh.Trajectory` or a foil's run).

    Parameters
    ----------
    t, theta
        Times [time] and headings [rad], uniform in time.
    samples_per_period
        Samples per period.
    t_switch
        When the reference switched [time].
    target
        The new heading [rad].
    band_deg
        The band [deg], > 0.

    Returns
    -------
    float
        Time from the switch [time]; ``inf`` if the mean is outside the band at the end.
    """
    t, th = check_array("t", t), check_array("theta", theta)
    n = check_int("samples_per_period", samples_per_period, low=2)
    band_deg = check_positive("band_deg", band_deg)
    t_switch = check_real("t_switch", t_switch)
    if t.shape != th.shape or t.size <= n:
        raise InvalidParameterError("t/theta", (t.shape, th.shape), f"equal, > {n} samples")
    tm, mean = sliding_period_mean(t, th, n)
    # the one definition (swimopt.metrics), on the sliding mean in degrees; the sample at
    # the switch itself is the mean of the period before it, not looked at
    settle = _settling_time(
        tm, np.degrees(mean), target=math.degrees(target), band=band_deg, t_start=t_switch
    )
    return float(settle)
