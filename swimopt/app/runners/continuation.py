"""Kind ``continuation``: a branch of periodic orbits in one parameter, its special points,
the turning branches born at its first branch point, and that point's curve in two
parameters drawn over the stability map's grid flags
(:func:`~swimopt.periodic.continuation_study.continuation_study`; this module writes its
files, figures and summary).

The branch is checkpointed into ``out_dir/checkpoints`` (``checkpoints_quick`` for
``--quick``) every ``checkpoint_every`` points; with ``resume`` (the setting, or
``swimopt run FILE --resume``) it continues from there.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from ..._checkpoint import DirectoryStore
from ...errors import InvalidParameterError
from ...periodic.branch import BifurcationCurve, Branch
from ...periodic.continuation_study import (
    ContinuationStudy,
    ContinuationStudySettings,
    continuation_study,
)
from ...sleigh.params import CosineTorque
from ..io import write_json
from .base import ProblemLike, Runner, RunOutput, pyplot, run_folder, save_figure

__all__ = ["KIND", "Settings", "run", "settings_from_table"]

KIND = "continuation"
#: the settings of the ``[continuation]`` table (documented on
#: :class:`~swimopt.periodic.continuation_study.ContinuationStudySettings`)
Settings = ContinuationStudySettings
#: the quick run's branch and curve lengths (at most)
QUICK_MAX_POINTS = 80
QUICK_CURVE_POINTS = 30


def _run(
    problem: ProblemLike, out_dir: Path, *, quick: bool, progress: bool, resume: bool
) -> RunOutput:
    """Compute the study, write its branches, figures and summary into ``out_dir``."""
    s: ContinuationStudySettings = problem.settings
    out_dir = run_folder(problem, out_dir)
    P, torque = problem.sleigh, problem.forcing
    if P is None or not isinstance(torque, CosineTorque):  # what NEEDS asked of the file
        raise InvalidParameterError("problem", problem.name, "[sleigh] and [forcing] with A")
    store = DirectoryStore(out_dir / ("checkpoints_quick" if quick else "checkpoints"))
    study = continuation_study(
        P,
        torque,
        s,
        slip=problem.slip,
        progress=progress,
        store=store,
        resume=resume,
    )
    study.branch.save(out_dir, "branch")
    for t, sign in zip(study.turning, ("plus", "minus"), strict=False):
        t.save(out_dir, f"turning_{sign}")
    if study.curve is not None:
        study.curve.save(out_dir, "bp_curve")
    figures = _figures(study, out_dir)
    summary = _summary(study.branch, study.turning, study.curve)
    write_json(out_dir / "summary.json", summary)
    return RunOutput(summary=summary, figures=figures, markdown=_markdown(summary))


def _figures(study: ContinuationStudy, out_dir: Path) -> dict[str, Path]:
    """The bifurcation diagram and (with a curve) the curve over the map's flags."""
    branch, turning, curve = study.branch, study.turning, study.curve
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
        fig = curve.plot(flags=study.flags)
        fig.axes[0].set_title("stability boundary (BP curve) over the grid's flags")
        figures["bp_curve"] = save_figure(fig, out_dir / "bp_curve.png")
    return figures


def _summary(
    branch: Branch, turning: tuple[Branch, ...], curve: BifurcationCurve | None
) -> dict[str, Any]:
    """The JSON-ready numbers of the study."""
    out: dict[str, Any] = {"branch": branch.summary(), "turning": []}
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


def _markdown(summary: dict[str, Any]) -> str:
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


class ContinuationRunner(Runner):
    """Kind ``continuation``: its runner (the contract: :class:`~.base.Runner`)."""

    KIND = KIND
    Settings = Settings

    def quick(self, settings: ContinuationStudySettings) -> ContinuationStudySettings:
        """The ``--quick`` run's settings: at most :data:`QUICK_MAX_POINTS` points per
        branch and :data:`QUICK_CURVE_POINTS` on the curve."""
        return dataclasses.replace(
            settings,
            max_points=min(settings.max_points, QUICK_MAX_POINTS),
            curve_points=min(settings.curve_points, QUICK_CURVE_POINTS),
        )

    def execute(
        self, problem: ProblemLike, out_dir: Path, *, quick: bool, progress: bool, resume: bool
    ) -> RunOutput:
        return _run(problem, out_dir, quick=quick, progress=progress, resume=resume)


#: ``run(problem, out_dir, *, quick=False, progress=True)``: the quick variant applied
run = ContinuationRunner().run
settings_from_table = ContinuationRunner.settings_from_table
