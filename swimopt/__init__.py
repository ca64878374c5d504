"""swimopt: optimal control and identification of swimming robots on limit cycles.

The public API, flat::

    import swimopt as so
    sleigh = so.SleighParams(m=1, b=1, c=0.5, I=1)
    lc = so.harmonic_balance(sleigh, so.CosineTorque(A=1, Omega=1))

Every name loads on first use (PEP 562, :mod:`swimopt._lazy`): ``import swimopt`` imports
no subpackage, so a script pays only for the modules behind the names it calls (measured
with ``python -X importtime`` and ``benchmarks/bench_cold_start.py``: scipy.integrate,
scipy.optimize and scipy.sparse alone cost about 0.5 s here, cvxpy more than the rest of
swimopt). ``__all__`` and ``dir(swimopt)`` list every name. The problem files, runners,
reports and the command line are the app layer, :mod:`swimopt.app`, which
``import swimopt`` does not load.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ._lazy import attach, names_from

if TYPE_CHECKING:  # the names for type checkers; at run time each loads on first use
    from .controllers import HeadingSchedule, IntegralHeading, OpenLoop
    from .controllers.comparison import turn_metrics, waypoint_schedule
    from .controllers.design import (
        IntegralGainDesign,
        IntegralGainSettings,
        TurnDesign,
        TurnDesignSettings,
        design_turn,
        integral_gain,
    )
    from .controllers.estimator import EstimatedMPC, SleighEKF
    from .controllers.export import ExportedController, build_shared, export_controller
    from .controllers.mpc import MPCController, MPCSettings, MPCStats, MPCWeights, NMPCSettings
    from .controllers.realtime import RealTimeMPC, RealTimeSettings, RTIStats
    from .controllers.robustness import (
        RobustnessResult,
        RobustnessSettings,
        draw_sleighs,
        turn_robustness,
    )
    from .controllers.saturation import TorqueLimit
    from .errors import (
        ConvergenceError,
        InfeasibleTargetError,
        InvalidParameterError,
        ProblemFileError,
        SimulationError,
        SwimoptError,
    )
    from .periodic import (
        BifurcationCurve,
        Branch,
        CollocationSettings,
        ContinuationSettings,
        FloquetAnalysis,
        HarmonicBalanceGridSettings,
        HarmonicBalanceSettings,
        HarmonicLayout,
        LimitCycle,
        PeriodicOrbit,
        SpecialPoint,
        SpeedPeak,
        VariationalMonodromy,
        amplitude_for_speed,
        balance_matrix,
        bifurcation_curve,
        continuation,
        floquet_analysis,
        floquet_multipliers,
        harmonic_balance,
        harmonic_balance_grid,
        hb_accuracy,
        orbit_distance,
        peak_speed,
        periodic_orbit,
        scipy_variational_monodromy,
        switch_branch,
        variational_monodromy,
    )
    from .periodic.stability_map import (
        StabilityMap,
        StabilityMapSettings,
        bifurcation_flags,
        stability_map,
    )
    from .sleigh import (
        BatchResult,
        CosineTorque,
        IntegralFeedback,
        PeriodAverages,
        SleighModel,
        SleighParams,
        Slip,
        Trajectory,
        simulate,
        simulate_batch,
        to_iosystem,
    )
    from .torque import Controller, PlantState, TorqueCommand

__version__ = "0.1.0"

# name -> module, every name loaded on first use (PEP 562, swimopt._lazy): ``import swimopt``
# alone imports no subpackage, so a script pays only for what it calls
_LAZY = {
    **names_from(
        "swimopt.controllers",
        ("HeadingSchedule", "IntegralHeading", "OpenLoop"),
    ),
    **names_from(
        "swimopt.controllers.comparison",
        ("turn_metrics", "waypoint_schedule"),
    ),
    **names_from(
        "swimopt.controllers.design",
        (
            "IntegralGainDesign",
            "IntegralGainSettings",
            "TurnDesign",
            "TurnDesignSettings",
            "design_turn",
            "integral_gain",
        ),
    ),
    **names_from(
        "swimopt.controllers.estimator",
        ("EstimatedMPC", "SleighEKF"),
    ),
    **names_from(
        "swimopt.controllers.export",
        ("ExportedController", "build_shared", "export_controller"),
    ),
    **names_from(
        "swimopt.controllers.mpc",
        ("MPCController", "MPCSettings", "MPCStats", "MPCWeights", "NMPCSettings"),
    ),
    **names_from(
        "swimopt.controllers.realtime",
        ("RealTimeMPC", "RealTimeSettings", "RTIStats"),
    ),
    **names_from(
        "swimopt.controllers.robustness",
        ("RobustnessResult", "RobustnessSettings", "draw_sleighs", "turn_robustness"),
    ),
    **names_from(
        "swimopt.controllers.saturation",
        ("TorqueLimit",),
    ),
    **names_from(
        "swimopt.errors",
        (
            "ConvergenceError",
            "InfeasibleTargetError",
            "InvalidParameterError",
            "ProblemFileError",
            "SimulationError",
            "SwimoptError",
        ),
    ),
    **names_from(
        "swimopt.periodic",
        (
            "BifurcationCurve",
            "Branch",
            "CollocationSettings",
            "ContinuationSettings",
            "FloquetAnalysis",
            "HarmonicBalanceGridSettings",
            "HarmonicBalanceSettings",
            "HarmonicLayout",
            "LimitCycle",
            "PeriodicOrbit",
            "SpecialPoint",
            "SpeedPeak",
            "VariationalMonodromy",
            "amplitude_for_speed",
            "balance_matrix",
            "bifurcation_curve",
            "continuation",
            "floquet_analysis",
            "floquet_multipliers",
            "harmonic_balance",
            "harmonic_balance_grid",
            "hb_accuracy",
            "orbit_distance",
            "peak_speed",
            "periodic_orbit",
            "scipy_variational_monodromy",
            "switch_branch",
            "variational_monodromy",
        ),
    ),
    **names_from(
        "swimopt.periodic.stability_map",
        ("StabilityMap", "StabilityMapSettings", "bifurcation_flags", "stability_map"),
    ),
    **names_from(
        "swimopt.sleigh",
        (
            "BatchResult",
            "CosineTorque",
            "IntegralFeedback",
            "PeriodAverages",
            "SleighModel",
            "SleighParams",
            "Slip",
            "Trajectory",
            "simulate",
            "simulate_batch",
            "to_iosystem",
        ),
    ),
    **names_from(
        "swimopt.torque",
        ("Controller", "PlantState", "TorqueCommand"),
    ),
}
# the identification (cvxpy), the foil pipeline built on it, the panel method, the steering
_HEAVY = {
    **dict.fromkeys(
        (
            "BodyVelocities",
            "InsufficientDataError",
            "MarkerDataError",
            "MarkerTrack",
            "RoundTrip",
            "SurrogateFit",
            "body_velocities_from_markers",
            "fit_limit_cycle",
            "identify_surrogate",
            "load_marker_csv",
            "round_trip",
            "synthetic_marker_track",
            "MarkerIdentification",
            "identify_from_markers",
            "LeaveOneOut",
            "MultiGaitFit",
            "identify_multi_gait",
            "leave_one_out",
            "FitSettings",
            "IdentifySettings",
            "LeaveOneOutSettings",
            "MultiGaitSettings",
            "leave_one_out_grid",
        ),
        "swimopt.identify",
    ),
    **dict.fromkeys(
        (
            "FoilIdentification",
            "FoilTurn",
            "FoilTurnSettings",
            "IdentifyFoilSettings",
            "identify_foil",
            "turn_foil",
        ),
        "swimopt.pipeline",
    ),
    **dict.fromkeys(
        (
            "Foil",
            "FoilRun",
            "PanelSolver",
            "joukowski_foil",
            "karman_trefftz_foil",
            "load_foil",
            "naca4",
            "simulate_prescribed",
            "solve_steady",
        ),
        "swimopt.foil",
    ),
    **dict.fromkeys(
        (
            "FoilRunSettings",
            "FreeSwimSettings",
            "FreeSwimmer",
            "FreeSwimRun",
            "JoukowskiSwimmer",
            "default_swimmer",
            "simulate_free",
            "swim_from_rest",
        ),
        "swimopt.foil.free_swimming",
    ),
    **dict.fromkeys(
        ("SteeringResponse", "SteeringSettings", "identify_steering", "steering_integral_gain"),
        "swimopt.steering",
    ),
    **dict.fromkeys(
        ("RobustGainDesign", "RobustGainSettings", "robust_integral_gain"), "swimopt.robust_gain"
    ),
}
_LAZY = {**_LAZY, **_HEAVY}
__getattr__, __dir__ = attach(__name__, globals(), _LAZY)


__all__ = [
    "BatchResult",
    "Controller",
    "ConvergenceError",
    "CosineTorque",
    "EstimatedMPC",
    "ExportedController",
    "FloquetAnalysis",
    "HarmonicBalanceGridSettings",
    "HarmonicBalanceSettings",
    "HarmonicLayout",
    "HeadingSchedule",
    "InfeasibleTargetError",
    "IntegralFeedback",
    "IntegralGainDesign",
    "IntegralGainSettings",
    "IntegralHeading",
    "InvalidParameterError",
    "LimitCycle",
    "MPCController",
    "MPCSettings",
    "MPCStats",
    "MPCWeights",
    "NMPCSettings",
    "OpenLoop",
    "PeriodAverages",
    "PeriodicOrbit",
    "BifurcationCurve",
    "Branch",
    "CollocationSettings",
    "ContinuationSettings",
    "SpecialPoint",
    "bifurcation_curve",
    "continuation",
    "switch_branch",
    "PlantState",
    "ProblemFileError",
    "RTIStats",
    "RealTimeMPC",
    "RealTimeSettings",
    "RobustnessResult",
    "RobustnessSettings",
    "SimulationError",
    "SleighEKF",
    "SleighModel",
    "SleighParams",
    "Slip",
    "SpeedPeak",
    "StabilityMap",
    "StabilityMapSettings",
    "SwimoptError",
    "TorqueCommand",
    "TorqueLimit",
    "Trajectory",
    "TurnDesign",
    "TurnDesignSettings",
    "VariationalMonodromy",
    "amplitude_for_speed",
    "balance_matrix",
    "bifurcation_flags",
    "build_shared",
    "design_turn",
    "draw_sleighs",
    "export_controller",
    "floquet_analysis",
    "floquet_multipliers",
    "harmonic_balance",
    "harmonic_balance_grid",
    "hb_accuracy",
    "integral_gain",
    "orbit_distance",
    "peak_speed",
    "periodic_orbit",
    "scipy_variational_monodromy",
    "simulate",
    "simulate_batch",
    "stability_map",
    "to_iosystem",
    "turn_metrics",
    "turn_robustness",
    "variational_monodromy",
    "waypoint_schedule",
    *_HEAVY,
]
