"""Surrogate identification (Sects. 3 and 5 of the paper): fit the limit cycle of a record,
then find the sleigh whose balance equations it satisfies, problem (39); tracked markers
to body velocities, eq. (21); the round trip, and markers to a surrogate in one call."""

from .fit import InsufficientDataError, fit_limit_cycle
from .from_markers import MarkerIdentification, identify_from_markers
from .markers import (
    BodyVelocities,
    MarkerDataError,
    MarkerTrack,
    body_velocities_from_markers,
    load_marker_csv,
    synthetic_marker_track,
)
from .multi_gait import LeaveOneOut, MultiGaitFit, identify_multi_gait, leave_one_out
from .roundtrip import RoundTrip, round_trip, settling_periods, simulate_to_limit_cycle
from .surrogate import SurrogateFit, equation_names, identify_surrogate

__all__ = [
    "BodyVelocities",
    "InsufficientDataError",
    "LeaveOneOut",
    "MarkerDataError",
    "MarkerIdentification",
    "MarkerTrack",
    "MultiGaitFit",
    "RoundTrip",
    "SurrogateFit",
    "body_velocities_from_markers",
    "equation_names",
    "fit_limit_cycle",
    "identify_from_markers",
    "identify_multi_gait",
    "identify_surrogate",
    "leave_one_out",
    "load_marker_csv",
    "round_trip",
    "settling_periods",
    "simulate_to_limit_cycle",
    "synthetic_marker_track",
]
