"""One sleigh surrogate across gaits: problem (39) stacked over several limit cycles.

Each limit cycle ``g`` (a gait: forcing ``A_g cos(Omega_g t)``) gives the balance rows
``W C(z_g) x - W d_g`` of :func:`~swimopt.identify.surrogate.balance_rows`; one
``x = (m b, m, c, alpha) >= 0`` must satisfy all of them:

    min_x  1/2 sum_g || (W C(z_g) x - W d_g) / ||W d_g|| ||^2    subject to  x >= 0

The blocks are normalized by ``||W d_g||`` (the forcing row ``2 A_g`` sets each gait's
scale), so every gait counts the same whatever its amplitude; ``normalize=False`` stacks
them as they are. The solve is the one of the single-gait fit
(:func:`~swimopt.identify.surrogate.solve_rows`: cvxpy/Clarabel, active-set polish,
scipy's BVLS as the second solver).

:func:`leave_one_out` asks how well one sleigh carries over between gaits: the surrogate
fitted without gait ``g`` predicts ``g``'s mean speed (18) (its own limit cycle at that
forcing, by harmonic balance), and the error is compared with the per-gait surrogate
(fitted on ``g`` alone) and with a single-gait surrogate fitted at a reference gait.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._io import atomic_path, jsonable_items, write_json
from .._settings import resolve_settings
from .._validation import check_array, check_bool, check_int, make_folder
from ..errors import ConvergenceError, InvalidParameterError
from ..periodic import LimitCycle, harmonic_balance
from ..sleigh import CosineTorque, SleighParams, Slip
from .settings import LeaveOneOutSettings, MultiGaitSettings
from .surrogate import (
    X_NAMES,
    balance_rows,
    fit_status,
    identify_surrogate,
    params_of_solution,
    solve_rows,
)

if TYPE_CHECKING:  # annotations only: matplotlib is imported where a figure is drawn
    from matplotlib.figure import Figure

__all__ = [
    "LeaveOneOut",
    "MultiGaitFit",
    "identify_multi_gait",
    "leave_one_out",
    "leave_one_out_grid",
]


@dataclass(frozen=True)
class MultiGaitFit:
    """One sleigh fitted to the balance equations of several limit cycles.

    Attributes
    ----------
    x
        ``(m b, m, c, alpha)``.
    params
        The surrogate sleigh, or ``None`` unless ``status == "optimal"``.
    status
        ``"optimal"``, ``"degenerate"`` or ``"unidentifiable"`` (as
        :class:`~swimopt.identify.SurrogateFit`).
    torques
        The gaits' forcings.
    slips
        The slip used in each gait's balance equations.
    harmonics
        ``K`` of the balance equations.
    gait_residuals
        Per gait ``||W (C x - d)|| / ||W d||``.
    singular_values, condition_number
        Of the stacked, column-scaled matrix.
    stats
        Solver statistics (``active_bounds``, ``second_solver_difference``, ...).
    """

    x: np.ndarray
    params: SleighParams | None
    status: str
    torques: tuple[CosineTorque, ...]
    slips: tuple[Slip, ...]
    harmonics: int
    gait_residuals: np.ndarray
    singular_values: np.ndarray
    condition_number: float
    stats: dict = field(default_factory=dict)

    def predict_mean_speed(
        self, torque: CosineTorque, *, slip: Slip | None = None, harmonics: int = 3
    ) -> float:
        """The surrogate's mean speed (18) at a forcing, by harmonic balance with
        ``harmonics`` terms [length/time]."""
        if self.params is None:
            raise InvalidParameterError("params", None, f"an optimal fit (status {self.status})")
        if not isinstance(torque, CosineTorque):
            raise InvalidParameterError("torque", torque, "a CosineTorque")
        harmonics = check_int("harmonics", harmonics, low=1, high=40)
        lc = harmonic_balance(self.params, torque, slip=slip, harmonics=harmonics)
        return lc.mean_speed

    def to_dict(self) -> dict:
        return {
            "status": self.status,
            "x": dict(zip(X_NAMES, map(float, self.x), strict=True)),
            "params": None if self.params is None else self.params.to_dict(),
            "gaits": [t.to_dict() for t in self.torques],
            "harmonics": self.harmonics,
            "gait_residuals": [float(r) for r in self.gait_residuals],
            "condition_number": float(self.condition_number),
            "stats": jsonable_items(self.stats),
        }


def identify_multi_gait(
    limit_cycles: Sequence[LimitCycle],
    torques: Sequence[CosineTorque | None] | None = None,
    *,
    harmonics: int | None = None,
    weights="paper",
    use_slip: bool = True,
    normalize: bool = True,
    verify: bool = True,
) -> MultiGaitFit:
    """The one sleigh whose balance equations several limit cycles satisfy best.

    Parameters
    ----------
    limit_cycles
        Two or more limit cycles (gaits), each with its forcing known (or given in
        ``torques``).
    torques
        The forcing of each limit cycle, or ``None`` (each limit cycle's own); entries
        may be ``None``.
    harmonics
        ``K`` of the balance equations, in ``[1, min K of the limit cycles]``; default
        that minimum.
    weights, use_slip
        As in :func:`~swimopt.identify.identify_surrogate`, for every gait.
    normalize
        Scale each gait's block by ``1 / ||W d_g||`` (equal weight per gait).
    verify
        Also solve with scipy's BVLS and record the difference.

    Returns
    -------
    MultiGaitFit

    Raises
    ------
    InvalidParameterError
        Bad arguments (named, with the gait's index).
    ConvergenceError
        If Clarabel fails.
    """
    wall = time.perf_counter()
    if isinstance(limit_cycles, LimitCycle) or not isinstance(limit_cycles, Sequence):
        raise InvalidParameterError("limit_cycles", limit_cycles, "a sequence of LimitCycles")
    if len(limit_cycles) < 2:
        raise InvalidParameterError("limit_cycles", len(limit_cycles), "at least 2 gaits")
    if torques is None:
        torques = [None] * len(limit_cycles)
    if not isinstance(torques, Sequence) or len(torques) != len(limit_cycles):
        raise InvalidParameterError("torques", torques, f"None or {len(limit_cycles)} entries")
    for flag, name in ((use_slip, "use_slip"), (normalize, "normalize"), (verify, "verify")):
        if not isinstance(flag, bool):
            raise InvalidParameterError(name, flag, "True or False")
    for g, lc in enumerate(limit_cycles):
        if not isinstance(lc, LimitCycle):
            raise InvalidParameterError(f"limit_cycles[{g}]", lc, "a swimopt LimitCycle")
    K_max = min(lc.harmonics for lc in limit_cycles)
    K = K_max if harmonics is None else check_int("harmonics", harmonics, low=1, high=K_max)
    rows = []
    for g, (lc, tq) in enumerate(zip(limit_cycles, torques, strict=True)):
        try:
            rows.append(balance_rows(lc, tq, harmonics=K, weights=weights, use_slip=use_slip))
        except InvalidParameterError as exc:
            raise InvalidParameterError(f"gait {g}: {exc.name}", exc.value, exc.allowed) from None
    scales = [1.0 / np.linalg.norm(r.Wd) if normalize else 1.0 for r in rows]
    WC = np.vstack([r.WC * f for r, f in zip(rows, scales, strict=True)])
    Wd = np.concatenate([r.Wd * f for r, f in zip(rows, scales, strict=True)])
    sol = solve_rows(WC, Wd, verify=verify)
    status = fit_status(sol.x, sol.condition_number, sol.stats["active_bounds"])
    residuals = np.array([np.linalg.norm(r.WC @ sol.x - r.Wd) / np.linalg.norm(r.Wd) for r in rows])
    stats = dict(sol.stats) | {"n_gaits": len(rows), "wall_time_s": time.perf_counter() - wall}
    return MultiGaitFit(
        x=sol.x,
        params=params_of_solution(sol.x) if status == "optimal" else None,
        status=status,
        torques=tuple(r.torque for r in rows),
        slips=tuple(r.slip for r in rows),
        harmonics=K,
        gait_residuals=residuals,
        singular_values=sol.singular_values,
        condition_number=sol.condition_number,
        stats=stats,
    )


@dataclass(frozen=True)
class LeaveOneOut:
    """The leave-one-out check of the multi-gait surrogate over a set of gaits.

    Errors are relative: ``predicted mean speed / true mean speed - 1``; ``nan`` where a
    fit was not optimal or the prediction's harmonic balance failed.

    Attributes
    ----------
    A, Omega
        ``(n,)``: the gaits' forcing amplitudes and frequencies.
    true_speed
        ``(n,)``: the mean speed (18) of each gait's limit cycle (the data).
    loo_error
        ``(n,)``: the surrogate fitted on all other gaits, predicting gait ``g``.
    own_error
        ``(n,)``: the per-gait surrogate (fitted on ``g`` alone), predicting ``g``.
    reference_error
        ``(n,)``: the single-gait surrogate fitted at gait ``reference``, predicting each.
    all_error
        ``(n,)``: the surrogate fitted on all gaits (in-sample), predicting each.
    reference
        The index of the reference gait.
    all_fit
        The fit on all gaits.
    stats
        ``harmonics``, ``predict_harmonics``, ``use_slip``, ``wall_time_s``, ``failures``.
    """

    A: np.ndarray
    Omega: np.ndarray
    true_speed: np.ndarray
    loo_error: np.ndarray
    own_error: np.ndarray
    reference_error: np.ndarray
    all_error: np.ndarray
    reference: int
    all_fit: MultiGaitFit
    stats: dict = field(default_factory=dict)

    ERRORS = ("loo_error", "own_error", "reference_error", "all_error")

    def summary(self) -> dict:
        """Per error map: min/median/max of ``|error|`` and the share of gaits within
        1% and 5%."""
        out = {}
        for name in self.ERRORS:
            e = np.abs(getattr(self, name))
            ok = e[np.isfinite(e)]
            out[name] = {
                "n": int(e.size),
                "failed": int(e.size - ok.size),
                "min": float(ok.min()) if ok.size else math.nan,
                "median": float(np.median(ok)) if ok.size else math.nan,
                "max": float(ok.max()) if ok.size else math.nan,
                "within_1pct": int(np.sum(ok <= 0.01)),
                "within_5pct": int(np.sum(ok <= 0.05)),
            }
        return out

    def gait_ranges(self, name: str = "loo_error", tol: float = 0.01) -> dict:
        """The ranges of ``A`` and ``Omega`` spanned by the gaits whose ``|error| <= tol``
        (``None`` if there are none)."""
        if name not in self.ERRORS:
            raise InvalidParameterError("name", name, f"one of {self.ERRORS}")
        ok = np.abs(getattr(self, name)) <= tol
        if not ok.any():
            return {"A": None, "Omega": None, "n": 0}
        return {
            "A": [float(self.A[ok].min()), float(self.A[ok].max())],
            "Omega": [float(self.Omega[ok].min()), float(self.Omega[ok].max())],
            "n": int(ok.sum()),
        }

    def plot(self, ax=None) -> Figure:
        """Maps of ``|error|`` [%] over the gaits (A, Omega): leave-one-out, per-gait and
        reference-gait surrogates. ``ax``: ``None`` or three axes."""
        import matplotlib.pyplot as plt
        from matplotlib.colors import LogNorm

        if ax is None:
            fig, axes = plt.subplots(1, 3, figsize=(14, 4.2), constrained_layout=True)
        else:
            axes = list(ax)
            if len(axes) != 3:
                raise InvalidParameterError("ax", ax, "None or three matplotlib axes")
            fig = axes[0].figure
        maps = [
            ("loo_error", "leave-one-out (fit on the other gaits)"),
            (
                "reference_error",
                f"one gait's surrogate (A={self.A[self.reference]:g}, "
                f"Omega={self.Omega[self.reference]:g})",
            ),
            ("own_error", "per-gait surrogates (each on its own gait)"),
        ]
        vals = np.concatenate([np.abs(getattr(self, k)) for k, _ in maps]) * 100
        vals = vals[np.isfinite(vals) & (vals > 0)]
        lo, hi = (max(vals.min(), 1e-6), vals.max()) if vals.size else (1e-6, 1.0)
        norm = LogNorm(vmin=lo, vmax=max(hi, lo * 10))
        for a, (key, title) in zip(axes, maps, strict=True):
            e = np.abs(getattr(self, key)) * 100
            sc = a.scatter(
                self.A,
                self.Omega,
                c=np.maximum(e, lo),
                norm=norm,
                s=260,
                marker="s",
                cmap="viridis",
            )
            for A, W, v in zip(self.A, self.Omega, e, strict=True):
                a.annotate(
                    f"{v:.2g}",
                    (A, W),
                    ha="center",
                    va="center",
                    fontsize=7,
                    color="w" if np.isfinite(v) else "r",
                )
            a.set_xlabel("A (torque amplitude)")
            a.set_ylabel("Omega")
            a.set_title(title, fontsize=9)
        fig.colorbar(sc, ax=axes, label="|mean-speed error| [%]")
        return fig

    def to_dict(self) -> dict:
        return {
            "gaits": [
                {"A": float(a), "Omega": float(w)} for a, w in zip(self.A, self.Omega, strict=True)
            ],
            "true_speed": self.true_speed.tolist(),
            **{k: getattr(self, k).tolist() for k in self.ERRORS},
            "reference": self.reference,
            "summary": self.summary(),
            "ranges": {
                f"{k}_{p}pct": self.gait_ranges(k, p / 100)
                for k in ("loo_error", "reference_error")
                for p in (1, 5)
            },
            "all_fit": self.all_fit.to_dict(),
            "stats": self.stats,
        }

    def save(self, directory: str | Path, name: str = "leave_one_out") -> Path:
        """Write ``<name>.json`` and ``<name>.png`` into ``directory``."""
        import matplotlib.pyplot as plt

        d = Path(directory)
        make_folder("directory", directory)
        write_json(d / f"{name}.json", self.to_dict())  # NaN: null, noted
        fig = self.plot()
        with atomic_path(d / f"{name}.png") as tmp:
            fig.savefig(tmp, dpi=120, bbox_inches="tight")
        plt.close(fig)
        return d


def _predict(params, torque, slip, harmonics, true_speed) -> float:
    if params is None:
        return math.nan
    try:
        lc = harmonic_balance(params, torque, slip=slip, harmonics=harmonics)
    except ConvergenceError:
        return math.nan
    return lc.mean_speed / true_speed - 1.0


def leave_one_out(
    limit_cycles: Sequence[LimitCycle],
    mean_speeds: Sequence[float] | None = None,
    settings: LeaveOneOutSettings | None = None,
    **shorthand: Any,
) -> LeaveOneOut:
    """Fit one sleigh without each gait in turn and predict that gait's mean speed.

    Parameters
    ----------
    limit_cycles
        Three or more limit cycles with known forcing.
    mean_speeds
        The true mean speed (18) of each gait [length/time]; default each limit cycle's
        own (needs its ``params``: a harmonic-balance limit cycle of a known truth).
    settings
        The check's settings (:class:`~swimopt.identify.settings.LeaveOneOutSettings`: the
        harmonics of the fits and of the predictions, the slip, the reference gait); None: the
        defaults.
    **shorthand
        Fields of :class:`~swimopt.identify.settings.LeaveOneOutSettings` as keywords
        (``harmonics=1``,
        ``predict_harmonics=2``, ...), replacing those of ``settings``.

    Returns
    -------
    LeaveOneOut
    """
    st = resolve_settings(LeaveOneOutSettings, settings, shorthand, caller="leave_one_out")
    harmonics, predict_harmonics, use_slip = st.harmonics, st.predict_harmonics, st.use_slip
    wall = time.perf_counter()
    if isinstance(limit_cycles, LimitCycle) or not isinstance(limit_cycles, Sequence):
        raise InvalidParameterError("limit_cycles", limit_cycles, "a sequence of LimitCycles")
    n = len(limit_cycles)
    if n < 3:
        raise InvalidParameterError("limit_cycles", n, "at least 3 gaits (2 left in each fit)")
    for g, lc in enumerate(limit_cycles):
        if not isinstance(lc, LimitCycle):
            raise InvalidParameterError(f"limit_cycles[{g}]", lc, "a swimopt LimitCycle")
    if mean_speeds is None:
        if any(lc.params is None for lc in limit_cycles):
            raise InvalidParameterError(
                "mean_speeds", None, "given when a limit cycle has no params (data)"
            )
        truth = np.array([lc.mean_speed for lc in limit_cycles])
    else:
        truth = check_array("mean_speeds", mean_speeds, ndim=1)
        if truth.size != n or np.any(truth == 0):
            raise InvalidParameterError("mean_speeds", mean_speeds, f"{n} nonzero numbers")
    reference = n // 2 if st.reference is None else check_int("reference", st.reference, high=n - 1)
    kw: dict[str, Any] = {"harmonics": harmonics, "use_slip": use_slip}
    slips = [lc.slip if use_slip else None for lc in limit_cycles]
    torques = [lc.torque for lc in limit_cycles]
    all_fit = identify_multi_gait(limit_cycles, **kw)
    # the single-gait fits are judged below by their predictions against the truth
    # (_predict, with predict_harmonics), which supersedes their own K-term bound of it
    single = {**kw, "accuracy": "ignore"}
    ref_fit = identify_surrogate(limit_cycles[reference], **single)
    errors = {k: np.full(n, math.nan) for k in LeaveOneOut.ERRORS}
    for g in range(n):
        rest = [lc for i, lc in enumerate(limit_cycles) if i != g]
        loo = identify_multi_gait(rest, **kw)
        own = identify_surrogate(limit_cycles[g], **single)
        args = (torques[g], slips[g], predict_harmonics, truth[g])
        errors["loo_error"][g] = _predict(loo.params, *args)
        errors["own_error"][g] = _predict(own.params, *args)
        errors["reference_error"][g] = _predict(ref_fit.params, *args)
        errors["all_error"][g] = _predict(all_fit.params, *args)
    return LeaveOneOut(
        # identify_surrogate above raised for any cycle without its torque
        A=np.array([t.A for t in torques]),  # type: ignore[union-attr]
        Omega=np.array([t.Omega for t in torques]),  # type: ignore[union-attr]
        true_speed=truth,
        reference=reference,
        all_fit=all_fit,
        stats={
            "harmonics": all_fit.harmonics,
            "predict_harmonics": predict_harmonics,
            "use_slip": use_slip,
            "wall_time_s": time.perf_counter() - wall,
            "failures": int(sum(np.isnan(v).sum() for v in errors.values())),
        },
        **errors,
    )


def leave_one_out_grid(
    params: SleighParams,
    settings: MultiGaitSettings | None = None,
    *,
    slip: Slip | None = None,
    progress: bool = False,
    **shorthand: Any,
) -> dict[str, LeaveOneOut]:
    """The leave-one-out check (:func:`leave_one_out`) of a known sleigh over a grid of gaits.

    The truth's limit cycles at every gait ``A cos(Omega t)`` of the grid come from harmonic
    balance (``truth_harmonics`` harmonics, with the slip (12)); each fit of ``fits`` then
    runs :func:`leave_one_out` on them, its reference the gait nearest ``reference``.

    Parameters
    ----------
    params
        The truth, the sleigh whose gaits are fitted.
    slip
        Its periodic slip (12), or None (no slip).
    settings
        The grid and the fits (:class:`~swimopt.identify.settings.MultiGaitSettings`); None: the
        defaults.
    progress
        Show a progress bar over the truth's limit cycles.
    **shorthand
        Fields of :class:`~swimopt.identify.settings.MultiGaitSettings` as keywords, replacing those
        of ``settings``.

    Returns
    -------
    dict
        Fit name (``"slip"``, ``"no_slip"``) -> its :class:`LeaveOneOut`.
    """
    from tqdm.auto import tqdm

    st = resolve_settings(MultiGaitSettings, settings, shorthand, caller="leave_one_out_grid")
    if not isinstance(params, SleighParams):
        raise InvalidParameterError("params", params, "a swimopt SleighParams")
    progress = check_bool("progress", progress)
    gaits = st.gaits()
    cycles = [
        harmonic_balance(
            params, CosineTorque(A=A, Omega=W), slip=slip, harmonics=st.truth_harmonics
        )
        for A, W in tqdm(gaits, desc="truth limit cycles", disable=not progress)
    ]
    ref = int(np.argmin([abs(A - st.reference[0]) + abs(W - st.reference[1]) for A, W in gaits]))
    loo = LeaveOneOutSettings(harmonics=st.harmonics, predict_harmonics=st.predict_harmonics)
    return {
        name: leave_one_out(
            cycles, settings=dataclasses.replace(loo, use_slip=name == "slip", reference=ref)
        )
        for name in st.fits
    }
