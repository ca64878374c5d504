"""The settings of the identification methods (issue 20: one frozen, validated settings
dataclass per method), in a module of their own that imports no solver: the problem-file
kinds (``identify``, ``multi_gait``) name them without loading cvxpy.

* :class:`IdentifySettings`: :func:`~swimopt.identify.surrogate.identify_surrogate`, (39);
* :class:`FitSettings`: :func:`~swimopt.identify.fit.fit_limit_cycle`;
* :class:`LeaveOneOutSettings`: :func:`~swimopt.identify.multi_gait.leave_one_out`;
* :class:`MultiGaitSettings`: :func:`~swimopt.identify.multi_gait.leave_one_out_grid`;
* :class:`FromRestSettings`: :func:`~swimopt.identify.roundtrip.simulate_from_rest`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validation import check_accuracy, check_array, check_bool, check_int, check_real
from ..errors import InvalidParameterError

__all__ = [
    "FITS",
    "FitSettings",
    "FromRestSettings",
    "IdentifySettings",
    "LeaveOneOutSettings",
    "MultiGaitSettings",
]

# the defaults of the accuracy contracts (exported by the modules of the methods:
# swimopt.identify.fit, swimopt.identify.surrogate)
FIT_MAX_RESIDUAL = 0.5
"""Default tolerance of the fit's accuracy contract: the largest accepted ``fit_residual``
(RMS misfit over the RMS of the data). At 0.5 the ansatz explains less than three quarters
of the record's variance: the wrong Omega, far too few harmonics, or mostly noise (a
one-term fit of the paper's orbits leaves 1e-3 to 1e-2)."""

DEFAULT_DRIFT_TOL = 0.01
"""Default bound on the trend of the single-period fits: the coefficients, relative to the
RMS of each velocity over the window, may change by at most 1 % per period (and a larger
trend counts only if it stands out of the period-to-period scatter, see ``_drift``)."""

FIT_MAX_TRANSIENT = 0.01
"""Default tolerance of the fit's periodicity contract: the largest accepted
``transient_error``, the estimated relative distance of the fitted ``u_c`` and first
harmonics from those of the periodic state the record is still converging to."""

#: default tolerance of the surrogate's accuracy contract: the largest accepted relative
#: residual of (39). The paper's example (the foil's printed harmonics) leaves 0.07; a
#: limit cycle from a sleigh leaves ~0 for K = 1 balance harmonics; 0.5 means the best
#: sleigh explains only half of the equations (the wrong forcing, or no sleigh-like orbit)
SURROGATE_MAX_RESIDUAL = 0.5

WEIGHTINGS = ("paper", "unit")


@dataclass(frozen=True, kw_only=True)
class IdentifySettings:
    """Settings of the surrogate identification (39),
    :func:`~swimopt.identify.surrogate.identify_surrogate` (the ``[identify]`` table of a
    problem file).

    Parameters
    ----------
    harmonics
        ``K``, the harmonics of the balance equations (``4K + 1`` equations), >= 1 and at
        most the limit cycle's (checked by the call); None: all of the limit cycle's.
        ``K = 1`` is the paper's five equations.
    weights
        Row weights ``W`` of (39): ``"paper"`` (the printed scaling, the (15b) row halved;
        reproduces the paper's example), ``"unit"``, or ``4K + 1`` finite positive numbers
        (a tuple; the count is checked by the call).
    use_slip
        Include the limit cycle's slip (12) in the balance equations (the affine terms);
        False identifies a no-slip surrogate, as the paper does for the foil.
    verify
        Also solve with scipy's bounded least squares (the second solver) and record the
        difference.
    accuracy
        The accuracy contract on the relative residual: ``"raise"``, ``"warn"`` or
        ``"ignore"``.
    max_residual
        The largest accepted relative residual of (39), > 0 (dimensionless).
    """

    harmonics: int | None = None
    weights: str | tuple[float, ...] = "paper"
    use_slip: bool = True
    verify: bool = True
    accuracy: str = "warn"
    max_residual: float = SURROGATE_MAX_RESIDUAL

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if self.harmonics is not None:
            set_(self, "harmonics", check_int("harmonics", self.harmonics, low=1, high=1000))
        if isinstance(self.weights, str):
            if self.weights not in WEIGHTINGS:
                raise InvalidParameterError(
                    "weights", self.weights, "'paper', 'unit' or positive numbers"
                )
        else:
            w = check_array("weights", self.weights, ndim=1)
            if not w.size or not np.all(np.isfinite(w)) or np.any(w <= 0):
                raise InvalidParameterError("weights", self.weights, "finite positive numbers")
            set_(self, "weights", tuple(float(v) for v in w))
        set_(self, "use_slip", check_bool("use_slip", self.use_slip))
        set_(self, "verify", check_bool("verify", self.verify))
        mode, max_residual = check_accuracy(self.accuracy, self.max_residual)
        set_(self, "accuracy", mode)
        set_(self, "max_residual", max_residual)


