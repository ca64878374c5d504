"""A Floquet study of a forced sleigh: what the Floquet report (``swimopt report floquet``,
kind ``floquet``) shows, computed here and rendered by :mod:`swimopt.app.reports.floquet`.

* the collocation orbit with ``u_y = 0`` and with the slip, their Floquet multipliers, the
  heading-extended orbit, and ``K``-harmonic balance against the orbit;
* the stability map over ``(A, Omega)`` (:func:`~swimopt.periodic.stability_map.stability_map`);
* a mesh-refinement study (Legendre and Radau: the error at the mesh points and of the
  multipliers against a high-order reference, the observed slopes);
* a cross-check table: collocation multipliers against CVODES and scipy (DOP853) integrations
  of the variational equations and Liouville's formula, on homogeneous and affine sets;
* the continuation of the orbit in ``A`` and the turning branch born at its first branch point
  (:func:`compute_bifurcations`).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._checkpoint import CheckpointStore
from .._settings import resolve_settings
from .._validation import check_bool, check_int, check_positive, check_real
from ..errors import InvalidParameterError
from ..sleigh.params import CosineTorque, SleighParams, Slip, require
from .arclength import ContinuationSettings
from .collocation import CollocationSettings, periodic_orbit
from .continuation import continuation, switch_branch
from .floquet import (
    floquet_analysis,
    multiplier_distance,
    scipy_variational_monodromy,
    variational_monodromy,
)
from .harmonic_balance import harmonic_balance
from .hb_accuracy import hb_accuracy
from .stability_map import StabilityMap, StabilityMapSettings, stability_map

__all__ = [
    "FloquetSettings",
    "FloquetStudy",
    "NominalOrbits",
    "compute_bifurcations",
    "floquet_study",
    "quick_settings",
]


@dataclass(frozen=True, kw_only=True)
class FloquetSettings:
    """Settings of a Floquet analysis (the ``[floquet]`` table of a problem file).

    Parameters
    ----------
    A_range
        ``[A_min, A_max]`` of the stability map [torque].
    Omega_range
        ``[Omega_min, Omega_max]`` of the map [rad/time], > 0.
    grid
        Points per axis of the map, in [2, 400] (``grid x grid`` points).
    intervals, degree, scheme
        The collocation mesh of the orbits and the map (the property ``collocation``).
    refinement_degree
        ``d`` of the mesh-refinement study, in [1, 6] (low, so that the error is
        visible above round-off over the refined meshes).
    refinement_intervals
        The meshes ``N`` of the refinement study (increasing, each in [4, 2000]).
    crosscheck_sets
        Parameter sets in the cross-check table, in [2, 40].
    hb_harmonics
        The ``K`` of the harmonic-balance accuracy table, each in [1, 40].
    map_slip
        Also map with the problem's ``[slip]`` (if it has one).
    continuation
        Add the continuation: the branch in ``A`` with its special points and the turning
        branch (:func:`compute_bifurcations`; the report's section:
        :mod:`swimopt.app.reports.bifurcations`).
    continuation_points
        Most points of each branch of the continuation, in [2, 100000].

    Notes
    -----
    The quick run's settings are :func:`quick_settings` of these.
    """

    A_range: tuple[float, float] = (0.1, 5.0)
    Omega_range: tuple[float, float] = (0.2, 5.0)
    grid: int = 50
    intervals: int = 40
    degree: int = 4
    scheme: str = "legendre"
    refinement_degree: int = 2
    refinement_intervals: tuple[int, ...] = (8, 16, 32, 64, 128)
    crosscheck_sets: int = 10
    hb_harmonics: tuple[int, ...] = (1, 5, 10)
    map_slip: bool = True
    continuation: bool = True
    continuation_points: int = 300

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "A_range", _range("A_range", self.A_range, positive=False))
        set_(self, "Omega_range", _range("Omega_range", self.Omega_range, positive=True))
        set_(self, "grid", check_int("grid", self.grid, low=2, high=400))
        set_(self, "intervals", check_int("intervals", self.intervals, low=4, high=2000))
        set_(self, "degree", check_int("degree", self.degree, low=1, high=9))
        if self.scheme not in ("legendre", "radau"):
            raise InvalidParameterError("scheme", self.scheme, "'legendre' or 'radau'")
        set_(
            self,
            "refinement_degree",
            check_int("refinement_degree", self.refinement_degree, low=1, high=6),
        )
        Ns = self.refinement_intervals
        if not isinstance(Ns, list | tuple) or len(Ns) < 2:
            raise InvalidParameterError("refinement_intervals", Ns, "at least two mesh sizes")
        Ns = tuple(check_int("refinement_intervals", n, low=4, high=2000) for n in Ns)
        if any(b <= a for a, b in itertools.pairwise(Ns)):
            raise InvalidParameterError("refinement_intervals", Ns, "strictly increasing")
        set_(self, "refinement_intervals", Ns)
        set_(
            self,
            "crosscheck_sets",
            check_int("crosscheck_sets", self.crosscheck_sets, low=2, high=40),
        )
        Ks = self.hb_harmonics
        if not isinstance(Ks, list | tuple) or not Ks:
            raise InvalidParameterError("hb_harmonics", Ks, "a non-empty list of integers")
        set_(self, "hb_harmonics", tuple(check_int("hb_harmonics", k, low=1, high=40) for k in Ks))
        if not isinstance(self.map_slip, bool):
            raise InvalidParameterError("map_slip", self.map_slip, "true or false")
        if not isinstance(self.continuation, bool):
            raise InvalidParameterError("continuation", self.continuation, "true or false")
        points = check_int("continuation_points", self.continuation_points, low=2, high=100_000)
        set_(self, "continuation_points", points)

    @property
    def collocation(self) -> CollocationSettings:
        """The collocation settings of the study's orbits (its mesh)."""
        return CollocationSettings(intervals=self.intervals, degree=self.degree, scheme=self.scheme)

    @property
    def map_settings(self) -> StabilityMapSettings:
        """The settings of the study's stability map (its mesh)."""
        return StabilityMapSettings(
            intervals=self.intervals, degree=self.degree, scheme=self.scheme
        )


