"""Surrogate identification (Sects. 3 and 5 of the paper): fit the limit cycle of a record,
then find the sleigh whose balance equations it satisfies, problem (39); tracked markers
to body velocities, eq. (21); the round trip, and markers to a surrogate in one call."""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import attach, names_from

if TYPE_CHECKING:  # the names for type checkers; at run time each loads on first use (the
    # settings and the fit without cvxpy: the registry of problem kinds names the settings)
    from .fit import (
        InsufficientDataError,
        fit_limit_cycle,
    )
    from .from_markers import (
        MarkerIdentification,
        identify_from_markers,
    )
    from .markers import (
        BodyVelocities,
        MarkerDataError,
        MarkerTrack,
        body_velocities_from_markers,
        load_marker_csv,
        synthetic_marker_track,
    )
    from .multi_gait import (
        LeaveOneOut,
        MultiGaitFit,
        identify_multi_gait,
        leave_one_out,
        leave_one_out_grid,
    )
    from .roundtrip import (
        RoundTrip,
        round_trip,
        settling_periods,
        simulate_from_rest,
        simulate_to_limit_cycle,
    )
    from .settings import (
        FitSettings,
        FromRestSettings,
        IdentifySettings,
        LeaveOneOutSettings,
        MultiGaitSettings,
    )
    from .surrogate import (
        SurrogateFit,
        equation_names,
        identify_surrogate,
    )

_LAZY = {
    **names_from(
        "swimopt.identify.fit",
        (
            "InsufficientDataError",
            "fit_limit_cycle",
        ),
    ),
    **names_from(
        "swimopt.identify.from_markers",
        (
            "MarkerIdentification",
            "identify_from_markers",
        ),
    ),
    **names_from(
        "swimopt.identify.markers",
        (
            "BodyVelocities",
            "MarkerDataError",
            "MarkerTrack",
            "body_velocities_from_markers",
            "load_marker_csv",
            "synthetic_marker_track",
        ),
    ),
    **names_from(
        "swimopt.identify.multi_gait",
        (
            "LeaveOneOut",
            "MultiGaitFit",
            "identify_multi_gait",
            "leave_one_out",
            "leave_one_out_grid",
        ),
    ),
    **names_from(
        "swimopt.identify.roundtrip",
        (
            "RoundTrip",
            "round_trip",
            "settling_periods",
            "simulate_from_rest",
            "simulate_to_limit_cycle",
        ),
    ),
    **names_from(
        "swimopt.identify.surrogate",
        (
            "SurrogateFit",
            "equation_names",
            "identify_surrogate",
        ),
    ),
    **names_from(
        "swimopt.identify.settings",
        (
            "FitSettings",
            "FromRestSettings",
            "IdentifySettings",
            "LeaveOneOutSettings",
            "MultiGaitSettings",
        ),
    ),
}
__getattr__, __dir__ = attach(__name__, globals(), _LAZY)

__all__ = [
    "BodyVelocities",
    "FitSettings",
    "FromRestSettings",
    "IdentifySettings",
    "InsufficientDataError",
    "LeaveOneOut",
    "LeaveOneOutSettings",
    "MarkerDataError",
    "MarkerIdentification",
    "MarkerTrack",
    "MultiGaitFit",
    "MultiGaitSettings",
    "RoundTrip",
    "SurrogateFit",
    "body_velocities_from_markers",
    "equation_names",
    "fit_limit_cycle",
    "identify_from_markers",
    "identify_multi_gait",
    "identify_surrogate",
    "leave_one_out",
    "leave_one_out_grid",
    "load_marker_csv",
    "round_trip",
    "settling_periods",
    "simulate_from_rest",
    "simulate_to_limit_cycle",
    "synthetic_marker_track",
]
