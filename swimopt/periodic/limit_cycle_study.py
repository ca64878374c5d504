"""The limit cycle of Fig. 2 (kind ``limit_cycle``): a long simulation from rest and the
harmonic-balance limit cycle (13)-(15) over it, one term and ``K`` terms.

Computed here (:func:`limit_cycle_study`); the runner
(:mod:`swimopt.app.runners.limit_cycle`) writes its files, figures and summary.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from .._settings import resolve_settings
from .._validation import check_bool, check_file_name, check_int
from ..errors import InvalidParameterError
from ..sleigh.params import CosineTorque, SleighParams, Slip, require
from .harmonic_balance import harmonic_balance
from .limit_cycle import LimitCycle

if TYPE_CHECKING:  # annotations only (the trajectory's module loads with the simulation)
    from ..sleigh.trajectory import Trajectory

__all__ = ["MAX_PERIODS", "LimitCycleStudy", "LimitCycleStudySettings", "limit_cycle_study"]

#: the most periods a limit-cycle study simulates (1e7 samples at 64 per period)
MAX_PERIODS = 150_000


@dataclass(frozen=True, kw_only=True)
class LimitCycleStudySettings:
    """Settings of a limit-cycle study (the ``[limit_cycle]`` table of a problem file).

    Parameters
    ----------
    periods
        Forcing periods simulated from rest, in ``[10, MAX_PERIODS]``.
    harmonics
        ``K`` of the accurate balance compared beside the one-term balance, >= 1.
    panels
        Figure labels of the portrait and the path (``["a", "b"]`` for Fig. 2a-b; plain
        names, they go into file names).
    figure
        Figure number in the paper, used in file names.
    """

    periods: int = 200
    harmonics: int = 5
    panels: tuple[str, str] = ("a", "b")
    figure: str = "2"

    def __post_init__(self) -> None:
        # bounded here, so that the error names this key (simulate's own bound, on the
        # samples, would name its t_final, a parameter the file does not have)
        periods = check_int("periods", self.periods, low=10, high=MAX_PERIODS)
        object.__setattr__(self, "periods", periods)
        object.__setattr__(self, "harmonics", check_int("harmonics", self.harmonics, low=1))
        if not isinstance(self.panels, list | tuple) or len(self.panels) != 2:
            raise InvalidParameterError("panels", self.panels, "two labels, e.g. ['a', 'b']")
        # both go into file names: plain names only, nothing that leaves the run's folder
        panels = tuple(check_file_name("panels", p) for p in self.panels)
        object.__setattr__(self, "panels", panels)
        check_file_name("figure", self.figure)


@dataclass(frozen=True)
class LimitCycleStudy:
    """The result of :func:`limit_cycle_study`.

    Attributes
    ----------
    settings
        What was computed.
    trajectory
        The simulation from rest over ``settings.periods`` periods.
    hb1, hbK
        The one-term balance (13)-(15) and the ``settings.harmonics``-term balance.
    """

    settings: LimitCycleStudySettings
    trajectory: Trajectory
    hb1: LimitCycle
    hbK: LimitCycle


def limit_cycle_study(
    params: SleighParams,
    torque: CosineTorque,
    settings: LimitCycleStudySettings | None = None,
    *,
    slip: Slip | None = None,
    progress: bool = True,
    **shorthand: Any,
) -> LimitCycleStudy:
    """Simulate the sleigh from rest under ``torque`` and solve its limit cycle by harmonic
    balance with one and with ``K`` harmonics (Fig. 2 of the paper).

    Parameters
    ----------
    params, torque
        The sleigh and its forcing ``A cos(Omega t)``.
    settings
        The study (:class:`LimitCycleStudySettings`; default its defaults).
    slip
        The prescribed slip (12), or None for ``u_y = 0``.
    progress
        The simulation's progress bar.
    **shorthand
        Fields of :class:`LimitCycleStudySettings` as keywords (``periods=120``).
    """
    from ..sleigh import simulate  # the integrators load with their first use

    s = resolve_settings(LimitCycleStudySettings, settings, shorthand, caller="limit_cycle_study")
    require("params", params, SleighParams)
    require("torque", torque, CosineTorque)
    check_bool("progress", progress)
    traj = simulate(params, torque, s.periods * torque.period, slip=slip, progress=progress)
    hb1 = harmonic_balance(params, torque, slip=slip, harmonics=1)
    hbK = harmonic_balance(params, torque, slip=slip, harmonics=s.harmonics, guess=hb1)
    return LimitCycleStudy(settings=s, trajectory=traj, hb1=hb1, hbK=hbK)