#: the quick run's map: points per axis (at most)
QUICK_GRID = 12
#: the quick run's refinement meshes and cross-check sets (at most)
QUICK_MESHES = 4
QUICK_CROSSCHECK_SETS = 4
#: the quick run's branch length (at most)
QUICK_CONTINUATION_POINTS = 80


def quick_settings(settings: FloquetSettings) -> FloquetSettings:
    """The settings of a quick Floquet study (``swimopt run --quick``, ``swimopt report
    floquet --quick``): a map of at most :data:`QUICK_GRID` points per axis, the first
    :data:`QUICK_MESHES` refinement meshes, at most :data:`QUICK_CROSSCHECK_SETS`
    cross-check sets and branches of at most :data:`QUICK_CONTINUATION_POINTS` points."""
    return dataclasses.replace(
        settings,
        grid=min(settings.grid, QUICK_GRID),
        refinement_intervals=settings.refinement_intervals[:QUICK_MESHES],
        crosscheck_sets=min(settings.crosscheck_sets, QUICK_CROSSCHECK_SETS),
        continuation_points=min(settings.continuation_points, QUICK_CONTINUATION_POINTS),
    )


def _range(name, value, *, positive: bool) -> tuple[float, float]:
    if not isinstance(value, list | tuple) or len(value) != 2:
        raise InvalidParameterError(name, value, "[low, high]")
    check = check_positive if positive else check_real
    lo, hi = check(name, value[0]), check(name, value[1])
    if not hi > lo:
        raise InvalidParameterError(name, value, "[low, high] with high > low")
    return (lo, hi)