@dataclass(frozen=True, kw_only=True)
class FitSettings:
    """Settings of the limit-cycle fit, :func:`~swimopt.identify.fit.fit_limit_cycle`.

    Parameters
    ----------
    harmonics
        ``K`` in [1, 40], harmonics of each velocity in the ansatz (13)-(14).
    periods
        Whole forcing periods at the end of the record to fit, >= 1 (at most the record's,
        checked by the call). None: half the whole periods of the record (at least 2, at
        most 10), so that the drift check has consecutive periods to compare.
    drift_tol
        Largest accepted drift of the single-period fits per period (relative), in
        (0, 1]; None: unchecked.
    accuracy
        The accuracy contract: ``"raise"``, ``"warn"`` or ``"ignore"``.
    max_residual
        The largest accepted ``fit_residual`` (RMS misfit over the RMS of the data), > 0.
    max_transient
        The largest accepted ``transient_error`` (a record not yet periodic warns
        :class:`~swimopt.errors.NotPeriodicWarning`), > 0.
    """

    harmonics: int = 1
    periods: int | None = None
    drift_tol: float | None = DEFAULT_DRIFT_TOL
    accuracy: str = "warn"
    max_residual: float = FIT_MAX_RESIDUAL
    max_transient: float = FIT_MAX_TRANSIENT

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "harmonics", check_int("harmonics", self.harmonics, low=1, high=40))
        if self.periods is not None:
            set_(self, "periods", check_int("periods", self.periods, low=1))
        if self.drift_tol is not None:
            tol = check_real("drift_tol", self.drift_tol, low=0.0, high=1.0, low_open=True)
            set_(self, "drift_tol", tol)
        mode, max_residual = check_accuracy(self.accuracy, self.max_residual)
        max_transient = check_accuracy(mode, self.max_transient, name="max_transient")[1]
        set_(self, "accuracy", mode)
        set_(self, "max_residual", max_residual)
        set_(self, "max_transient", max_transient)


@dataclass(frozen=True, kw_only=True)
class LeaveOneOutSettings:
    """Settings of the leave-one-out check, :func:`~swimopt.identify.multi_gait.leave_one_out`.

    Parameters
    ----------
    harmonics
        ``K`` of the balance equations of the fits, >= 1 (at most the limit cycles' least,
        checked by the call); None: that least.
    predict_harmonics
        ``K`` of the surrogates' own harmonic balance that predicts the speed, in [1, 40].
    use_slip
        Fit and predict with each gait's slip (12); False: no-slip surrogates.
    reference
        The index of the gait whose single-gait surrogate is compared with, >= 0 (below the
        number of gaits, checked by the call); None: the middle one.
    """

    harmonics: int | None = None
    predict_harmonics: int = 3
    use_slip: bool = True
    reference: int | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if self.harmonics is not None:
            set_(self, "harmonics", check_int("harmonics", self.harmonics, low=1, high=1000))
        k = check_int("predict_harmonics", self.predict_harmonics, low=1, high=40)
        set_(self, "predict_harmonics", k)
        set_(self, "use_slip", check_bool("use_slip", self.use_slip))
        if self.reference is not None:
            set_(self, "reference", check_int("reference", self.reference, low=0))


