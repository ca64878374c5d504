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

import itertools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._validation import check_int, check_positive, check_real
from ..errors import InvalidParameterError
from ..sleigh.params import CosineTorque, SleighParams, Slip
from .arclength import ContinuationSettings
from .collocation import periodic_orbit
from .continuation import continuation, switch_branch
from .floquet import (
    floquet_analysis,
    multiplier_distance,
    scipy_variational_monodromy,
    variational_monodromy,
)
from .harmonic_balance import harmonic_balance
from .hb_accuracy import hb_accuracy
from .stability_map import stability_map

__all__ = [
    "FloquetSettings",
    "FloquetStudy",
    "NominalOrbits",
    "compute_bifurcations",
    "floquet_study",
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
    quick_grid
        Points per axis in the quick run, in [2, 400].
    intervals, degree, scheme
        The collocation mesh of the orbits and the map.
    refinement_degree
        ``d`` of the mesh-refinement study, in [1, 6] (low, so that the error is
        visible above round-off over the refined meshes).
    refinement_intervals
        The meshes ``N`` of the refinement study (increasing, each in [4, 2000]).
    crosscheck_sets
        Parameter sets in the cross-check table, in [2, 40] (4 in the quick run).
    hb_harmonics
        The ``K`` of the harmonic-balance accuracy table, each in [1, 40].
    map_slip
        Also map with the problem's ``[slip]`` (if it has one).
    continuation
        Add the continuation: the branch in ``A`` with its special points and the turning
        branch (:func:`compute_bifurcations`; the report's section:
        :mod:`swimopt.app.reports.bifurcations`).
    """

    A_range: tuple[float, float] = (0.1, 5.0)
    Omega_range: tuple[float, float] = (0.2, 5.0)
    grid: int = 50
    quick_grid: int = 12
    intervals: int = 40
    degree: int = 4
    scheme: str = "legendre"
    refinement_degree: int = 2
    refinement_intervals: tuple[int, ...] = (8, 16, 32, 64, 128)
    crosscheck_sets: int = 10
    hb_harmonics: tuple[int, ...] = (1, 5, 10)
    map_slip: bool = True
    continuation: bool = True

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "A_range", _range("A_range", self.A_range, positive=False))
        set_(self, "Omega_range", _range("Omega_range", self.Omega_range, positive=True))
        set_(self, "grid", check_int("grid", self.grid, low=2, high=400))
        set_(self, "quick_grid", check_int("quick_grid", self.quick_grid, low=2, high=400))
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
        orbit = periodic_orbit(
            params, torque, slip=slip, intervals=s.intervals, degree=s.degree, scheme=s.scheme
        )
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
    quick, grid
        Whether the quick variant ran, and the map's points per axis.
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
    quick: bool
    grid: int
    bifurcations: dict | None = None


def _nominal(P, torque, slip, s: FloquetSettings) -> NominalOrbits:
    """The orbits at the nominal forcing, with and without slip, and their analyses."""
    mesh: dict[str, Any] = {"intervals": s.intervals, "degree": s.degree, "scheme": s.scheme}
    orbit = periodic_orbit(P, torque, **mesh)
    fa = floquet_analysis(orbit)
    heading = floquet_analysis(periodic_orbit(P, torque, **mesh, heading=True), refine=False)
    orbit_slip = fa_slip = None
    if slip is not None:
        orbit_slip = periodic_orbit(P, torque, slip=slip, **mesh)
        fa_slip = floquet_analysis(orbit_slip)
    # time of one orbit with its multipliers once the solver exists (the first call above
    # built the CasADi functions)
    timing = periodic_orbit(P, torque, **mesh)
    orbit = orbit.with_stats(warm_wall_time_s=timing.stats["wall_time_s"])
    hb = hb_accuracy(orbit, harmonics=tuple(s.hb_harmonics))
    hb1 = harmonic_balance(P, torque, harmonics=1)
    return NominalOrbits(
        orbit=orbit, fa=fa, heading=heading, orbit_slip=orbit_slip, fa_slip=fa_slip, hb=hb, hb1=hb1
    )


def _stability_map(P, slip, s: FloquetSettings, n: int, progress: bool, checkpoint):
    """The stability map over the settings' ranges (``n x n``); its partial results go to
    ``checkpoint`` (a path, or None) while it runs."""
    A_values = np.linspace(*s.A_range, n)
    Omega_values = np.linspace(*s.Omega_range, n)
    with_slip = {"slip": slip, "slip_scales": [0.0, 1.0]} if slip is not None and s.map_slip else {}
    return stability_map(
        P,
        A_values,
        Omega_values,
        **with_slip,
        intervals=s.intervals,
        degree=s.degree,
        scheme=s.scheme,
        progress=progress,
        checkpoint=checkpoint,
    )


def floquet_study(
    P: SleighParams,
    torque: CosineTorque,
    slip: Slip | None = None,
    settings: FloquetSettings | None = None,
    *,
    quick: bool = False,
    progress: bool = True,
    checkpoint: str | Path | None = None,
) -> FloquetStudy:
    """The Floquet study of a forced sleigh: the collocation orbits at ``torque`` and their
    multipliers (Sect. 3, (13)-(15) for the balance compared), the stability map, the
    mesh-refinement study, the cross-checks and (``settings.continuation``) the bifurcations.

    Parameters
    ----------
    P, torque, slip
        The sleigh, its forcing and its slip (a homogeneous slip counts as none).
    settings
        The study's settings (default :class:`FloquetSettings`).
    quick
        A coarser map (``quick_grid``), the first four refinement meshes, four cross-check
        sets and a shorter continuation.
    progress
        Show the stability map's progress bar.
    checkpoint
        The stability map's partial results while it runs (None: none).
    """
    s = FloquetSettings() if settings is None else settings
    for name, v in (("quick", quick), ("progress", progress)):
        if not isinstance(v, bool):
            raise InvalidParameterError(name, v, "True or False")
    slip = slip if slip is not None and not slip.is_homogeneous else None
    nominal = _nominal(P, torque, slip, s)
    n = s.quick_grid if quick else s.grid
    smap = _stability_map(P, slip, s, n, progress, checkpoint)
    Ns = s.refinement_intervals[:4] if quick else s.refinement_intervals
    ref_rows, slopes, ref_name = _refinement(P, torque, s, Ns)
    sets = _crosscheck_sets(torque, slip, s, 4 if quick else s.crosscheck_sets)
    cc_rows = _crosscheck(P, sets, s)
    bif = None
    if s.continuation:
        bif = compute_bifurcations(P, torque, slip, s.A_range[0] / 20.0, quick)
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
        quick=quick,
        grid=n,
        bifurcations=bif,
    )


def compute_bifurcations(P, torque, slip, A_low: float, quick: bool) -> dict[str, Any]:
    """The branches in ``A`` (``u_y = 0`` and with ``slip``) and the turning branch."""
    settings = ContinuationSettings(max_points=80 if quick else 300)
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