# --------------------------------------------------------------------------- the pieces
def _crosscheck_sets(torque: CosineTorque, slip: Slip | None, s: FloquetSettings, n: int):
    """The nominal forcing with and without slip, then points spread over the map range."""
    affine = slip if slip is not None and not slip.is_homogeneous else Slip(A_y=0.03, B_y=0.03)
    sets = [(torque, None), (torque, affine)]
    rest = n - 2
    if rest > 0:
        # a low-discrepancy spread over the rectangle (golden-ratio sequence)
        g = (math.sqrt(5) - 1) / 2
        for k in range(rest):
            a = s.A_range[0] + (s.A_range[1] - s.A_range[0]) * ((k + 0.5) / rest)
            w = s.Omega_range[0] + (s.Omega_range[1] - s.Omega_range[0]) * ((0.3 + k * g) % 1)
            sets.append((CosineTorque(A=a, Omega=w), None if k % 2 == 0 else affine))
    return sets[:n]


def _refinement(params, torque, s: FloquetSettings, Ns):
    """Errors at the mesh points and of the multipliers under refinement, both schemes."""
    # reference: a much higher-order collocation (d = 6, order 12) on a mesh containing
    # every refinement mesh, so that it is compared at its own superconvergent mesh points
    # (many-harmonic balance would also do where it converges, but its solver takes tens
    # of seconds to build for K ~ 30; the tests check collocation against it)
    N_ref = math.lcm(*Ns)
    if N_ref > 2000:
        N_ref = 4 * max(Ns)
    fine = periodic_orbit(params, torque, intervals=N_ref, degree=6)
    rows = []
    for scheme in ("legendre", "radau"):
        d = s.refinement_degree
        for N in Ns:
            # a convergence study: its coarse meshes are inaccurate on purpose (measured
            # against the reference below), so their accuracy contract is not applied
            orbit = periodic_orbit(
                params, torque, intervals=N, degree=d, scheme=scheme, accuracy="ignore"
            )
            if N_ref % N == 0:
                ref_states = fine.mesh_states[: -1 : N_ref // N, :2]
            else:
                ref_states = fine.state(orbit.mesh_times[:-1])[:, :2]
            err = float(np.max(np.abs(ref_states - orbit.mesh_states[:-1, :2])))
            var = variational_monodromy(orbit)
            rows.append(
                {
                    "scheme": scheme,
                    "degree": d,
                    "intervals": N,
                    "order": orbit.order,
                    "state_error": err,
                    "multiplier_error": multiplier_distance(orbit.multipliers, var.multipliers),
                    "defect": orbit.stats["defect"],
                }
            )
    for scheme in ("legendre", "radau"):
        sub = [r for r in rows if r["scheme"] == scheme]
        for prev, row in itertools.pairwise(sub):
            ratio = row["intervals"] / prev["intervals"]
            row["state_slope"] = math.log(prev["state_error"] / row["state_error"]) / math.log(
                ratio
            )
            row["multiplier_slope"] = math.log(
                prev["multiplier_error"] / row["multiplier_error"]
            ) / math.log(ratio)
    slopes = {}
    for scheme in ("legendre", "radau"):
        sub = [r for r in rows if r["scheme"] == scheme]
        N = np.array([r["intervals"] for r in sub], float)
        e = np.array([r["state_error"] for r in sub])
        em = np.array([r["multiplier_error"] for r in sub])
        keep = e > 1e-12  # stay above round-off
        keep_m = em > 1e-12
        slopes[scheme] = {
            "order": sub[0]["order"],
            "state_slope": float(-np.polyfit(np.log(N[keep]), np.log(e[keep]), 1)[0])
            if keep.sum() >= 2
            else math.nan,
            "multiplier_slope": float(-np.polyfit(np.log(N[keep_m]), np.log(em[keep_m]), 1)[0])
            if keep_m.sum() >= 2
            else math.nan,
        }
    return rows, slopes, f"Legendre collocation with N = {N_ref}, d = 6 (order 12)"


def _crosscheck(params, sets, s: FloquetSettings):
    rows = []
    for torque, slip in sets:
        orbit = periodic_orbit(params, torque, s.collocation, slip=slip)
        fa = floquet_analysis(orbit)
        sc = scipy_variational_monodromy(orbit)
        hb = hb_accuracy(orbit, harmonics=(5,))[5]
        rows.append(
            {
                "A": torque.A,
                "Omega": torque.Omega,
                "A_y": 0.0 if slip is None else slip.A_y,
                "B_y": 0.0 if slip is None else slip.B_y,
                "multipliers": [[float(z.real), float(z.imag)] for z in fa.multipliers],
                "spectral_radius": fa.spectral_radius,
                "cvodes_difference": fa.crosscheck_difference,
                "scipy_difference": multiplier_distance(fa.multipliers, sc.multipliers),
                "refinement_change": fa.refinement_change,
                "liouville_error": fa.liouville_error,
                "hb5_error": hb["orbit_error"],
                "orbit_time_s": orbit.stats["wall_time_s"],
                "scipy_time_s": sc.wall_time_s,
            }
        )
    return rows


@dataclass(frozen=True)
class NominalOrbits:
    """The orbits at the problem's forcing and their analyses.

    Attributes
    ----------
    orbit, fa
        The collocation orbit with ``u_y = 0`` (its stats carry ``warm_wall_time_s``, the
        time of one solve once the solver is built) and its Floquet analysis.
    heading
        The analysis of the heading-extended orbit (the trivial multiplier).
    orbit_slip, fa_slip
        The same with the problem's slip (None without one).
    hb, hb1
        ``K``-harmonic balance against the orbit, and the one-term balance.
    """

    orbit: Any
    fa: Any
    heading: Any
    orbit_slip: Any
    fa_slip: Any
    hb: dict
    hb1: Any


@dataclass(frozen=True)
class FloquetStudy:
    """A Floquet study of one sleigh and forcing, computed by :func:`floquet_study`.

    Attributes
    ----------
    settings, torque, slip
        What was studied (``slip`` None for none or a homogeneous one).
    nominal
        The orbits at the forcing and their analyses.
    smap, msum
        The stability map over the settings' ranges and its summary.
    ref_rows, slopes, ref_name
        The mesh-refinement study: its rows, observed slopes and reference.
    cc_rows
        The cross-check table (one row per parameter set).
    bifurcations
        The continuation in ``A`` (:func:`compute_bifurcations`), or None.
    """

    settings: FloquetSettings
    torque: CosineTorque
    slip: Slip | None
    nominal: NominalOrbits
    smap: Any
    msum: dict
    ref_rows: list[dict]
    slopes: dict
    ref_name: str
    cc_rows: list[dict]
    bifurcations: dict | None = None


def _nominal(P, torque, slip, s: FloquetSettings) -> NominalOrbits:
    """The orbits at the nominal forcing, with and without slip, and their analyses."""
    mesh = s.collocation
    orbit = periodic_orbit(P, torque, mesh)
    fa = floquet_analysis(orbit)
    heading = floquet_analysis(periodic_orbit(P, torque, mesh, heading=True), refine=False)
    orbit_slip = fa_slip = None
    if slip is not None:
        orbit_slip = periodic_orbit(P, torque, mesh, slip=slip)
        fa_slip = floquet_analysis(orbit_slip)
    # time of one orbit with its multipliers once the solver exists (the first call above
    # built the CasADi functions)
    timing = periodic_orbit(P, torque, mesh)
    orbit = orbit.with_stats(warm_wall_time_s=timing.stats["wall_time_s"])
    hb = hb_accuracy(orbit, harmonics=tuple(s.hb_harmonics))
    hb1 = harmonic_balance(P, torque, harmonics=1)
    return NominalOrbits(
        orbit=orbit, fa=fa, heading=heading, orbit_slip=orbit_slip, fa_slip=fa_slip, hb=hb, hb1=hb1
    )


def _stability_map(
    P: SleighParams,
    slip: Slip | None,
    s: FloquetSettings,
    *,
    progress: bool,
    store: CheckpointStore | None,
) -> StabilityMap:
    """The stability map over the settings' ranges (``grid x grid``); its finished rows are
    kept in ``store`` (or nowhere) while it runs."""
    A_values = np.linspace(*s.A_range, s.grid)
    Omega_values = np.linspace(*s.Omega_range, s.grid)
    with_slip = slip is not None and s.map_slip
    return stability_map(
        P,
        A_values,
        Omega_values,
        s.map_settings,
        slip=slip if with_slip else None,
        slip_scales=[0.0, 1.0] if with_slip else None,
        progress=progress,
        store=store,
    )


def floquet_study(
    params: SleighParams,
    torque: CosineTorque,
    settings: FloquetSettings | None = None,
    *,
    slip: Slip | None = None,
    progress: bool = True,
    store: CheckpointStore | None = None,
    **shorthand: Any,
) -> FloquetStudy:
    """The Floquet study of a forced sleigh: the collocation orbits at ``torque`` and their
    multipliers (Sect. 3, (13)-(15) for the balance compared), the stability map, the
    mesh-refinement study, the cross-checks and (``settings.continuation``) the bifurcations.

    Parameters
    ----------
    params, torque
        The sleigh and its forcing.
    settings
        The study's settings (default :class:`FloquetSettings`; the quick study's are
        :func:`quick_settings`).
    slip
        The slip (12) (a homogeneous slip counts as none), or None.
    progress
        Show the stability map's progress bar.
    store
        Where the stability map keeps its finished rows while it runs
        (:func:`~swimopt.periodic.stability_map.stability_map`), or None.
    **shorthand
        Fields of :class:`FloquetSettings` as keywords (``grid=12``).
    """
    s = resolve_settings(FloquetSettings, settings, shorthand, caller="floquet_study")
    require("params", params, SleighParams)
    require("torque", torque, CosineTorque)
    check_bool("progress", progress)
    slip = slip if slip is not None and not slip.is_homogeneous else None
    nominal = _nominal(params, torque, slip, s)
    smap = _stability_map(params, slip, s, progress=progress, store=store)
    ref_rows, slopes, ref_name = _refinement(params, torque, s, s.refinement_intervals)
    sets = _crosscheck_sets(torque, slip, s, s.crosscheck_sets)
    cc_rows = _crosscheck(params, sets, s)
    bif = None
    if s.continuation:
        bif = compute_bifurcations(
            params, torque, slip, s.A_range[0] / 20.0, max_points=s.continuation_points
        )
    return FloquetStudy(
        settings=s,
        torque=torque,
        slip=slip,
        nominal=nominal,
        smap=smap,
        msum=smap.summary(),
        ref_rows=ref_rows,
        slopes=slopes,
        ref_name=ref_name,
        cc_rows=cc_rows,
        bifurcations=bif,
    )


def compute_bifurcations(
    P: SleighParams,
    torque: CosineTorque,
    slip: Slip | None,
    A_low: float,
    *,
    max_points: int = 300,
) -> dict[str, Any]:
    """The branches in ``A`` (``u_y = 0`` and with ``slip``) from ``torque.A`` down to
    ``A_low``, of at most ``max_points`` points each, and the turning branch born at the
    first branch point."""
    settings = ContinuationSettings(max_points=max_points)
    bounds = (A_low, max(torque.A, A_low) * 3.0)
    out: dict[str, Any] = {"branches": {}, "turning": None, "bounds": bounds}
    for name, sl in (("u_y = 0", None), ("with slip", slip)):
        if name == "with slip" and sl is None:
            continue
        out["branches"][name] = continuation(
            P, torque, "A", bounds, slip=sl, direction=-1, settings=settings
        )
    for branch in out["branches"].values():
        bps = branch.points_of("BP")
        if bps and out["turning"] is None:
            out["turning"] = switch_branch(
                branch, bps[0], direction=1, bounds=(0.5 * A_low, bps[0].value * 2)
            )
    return out