#: the two fits of :func:`~swimopt.identify.multi_gait.leave_one_out_grid`: the slip known in the
#: balance equations, or a no-slip sleigh fitted (the model error then includes the unmodelled slip)
FITS = ("slip", "no_slip")


@dataclass(frozen=True, kw_only=True)
class MultiGaitSettings:
    """Settings of the leave-one-out check over a grid of gaits,
    :func:`~swimopt.identify.multi_gait.leave_one_out_grid` (the ``[multi_gait]`` table of a
    problem file).

    Parameters
    ----------
    amplitudes, frequencies
        The grid of gaits: torque amplitudes ``A`` > 0 and frequencies ``Omega`` > 0
        [rad/time], distinct (at least 3 gaits in all).
    truth_harmonics
        Harmonics of the truth's limit cycles (harmonic balance), in [1, 40].
    harmonics
        ``K`` of the balance equations of the fits, in [1, truth_harmonics] (1: the paper's
        five equations (39)).
    predict_harmonics
        Harmonics of the surrogates' own balance predicting the speed, in [1, 40].
    fits
        A non-empty subset of ``("slip", "no_slip")``: the slip known in the fit, or a
        no-slip sleigh fitted (the foil's case).
    reference
        ``(A, Omega)``: the single-gait surrogate compared with is the gait nearest to it.
    """

    amplitudes: tuple[float, ...] = (0.4, 0.8, 1.2, 1.6, 2.0, 2.4)
    frequencies: tuple[float, ...] = (0.5, 0.7, 0.9, 1.1, 1.3, 1.5)
    truth_harmonics: int = 3
    harmonics: int = 1
    predict_harmonics: int = 3
    fits: tuple[str, ...] = FITS
    reference: tuple[float, float] = (1.0, 1.0)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        for name in ("amplitudes", "frequencies"):
            v = check_array(name, getattr(self, name), ndim=1)
            if v.size < 1 or np.any(v <= 0) or len(set(v.tolist())) != v.size:
                raise InvalidParameterError(name, getattr(self, name), "distinct numbers > 0")
            set_(self, name, tuple(float(x) for x in v))
        if len(self.amplitudes) * len(self.frequencies) < 3:
            raise InvalidParameterError(
                "amplitudes", self.amplitudes, "at least 3 gaits with frequencies"
            )
        k = check_int("truth_harmonics", self.truth_harmonics, low=1, high=40)
        set_(self, "truth_harmonics", k)
        set_(self, "harmonics", check_int("harmonics", self.harmonics, low=1, high=k))
        k = check_int("predict_harmonics", self.predict_harmonics, low=1, high=40)
        set_(self, "predict_harmonics", k)
        if isinstance(self.fits, str) or not self.fits or set(self.fits) - set(FITS):
            raise InvalidParameterError("fits", self.fits, f"a non-empty subset of {FITS}")
        set_(self, "fits", tuple(self.fits))
        ref = check_array("reference", self.reference, ndim=1)
        if ref.size != 2:
            raise InvalidParameterError("reference", self.reference, "(A, Omega)")
        set_(self, "reference", (float(ref[0]), float(ref[1])))

    def gaits(self) -> list[tuple[float, float]]:
        """``(A, Omega)`` of every gait, the amplitude varying fastest."""
        return [(A, W) for W in self.frequencies for A in self.amplitudes]


@dataclass(frozen=True, kw_only=True)
class FromRestSettings:
    """Settings of a simulation from rest over a fixed number of forcing periods,
    :func:`~swimopt.identify.roundtrip.simulate_from_rest` (the ``[simulation]`` table of an
    ``identify`` problem: the
    surrogate's own motion against the fitted harmonics, as in Fig. 12).

    Parameters
    ----------
    periods
        Forcing periods from rest, >= 10.
    points_per_period
        Output samples per forcing period, >= 8.
    """

    periods: int = 400
    points_per_period: int = 128

    def __post_init__(self) -> None:
        object.__setattr__(self, "periods", check_int("periods", self.periods, low=10))
        n = check_int("points_per_period", self.points_per_period, low=8)
        object.__setattr__(self, "points_per_period", n)
