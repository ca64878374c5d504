"""A continuation study of a forced sleigh (kind ``continuation``): the branch of periodic
orbits in one parameter with its special points, the turning branches born at its first
branch point, and that point's curve in two parameters over the stability map's flags.

Computed here (:func:`continuation_study`); the runner
(:mod:`swimopt.app.runners.continuation`) writes its files, figures and summary.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .._checkpoint import CheckpointStore
from .._settings import resolve_settings
from .._validation import check_bool, check_int, check_real
from ..errors import InvalidParameterError
from ..sleigh.params import CosineTorque, SleighParams, Slip, require
from .arclength import CONTINUATION_PARAMETERS, ContinuationSettings
from .bifurcation import bifurcation_curve
from .branch import BifurcationCurve, Branch
from .continuation import continuation, switch_branch
from .stability_map import StabilityMap, stability_map

__all__ = ["ContinuationStudy", "ContinuationStudySettings", "continuation_study"]


def _pair(name: str, value: Any) -> tuple[float, float]:
    if not isinstance(value, list | tuple) or len(value) != 2:
        raise InvalidParameterError(name, value, "[low, high]")
    low, high = (check_real(f"{name}[{i}]", v) for i, v in enumerate(value))
    if not low < high:
        raise InvalidParameterError(name, value, "low < high")
    return low, high


def _grid(name: str, value: Any) -> tuple[float, float, int]:
    if not isinstance(value, list | tuple) or len(value) != 3:
        raise InvalidParameterError(name, value, "[low, high, points]")
    low, high = _pair(name, value[:2])
    return low, high, check_int(f"{name}[2]", value[2], low=2, high=200)


@dataclass(frozen=True, kw_only=True)
class ContinuationStudySettings:
    """Settings of a continuation study (the ``[continuation]`` table of a problem file).

    Parameters
    ----------
    parameter
        The continuation parameter (``A``, ``Omega``, ``c``, ``b``, ``m``, ``I``,
        ``alpha``, ``A_y``, ``B_y``, ``offset``), starting from the problem's value.
    bounds
        ``[low, high]`` of the parameter.
    direction
        +1 or -1: the sense of the parameter at the start.
    max_points
        Most points on the branch and on each turning branch, in [2, 100000].
    step, max_step
        First and largest step (branch metric), > 0 (as
        :class:`~swimopt.periodic.arclength.ContinuationSettings`).
    intervals, degree
        The collocation mesh (``intervals`` even, in [4, 2000]; ``degree`` in [1, 9]).
    switch
        Follow both turning branches from the first branch point (BP).
    switch_bounds
        ``[low, high]`` of the parameter on the turning branches.
    second_parameter, second_bounds
        Continue the first BP in two parameters (empty: no curve).
    curve_points
        Most points of that curve, in [2, 100000].
    map_A, map_Omega
        The grid (``[low, high, points]``, points in [2, 200]) of the stability map whose
        crossing flags the curve is drawn over (when the second parameter is ``Omega``
        and the first ``A``).
    checkpoint_every
        Points between checkpoints of the branch, >= 1.
    resume
        Continue from the branch's checkpoint (as ``swimopt run FILE --resume``).
    """

    parameter: str = "A"
    bounds: tuple[float, float] = (0.01, 3.0)
    direction: int = -1
    max_points: int = 300
    step: float = 0.02
    max_step: float = 0.05
    intervals: int = 40
    degree: int = 4
    switch: bool = True
    switch_bounds: tuple[float, float] = (0.005, 0.1)
    second_parameter: str = ""
    second_bounds: tuple[float, float] = (0.5, 2.0)
    curve_points: int = 200
    map_A: tuple[float, float, int] = (0.01, 0.1, 10)
    map_Omega: tuple[float, float, int] = (0.6, 1.8, 4)
    checkpoint_every: int = 25
    resume: bool = False

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if self.parameter not in CONTINUATION_PARAMETERS:
            raise InvalidParameterError(
                "parameter", self.parameter, f"one of {CONTINUATION_PARAMETERS}"
            )
        if self.second_parameter not in ("", *CONTINUATION_PARAMETERS) or (
            self.second_parameter == self.parameter
        ):
            raise InvalidParameterError(
                "second_parameter", self.second_parameter, "empty or another continuation parameter"
            )
        for name in ("bounds", "switch_bounds", "second_bounds"):
            set_(self, name, _pair(name, getattr(self, name)))
        for name in ("map_A", "map_Omega"):
            set_(self, name, _grid(name, getattr(self, name)))
        if self.direction not in (1, -1) or isinstance(self.direction, bool):
            raise InvalidParameterError("direction", self.direction, "+1 or -1")
        for name in ("max_points", "curve_points"):
            set_(self, name, check_int(name, getattr(self, name), low=2, high=100_000))
        self.continuation  # validates step, max_step, the mesh and checkpoint_every  # noqa: B018
        check_bool("switch", self.switch)
        check_bool("resume", self.resume)

    @property
    def continuation(self) -> ContinuationSettings:
        """The settings of the main branch (:func:`swimopt.continuation`)."""
        return ContinuationSettings(
            step=self.step,
            max_step=self.max_step,
            max_points=self.max_points,
            intervals=self.intervals,
            degree=self.degree,
            checkpoint_every=self.checkpoint_every,
        )


@dataclass(frozen=True)
class ContinuationStudy:
    """The result of :func:`continuation_study`.

    Attributes
    ----------
    settings
        What was computed.
    branch
        The branch in ``settings.parameter``.
    turning
        The turning branches from its first BP (``+`` then ``-``; empty without one, or
        without ``switch``).
    curve
        The first BP's curve in ``(parameter, second_parameter)``, or None.
    flags
        The stability map the curve is drawn over (for a curve in ``(A, Omega)``), or None.
    """

    settings: ContinuationStudySettings
    branch: Branch
    turning: tuple[Branch, ...]
    curve: BifurcationCurve | None
    flags: StabilityMap | None


def continuation_study(
    params: SleighParams,
    torque: CosineTorque,
    settings: ContinuationStudySettings | None = None,
    *,
    slip: Slip | None = None,
    progress: bool = False,
    store: CheckpointStore | None = None,
    resume: bool = False,
    **shorthand: Any,
) -> ContinuationStudy:
    """Continue the orbit of ``params`` under ``torque`` (and ``slip``) in one parameter,
    switch at its first branch point, trace that point in two parameters.

    Parameters
    ----------
    params, torque
        The sleigh and its forcing ``A cos(Omega t)`` at the start.
    settings
        The study (:class:`ContinuationStudySettings`; default its defaults).
    slip
        The prescribed slip (12), or None for ``u_y = 0``.
    progress
        A progress bar over the branch's points.
    store
        Where the branch keeps its checkpoint
        (:func:`~swimopt.periodic.continuation.continuation`), or None.
    resume
        Continue from the store's checkpoint (also when ``settings.resume``).
    **shorthand
        Fields of :class:`ContinuationStudySettings` as keywords.
    """
    s = resolve_settings(
        ContinuationStudySettings, settings, shorthand, caller="continuation_study"
    )
    require("params", params, SleighParams)
    require("torque", torque, CosineTorque)
    check_bool("resume", resume)
    branch = continuation(
        params,
        torque,
        s.parameter,
        s.bounds,
        s.continuation,
        slip=slip,
        direction=s.direction,
        progress=progress,
        store=store,
        resume=resume or s.resume,
    )
    bps = branch.points_of("BP")
    turning: list[Branch] = []
    if s.switch and bps:
        for d in (1, -1):
            switched = switch_branch(
                branch,
                bps[0],
                direction=d,
                bounds=s.switch_bounds,
                settings=ContinuationSettings(max_points=s.max_points),
            )
            turning.append(switched)
    curve = flags = None
    if s.second_parameter and bps:
        curve = bifurcation_curve(
            branch, bps[0], s.second_parameter, s.second_bounds, max_points=s.curve_points
        )
        if curve.parameters == ("A", "Omega"):
            A = np.linspace(*s.map_A[:2], s.map_A[2])
            W = np.linspace(*s.map_Omega[:2], s.map_Omega[2])
            flags = stability_map(params, A, W, slip=slip, progress=False)
    return ContinuationStudy(
        settings=s, branch=branch, turning=tuple(turning), curve=curve, flags=flags
    )
