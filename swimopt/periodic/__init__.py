"""Periodic orbits of the forced sleigh: harmonic balance, mean speed, speed tracking,
collocation and Floquet stability, continuation and bifurcation of periodic orbits.

Stability maps live in :mod:`swimopt.periodic.stability_map` (its function of the same
name is exported at the top, ``swimopt.stability_map``, so the module stays reachable).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import attach, names_from

if TYPE_CHECKING:  # the names for type checkers; at run time each loads on first use
    from .arclength import CONTINUATION_PARAMETERS, ContinuationSettings
    from .balance import HarmonicLayout, balance_function, balance_matrix, mean_speed_function
    from .bifurcation import bifurcation_curve
    from .branch import BifurcationCurve, Branch, SpecialPoint
    from .collocation import CollocationSettings, PeriodicOrbit, periodic_orbit
    from .continuation import continuation, switch_branch
    from .continuation_study import (
        ContinuationStudy,
        ContinuationStudySettings,
        continuation_study,
    )
    from .floquet import (
        FloquetAnalysis,
        VariationalMonodromy,
        floquet_analysis,
        scipy_variational_monodromy,
        variational_monodromy,
    )
    from .grid import HarmonicBalanceGridSettings, harmonic_balance_grid
    from .harmonic_balance import HarmonicBalanceSettings, harmonic_balance
    from .hb_accuracy import hb_accuracy, orbit_distance
    from .limit_cycle import LimitCycle
    from .limit_cycle_study import LimitCycleStudy, LimitCycleStudySettings, limit_cycle_study
    from .multipliers import floquet_multipliers, multiplier_distance
    from .tracking import SpeedPeak, amplitude_for_speed, peak_speed

_LAZY = {
    **names_from(
        "swimopt.periodic.arclength",
        ("CONTINUATION_PARAMETERS", "ContinuationSettings"),
    ),
    **names_from(
        "swimopt.periodic.balance",
        ("HarmonicLayout", "balance_function", "balance_matrix", "mean_speed_function"),
    ),
    **names_from(
        "swimopt.periodic.bifurcation",
        ("bifurcation_curve",),
    ),
    **names_from(
        "swimopt.periodic.branch",
        ("BifurcationCurve", "Branch", "SpecialPoint"),
    ),
    **names_from(
        "swimopt.periodic.collocation",
        ("CollocationSettings", "PeriodicOrbit", "periodic_orbit"),
    ),
    **names_from(
        "swimopt.periodic.continuation",
        ("continuation", "switch_branch"),
    ),
    **names_from(
        "swimopt.periodic.continuation_study",
        ("ContinuationStudy", "ContinuationStudySettings", "continuation_study"),
    ),
    **names_from(
        "swimopt.periodic.floquet",
        (
            "FloquetAnalysis",
            "VariationalMonodromy",
            "floquet_analysis",
            "scipy_variational_monodromy",
            "variational_monodromy",
        ),
    ),
    **names_from(
        "swimopt.periodic.grid",
        ("HarmonicBalanceGridSettings", "harmonic_balance_grid"),
    ),
    **names_from(
        "swimopt.periodic.harmonic_balance",
        ("HarmonicBalanceSettings", "harmonic_balance"),
    ),
    **names_from(
        "swimopt.periodic.hb_accuracy",
        ("hb_accuracy", "orbit_distance"),
    ),
    **names_from(
        "swimopt.periodic.limit_cycle",
        ("LimitCycle",),
    ),
    **names_from(
        "swimopt.periodic.limit_cycle_study",
        ("LimitCycleStudy", "LimitCycleStudySettings", "limit_cycle_study"),
    ),
    **names_from(
        "swimopt.periodic.multipliers",
        ("floquet_multipliers", "multiplier_distance"),
    ),
    **names_from(
        "swimopt.periodic.tracking",
        ("SpeedPeak", "amplitude_for_speed", "peak_speed"),
    ),
}
__getattr__, __dir__ = attach(__name__, globals(), _LAZY)

__all__ = [
    "CONTINUATION_PARAMETERS",
    "BifurcationCurve",
    "Branch",
    "CollocationSettings",
    "ContinuationSettings",
    "ContinuationStudy",
    "ContinuationStudySettings",
    "FloquetAnalysis",
    "HarmonicBalanceGridSettings",
    "HarmonicBalanceSettings",
    "HarmonicLayout",
    "LimitCycle",
    "LimitCycleStudy",
    "LimitCycleStudySettings",
    "PeriodicOrbit",
    "SpecialPoint",
    "SpeedPeak",
    "VariationalMonodromy",
    "amplitude_for_speed",
    "balance_function",
    "balance_matrix",
    "bifurcation_curve",
    "continuation",
    "continuation_study",
    "floquet_analysis",
    "floquet_multipliers",
    "harmonic_balance",
    "harmonic_balance_grid",
    "hb_accuracy",
    "limit_cycle_study",
    "mean_speed_function",
    "multiplier_distance",
    "orbit_distance",
    "peak_speed",
    "periodic_orbit",
    "scipy_variational_monodromy",
    "switch_branch",
    "variational_monodromy",
]
