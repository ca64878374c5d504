"""Kind ``continuation``: a branch of periodic orbits in one parameter, its special points,
the turning branches born at its first branch point, and that point's curve in two
parameters drawn over the stability map's grid flags.

The branch is checkpointed into ``out_dir/checkpoint`` every ``checkpoint_every`` points;
with ``resume`` (the setting, or ``swimopt run FILE --resume``) it continues from there.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..._validation import check_bool, check_int, check_real
from ...errors import InvalidParameterError
from ...periodic.arclength import CONTINUATION_PARAMETERS, ContinuationSettings
from ...periodic.bifurcation import bifurcation_curve
from ...periodic.continuation import continuation, switch_branch
from ..io import write_json
from .base import Runner, RunOutput, pyplot, run_folder, save_figure

__all__ = ["KIND", "Settings", "run", "settings_from_table"]

KIND = "continuation"


def _pair(name: str, value) -> tuple[float, float]:
    value = tuple(value)
    if len(value) != 2:
        raise InvalidParameterError(name, value, "[low, high]")
    low, high = (check_real(f"{name}[{i}]", v) for i, v in enumerate(value))
    if not low < high:
        raise InvalidParameterError(name, value, "low < high")
    return low, high


@dataclass(frozen=True, kw_only=True)
class Settings:
    """Settings of a ``continuation`` problem.

    Parameters
    ----------
    parameter
        The continuation parameter (``A``, ``Omega``, ``c``, ``b``, ``m``, ``I``,
        ``alpha``, ``A_y``, ``B_y``, ``offset``), starting from the problem's value.
    bounds
        ``[low, high]`` of the parameter.
    direction
        +1 or -1: the sense of the parameter at the start.
    max_points, quick_max_points
        Most points on the branch (full run, ``--quick``).
    step, max_step
        First and largest step (branch metric).
    intervals, degree
        The collocation mesh (``intervals`` even).
    switch
        Follow both turning branches from the first branch point (BP).
    switch_bounds
        ``[low, high]`` of the parameter on the turning branches.
    second_parameter, second_bounds
        Continue the first BP in two parameters (empty: no curve).
    map_A, map_Omega
        The grid (``[low, high, points]``) of the stability map whose crossing flags the
        curve is drawn over (when the second parameter is ``Omega`` and the first ``A``).
    checkpoint_every
        Points between checkpoints of the branch.
    resume
        Continue from the checkpoint in ``out_dir/checkpoint``.
    """

    parameter: str = "A"
    bounds: tuple[float, float] = (0.01, 3.0)
    direction: int = -1
    max_points: int = 300
    quick_max_points: int = 80
    step: float = 0.02
    max_step: float = 0.05
    intervals: int = 40
    degree: int = 4
    switch: bool = True
    switch_bounds: tuple[float, float] = (0.005, 0.1)
    second_parameter: str = ""
    second_bounds: tuple[float, float] = (0.5, 2.0)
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
            v = tuple(getattr(self, name))
            if len(v) != 3:
                raise InvalidParameterError(name, v, "[low, high, points]")
            lo, hi = _pair(name, v[:2])
            set_(self, name, (lo, hi, check_int(f"{name}[2]", v[2], low=2, high=200)))
        if self.direction not in (1, -1) or isinstance(self.direction, bool):
            raise InvalidParameterError("direction", self.direction, "+1 or -1")
        for name in ("max_points", "quick_max_points"):
            set_(self, name, check_int(name, getattr(self, name), low=2, high=100_000))
        set_(self, "checkpoint_every", check_int("checkpoint_every", self.checkpoint_every, low=1))
        ContinuationSettings(step=self.step, max_step=self.max_step)  # validates both
        check_int("intervals", self.intervals, low=4, high=2000)
        check_int("degree", self.degree, low=1, high=9)
        check_bool("switch", self.switch)
        check_bool("resume", self.resume)


def _run(
    problem, out_dir: Path, *, quick: bool = False, progress: bool = True, resume: bool = False
) -> RunOutput:
    """Continue the problem's orbit, switch at its first BP, trace that BP's curve."""
    s: Settings = problem.settings
    out_dir = run_folder(problem, out_dir)
    steps = ContinuationSettings(step=s.step, max_step=s.max_step, max_points=s.max_points)
    branch = continuation(
        problem.sleigh,
        problem.forcing,
        s.parameter,
        s.bounds,
        slip=problem.slip,
        direction=s.direction,
        settings=steps,
        intervals=s.intervals,
        degree=s.degree,
        progress=progress,
        checkpoint=out_dir / ("checkpoint_quick" if quick else "checkpoint"),
        checkpoint_every=s.checkpoint_every,
        resume=resume or s.resume,
    )
    branch.save(out_dir, "branch")
    bps = branch.points_of("BP")
    turning = []
    if s.switch and bps:
        for d in (1, -1):
            t = switch_branch(
                branch,
                bps[0],
                direction=d,
                bounds=s.switch_bounds,
                settings=ContinuationSettings(max_points=steps.max_points),
            )
            t.save(out_dir, f"turning_{'plus' if d > 0 else 'minus'}")
            turning.append(t)
    curve = None
    if s.second_parameter and bps:
        curve = bifurcation_curve(
            branch, bps[0], s.second_parameter, s.second_bounds, max_points=30 if quick else 200
        )
        curve.save(out_dir, "bp_curve")
    figures = _figures(branch, turning, curve, problem, s, out_dir)
    summary = _summary(branch, turning, curve)
    write_json(out_dir / "summary.json", summary)
    return RunOutput(summary=summary, figures=figures, markdown=_markdown(summary))


def _figures(branch, turning, curve, problem, s: Settings, out_dir: Path) -> dict:
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    branch.plot(axes[0], y="mean_speed")
    branch.plot(axes[1], y="turning_rate")
    for t, color in zip(turning, ("C0", "C2"), strict=False):
        t.plot(axes[0], y="mean_speed", color=color)
        t.plot(axes[1], y="turning_rate", color=color)
    axes[0].set_title("mean speed (solid: stable, dashed: unstable)")
    axes[1].set_title("mean turning rate")
    figures = {"bifurcation_diagram": save_figure(fig, out_dir / "bifurcation_diagram.png")}
    if curve is not None:
        flags = None
        if curve.parameters == ("A", "Omega"):
            from ...periodic.stability_map import stability_map

            A = np.linspace(*s.map_A[:2], s.map_A[2])
            W = np.linspace(*s.map_Omega[:2], s.map_Omega[2])
            flags = stability_map(problem.sleigh, A, W, slip=problem.slip, progress=False)
        fig = curve.plot(flags=flags)
        fig.axes[0].set_title("stability boundary (BP curve) over the grid's flags")
        figures["bp_curve"] = save_figure(fig, out_dir / "bp_curve.png")
    return figures


def _summary(branch, turning, curve) -> dict:
    out = {"branch": branch.summary(), "turning": []}
    for t in turning:
        last = t.dataset.isel(point=-1)
        out["turning"].append(
            {
                "points": len(t),
                "status": t.status,
                "end": float(last.parameter),
                "turning_rate": float(last.turning_rate),
                "mean_speed": float(last.mean_speed),
                "radius": float(last.radius),
                "stable": bool(last.stable),
                "wall_time_s": t.wall_time_s,
            }
        )
    if curve is not None:
        out["bp_curve"] = {
            "points": len(curve),
            "status": curve.status,
            "parameters": list(curve.parameters),
            "first_range": [float(curve.first.min()), float(curve.first.max())],
            "second_range": [float(curve.second.min()), float(curve.second.max())],
        }
    return out


def _markdown(summary: dict) -> str:
    b = summary["branch"]
    lines = [
        f"Branch in {b['parameter']} over [{b['range'][0]:.6g}, {b['range'][1]:.6g}]: "
        f"{b['points']} points in {b['wall_time_s']:.2f} s ({b['status']}).",
    ]
    for sp in b["special_points"]:
        mu = ", ".join(f"{r:.10g}" for r in sp["multipliers_real"])
        lines.append(
            f"- {sp['kind']} at {sp['parameter']} = {sp['value']:.12g} "
            f"({sp['symmetry']}), multipliers {mu}"
        )
    for t in summary["turning"]:
        lines.append(
            f"- turning branch to {t['end']:.6g}: turning rate "
            f"{t['turning_rate']:.6g} rad/time, mean speed {t['mean_speed']:.6g}, "
            f"circle radius {t['radius']:.6g}, {'stable' if t['stable'] else 'unstable'}"
        )
    if "bp_curve" in summary:
        c = summary["bp_curve"]
        lines.append(
            f"- BP curve in ({', '.join(c['parameters'])}): {c['points']} points, "
            f"{c['parameters'][0]} in [{c['first_range'][0]:.6g}, "
            f"{c['first_range'][1]:.6g}] ({c['status']})"
        )
    return "\n".join(lines)


_Settings = Settings  # (the class attribute below shadows the name)


class ContinuationRunner(Runner):
    """Kind ``continuation``: its runner (the contract: :class:`~.base.Runner`)."""

    KIND = KIND
    Settings = Settings

    def quick(self, settings: _Settings) -> _Settings:
        """The ``--quick`` run's settings."""
        return dataclasses.replace(settings, max_points=settings.quick_max_points)

    def execute(
        self, problem, out_dir: Path, *, quick: bool, progress: bool, resume: bool
    ) -> RunOutput:
        return _run(problem, out_dir, quick=quick, progress=progress, resume=resume)


#: ``run(problem, out_dir, *, quick=False, progress=True)``: the quick variant applied
run = ContinuationRunner().run
settings_from_table = ContinuationRunner.settings_from_table
