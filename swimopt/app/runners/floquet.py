"""Kind ``floquet``: the Floquet analysis report of a periodic gait (collocation orbit,
multipliers and their cross-checks, the stability map over ``(A, Omega)``)."""

from __future__ import annotations

from pathlib import Path
from typing import ClassVar

from ...periodic.floquet_study import FloquetSettings, quick_settings
from ..reports.floquet import build_floquet_report, problem_settings
from .base import Comparison, ProblemLike, Runner, RunOutput

__all__ = ["KIND", "Settings", "run", "settings_from_table"]

KIND = "floquet"
#: the file of the full Floquet report in a run's folder
FULL_REPORT = "floquet_report.md"

#: the settings of the ``[floquet]`` table (documented on :class:`FloquetSettings`)
Settings = FloquetSettings


def _run(problem: ProblemLike, out_dir: Path, *, quick: bool, progress: bool) -> RunOutput:
    """Write the Floquet report into ``out_dir`` and return its summary and comparisons
    (the problem's settings already the quick run's with ``quick``, which only labels).

    ``[paper]`` keys used: ``u0`` (mean ``u_x`` with ``u_y = 0``) and ``u0_slip``
    (with the problem's slip), compared with the collocation orbit's mean ``u_x``.
    """
    # report.md of the folder is the run's section (swimopt.app.run): the full Floquet
    # report goes beside it
    settings = problem_settings(problem)
    out = build_floquet_report(
        problem, out_dir, settings, quick=quick, progress=progress, report_name=FULL_REPORT
    )
    summary = out["summary"]
    comparisons = []
    if "u0" in problem.paper:
        comparisons.append(
            Comparison(
                "Fig. 2: mean u_x (u_0), u_y = 0",
                problem.paper["u0"],
                out["orbit"].u_c,
                "collocation orbit",
            )
        )
    if "u0_slip" in problem.paper and out["orbit_slip"] is not None:
        comparisons.append(
            Comparison(
                "Fig. 2: mean u_x (u_0), with slip",
                problem.paper["u0_slip"],
                out["orbit_slip"].u_c,
                "collocation orbit",
            )
        )
    m = summary["map"]
    md = (
        f"Collocation orbit: u_c = {summary['u_c']:.7f}, multipliers "
        + ", ".join(
            f"{z[0]:.6g}" + (f"{z[1]:+.3g}i" if abs(z[1]) > 1e-12 else "")
            for z in summary["multipliers"]
        )
        + f" (spectral radius {summary['spectral_radius']:.6f}, "
        f"{'stable' if summary['is_stable'] else 'unstable'}); CVODES cross-check "
        f"{summary['crosscheck_difference']:.1e}, mesh doubling "
        f"{summary['refinement_change']:.1e}. "
        f"Stability map: {m['converged']}/{m['points']} points converged, "
        f"{m['unstable_points']} unstable, max spectral radius {m['max_spectral_radius']:.6f}; "
        f"fold/period-doubling/torus flags {m['fold_points']}/{m['period_doubling_points']}/"
        f"{m['torus_points']}. Full report: `{FULL_REPORT}` in this folder."
    )
    figures = {f"floquet_{k}": v for k, v in out["figures"].items()}
    return RunOutput(summary=summary, figures=figures, comparisons=comparisons, markdown=md)


class FloquetRunner(Runner):
    """Kind ``floquet``: its runner (the contract: :class:`~.base.Runner`)."""

    KIND = KIND
    Settings = Settings
    PAPER_KEYS: ClassVar[dict[str, str]] = {"u0": "finite", "u0_slip": "finite"}

    def quick(self, settings: FloquetSettings) -> FloquetSettings:
        """The ``--quick`` run's settings
        (:func:`~swimopt.periodic.floquet_study.quick_settings`)."""
        return quick_settings(settings)

    def execute(
        self, problem: ProblemLike, out_dir: Path, *, quick: bool, progress: bool, resume: bool
    ) -> RunOutput:
        return _run(problem, out_dir, quick=quick, progress=progress)


#: ``run(problem, out_dir, *, quick=False, progress=True)``: the quick variant applied
run = FloquetRunner().run
settings_from_table = FloquetRunner.settings_from_table
