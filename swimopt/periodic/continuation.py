"""Pseudo-arclength continuation of the forced sleigh's periodic orbits, with special points
and branch switching.

:func:`continuation` follows the periodic orbit of the forced velocity system (7)-(8)
in any scalar of :data:`~swimopt.periodic.arclength.CONTINUATION_PARAMETERS` (the
sleigh's ``m, b, c, I, alpha``, the forcing's ``A, Omega``, the slip's ``A_y, B_y``):
tangent predictor, Newton corrector on the bordered collocation system with CasADi's
Jacobians, adaptive steps under the error control of :mod:`swimopt.periodic.arclength`,
through folds. Along the way the test functions of :mod:`swimopt.periodic.bifurcation`
locate folds (LP), branch points (BP, the sleigh's symmetry-breaking pitchfork among
them), period doublings (PD) and Neimark-Sacker points (NS).
:func:`switch_branch` leaves a symmetric branch at a BP onto the asymmetric (turning)
branch, in either direction, and continues it;
:func:`~swimopt.periodic.bifurcation.bifurcation_curve` follows a BP or PD in two parameters.

Long branches keep a checkpoint (the branch so far, under :data:`CHECKPOINT_KEY`) every
``checkpoint_every`` points in a :class:`~swimopt._checkpoint.CheckpointStore` when given
one (the caller chooses it: no file is opened here), and ``resume=True`` continues from
its last point.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from .._checkpoint import CheckpointStore, read_arrays, write_arrays
from .._settings import resolve_settings
from .._validation import check_bool
from ..errors import ConvergenceError, InvalidParameterError
from ..sleigh.params import CosineTorque, SleighParams, Slip, require, resolve_slip
from .arclength import (
    ContinuationProblem,
    ContinuationSettings,
    _Point,
    _Solver,
    biased_start,
    check_bounds,
    check_direction,
    gait_motion,
    initial_point,
    run_branch,
    start_orbit,
    symmetry_defect,
    wall_clock,
)
from .bifurcation import detect, locate, null_vector, refine_on_symmetric
from .branch import (
    Branch,
    SpecialPoint,
    branch_dataset,
    problem_attrs,
    problem_from_attrs,
    special_point,
)
from .collocation import PeriodicOrbit

__all__ = ["CHECKPOINT_KEY", "continuation", "switch_branch"]

#: the store key of a branch's checkpoint (:func:`continuation` with a ``store``)
CHECKPOINT_KEY = "branch.npz"


class _Recorder:
    """Collects a branch's points and special points (and writes checkpoints)."""

    def __init__(
        self,
        solver: _Solver,
        detect_points: bool,
        store: CheckpointStore | None,
        every: int,
        skip_first: bool = False,
    ) -> None:
        self.solver, self.detect = solver, detect_points
        self.rows: list[dict] = []
        self.unknowns: list[np.ndarray] = []
        self.tangents: list[np.ndarray] = []
        self.special: list[SpecialPoint] = []
        self.store, self.every, self.skip = store, every, skip_first
        self.wall0 = wall_clock()
        self.status = "running"
        self.rejoin = False
        self.notes: list[str] = []

    def add(self, point: _Point) -> None:
        row: dict[str, Any] = dict(gait_motion(point.w, self.solver.problem, point.lam))
        row |= {
            "parameter": point.lam,
            "step": point.step,
            "newton_iterations": point.iterations,
            "mu": point.mu,
        }
        self.rows.append(row)
        self.unknowns.append(point.w.copy())
        self.tangents.append(point.t.copy())

    def __call__(self, previous: _Point, point: _Point) -> str | None:
        stop = None
        if self.detect and not self.skip:
            for kind in detect(previous, point, self.solver):
                try:
                    sp = locate(self.solver, previous, point, kind, len(self.rows) - 1)
                except ConvergenceError as exc:  # keep the branch; say what was not located
                    self.notes.append(
                        f"{kind} between points {len(self.rows) - 1} and "
                        f"{len(self.rows)} not located: {exc}"
                    )
                    continue
                if sp is not None and kind == "BP" and self.rejoin:
                    # an asymmetric branch meeting the symmetric one: locate the point on
                    # the symmetric branch (regular there) and end this branch
                    refined = refine_on_symmetric(self.solver, sp)
                    sp = refined if refined is not None else sp
                    stop = (
                        f"rejoined the symmetric branch at the BP {sp.parameter} = {sp.value:.12g}"
                    )
                if sp is not None:
                    self.special.append(sp)
        self.skip = False
        self.add(point)
        if self.store is not None and len(self.rows) % self.every == 0:
            self.save()
        return stop

    def save(self) -> None:
        """The branch so far into the store, as one blob (replaced atomically)."""
        assert self.store is not None
        columns = [k for k in self.rows[0] if k != "mu"]
        arrays: dict[str, Any] = {
            "problem": np.array(json.dumps(problem_attrs(self.solver.problem))),
            "columns": np.array(json.dumps(columns)),
            "special": np.array(json.dumps([sp.to_dict() for sp in self.special])),
            "notes": np.array(json.dumps(self.notes)),
            "mu": np.array([r["mu"] for r in self.rows]),
            "unknowns": np.asarray(self.unknowns),
            "tangents": np.asarray(self.tangents),
        }
        arrays |= {f"row_{k}": np.array([r[k] for r in self.rows]) for k in columns}
        for i, sp in enumerate(self.special):
            arrays[f"special_w{i}"], arrays[f"special_t{i}"] = sp.unknowns, sp.tangent
        write_arrays(self.store, CHECKPOINT_KEY, arrays)

    def branch(self, status: str) -> Branch:
        ds = branch_dataset(self.solver.problem, self.rows, self.unknowns, self.tangents)
        ds.attrs["notes"] = json.dumps(self.notes)
        return Branch(
            self.solver.problem, ds, tuple(self.special), status, wall_clock() - self.wall0
        )

    def last_point(self) -> _Point:
        w, t = self.unknowns[-1], self.tangents[-1]
        r = self.rows[-1]
        return _Point(w, float(r["parameter"]), t, np.asarray(r["mu"]), 0, float(r["step"]))


def _same_problem(a: ContinuationProblem, b: ContinuationProblem) -> bool:
    """The same problem up to the last bit of ``alpha = I + m b^2`` (a saved problem is
    rebuilt from ``I``, which may move ``alpha`` by one rounding)."""
    keys = ("parameter", "intervals", "degree", "scheme", "offset", "periods")
    if any(getattr(a, k) != getattr(b, k) for k in keys):
        return False
    return bool(np.allclose(a.p(), b.p(), rtol=1e-14, atol=0.0))


def _resumed(recorder: _Recorder, store: CheckpointStore) -> bool:
    """Load a checkpoint of the same problem from ``store`` into ``recorder``; ``True``
    when loaded (False: the store holds none)."""
    data = read_arrays(store, CHECKPOINT_KEY)
    if data is None:
        return False
    where = f"{store!r}[{CHECKPOINT_KEY!r}]"
    try:
        old = problem_from_attrs(json.loads(str(data["problem"])))
        columns = json.loads(str(data["columns"]))
        special = json.loads(str(data["special"]))
    except (KeyError, ValueError, TypeError):
        raise InvalidParameterError(
            "store", where, "a branch checkpoint (delete it to start over)"
        ) from None
    if not _same_problem(old, recorder.solver.problem):
        raise InvalidParameterError(
            "store", where, "a checkpoint of a branch of the same problem (or none)"
        )
    for i in range(data["unknowns"].shape[0]):
        row = {k: data[f"row_{k}"][i].item() for k in columns}
        row["mu"] = data["mu"][i]
        recorder.rows.append(row)
        recorder.unknowns.append(np.asarray(data["unknowns"][i]))
        recorder.tangents.append(np.asarray(data["tangents"][i]))
    recorder.special = [
        special_point(sp, data[f"special_w{i}"], data[f"special_t{i}"])
        for i, sp in enumerate(special)
    ]
    recorder.notes = list(json.loads(str(data["notes"])))
    return True


def continuation(
    params: SleighParams,
    torque: CosineTorque,
    parameter: str,
    bounds: tuple[float, float],
    settings: ContinuationSettings | None = None,
    *,
    slip: Slip | None = None,
    start: PeriodicOrbit | None = None,
    direction: int = 1,
    progress: bool = False,
    store: CheckpointStore | None = None,
    resume: bool = False,
    offset: float = 0.0,
    **shorthand: Any,
) -> Branch:
    """The branch of periodic orbits through the problem's orbit, in one parameter.

    Parameters
    ----------
    params, torque
        The sleigh and its forcing ``A cos(Omega t)`` at the start.
    parameter
        The continuation parameter, one of
        :data:`~swimopt.periodic.arclength.CONTINUATION_PARAMETERS`.
    bounds
        ``(low, high)`` of the parameter, containing its start value: the branch ends
        on leaving it.
    slip
        The prescribed slip (12), or ``None`` for ``u_y = 0``.
    start
        The first orbit (velocity system), re-solved on the branch's mesh; by default
        from harmonic balance.
    settings
        The mesh, step control, stopping, detection and checkpoint interval
        (:class:`~swimopt.periodic.arclength.ContinuationSettings`; default its defaults).
    direction
        +1 or -1: the sense of the parameter at the start.
    progress
        A tqdm bar over the points.
    store
        Where the branch so far is kept (every ``settings.checkpoint_every`` points and at
        the end, under :data:`CHECKPOINT_KEY`), or None.
    resume
        Continue from the store's checkpoint (the same problem) instead of starting over
        (a store without one starts over).
    offset
        A constant bias torque [torque] added to the forcing: breaks the half-period
        symmetry (an imperfect pitchfork unfolds into a fold and a smooth branch).
    **shorthand
        Fields of :class:`~swimopt.periodic.arclength.ContinuationSettings` as keywords
        (``intervals=40``, ``max_points=80``).

    Returns
    -------
    Branch
        Its ``status`` says why it ended: a bound, ``max_points``, or the step control
        failing at ``min_step``.

    Raises
    ------
    InvalidParameterError
        For bad arguments (naming the argument, its value and the accepted range).
    ConvergenceError
        When the start orbit cannot be solved.
    """
    settings = resolve_settings(ContinuationSettings, settings, shorthand, caller="continuation")
    require("params", params, SleighParams)
    require("torque", torque, CosineTorque)
    problem = ContinuationProblem(
        params,
        torque,
        resolve_slip(slip),
        parameter,
        settings.intervals,
        settings.degree,
        settings.scheme,
        offset,
    )
    bounds = check_bounds(bounds, problem.value)
    direction = check_direction(direction)
    check_bool("progress", progress)
    check_bool("resume", resume)
    if store is not None and not isinstance(store, CheckpointStore):
        raise InvalidParameterError("store", type(store).__name__, "a CheckpointStore or None")
    if resume and store is None:
        raise InvalidParameterError("resume", resume, "False unless a store is given")
    solver = _Solver(problem, settings, False)
    w = start_orbit(problem, start, settings.tol).unknowns
    if problem.offset != 0.0:
        w = biased_start(solver, w)
    # a symmetric start stays on the symmetric branch (projected corrector), so the
    # corrector does not wander onto a bifurcating branch near a pitchfork
    scale = 1.0 + float(np.max(np.abs(w)))
    solver.symmetric = (
        problem.offset == 0.0
        and symmetry_defect(w, problem.intervals, problem.degree) < 1e-7 * scale
    )
    recorder = _Recorder(solver, settings.detect_points, store, settings.checkpoint_every)
    if resume and store is not None and _resumed(recorder, store):
        first = recorder.last_point()
    else:
        first = initial_point(solver, w, direction)
        recorder.add(first)
    remaining = settings.max_points - len(recorder.rows) + 1
    status = "max_points reached"
    if remaining > 1:
        status = run_branch(
            solver,
            first,
            settings.step,
            bounds,
            on_point=recorder,
            progress=progress,
            max_points=remaining,
        )
    branch = recorder.branch(status)
    if store is not None:
        recorder.save()
    return branch


def _doubled(branch: Branch, point: SpecialPoint, settings: ContinuationSettings):
    """The period-doubled problem at a PD (``2 N`` intervals over ``2 T``), the orbit
    repeated twice on it and the old tangent likewise: there the PD is a branch point
    (the multiplier -1 of ``M`` is +1 of ``M^2``)."""
    import dataclasses

    problem = branch.problem
    if problem.periods != 1 or 2 * problem.intervals > 2000:
        raise InvalidParameterError(
            "point",
            f"PD on a branch of {problem.periods} periods, {problem.intervals} intervals",
            "a PD of a one-period branch of at most 1000 intervals",
        )
    doubled = dataclasses.replace(problem, intervals=2 * problem.intervals, periods=2)
    solver = _Solver(doubled, settings, False)
    w2 = np.concatenate([point.unknowns, point.unknowns])
    t = point.tangent
    t2 = np.concatenate([t[:-1], t[:-1], t[-1:]])
    return solver, w2, t2 / solver.norm(t2)


def switch_branch(
    branch: Branch,
    point: SpecialPoint,
    *,
    direction: int = 1,
    bounds=None,
    step: float | None = None,
    settings: ContinuationSettings | None = None,
    progress: bool = False,
    rejoin: bool = True,
) -> Branch:
    """Leave ``branch`` at a branch point (or a period doubling) onto the other branch
    through it and continue it.

    At a PD the orbit is repeated on a mesh of twice the intervals over two periods
    (:class:`~swimopt.periodic.arclength.ContinuationProblem` ``periods=2``), where the
    multiplier -1 is +1 of the doubled monodromy and the PD a branch point: the same
    switch then starts the period-doubled branch (its ``period`` is ``2 T``).

    At a BP the kernel of ``g_w`` is the critical Floquet eigenvector propagated over the
    period (:func:`~swimopt.periodic.bifurcation.null_vector`); made orthogonal (in the
    branch metric) to the old tangent, it is the new branch's tangent at a symmetric
    pitchfork (the bifurcating branch leaves with ``d lambda = 0``). The new branch
    starts at the BP along ``direction`` times that vector (the two halves of a
    pitchfork are mirror images, ``omega -> -omega``: they turn in opposite senses),
    with detection of further special points from its second step.

    Parameters
    ----------
    branch, point
        The branch and one of its ``BP`` or ``PD`` points.
    direction
        +1 or -1: which side of the BP.
    bounds
        ``(low, high)`` of the parameter; by default the range of ``branch`` widened by
        its own width on both sides.
    step
        The first step (default: the branch settings' step).
    settings
        Step control; default :class:`~swimopt.periodic.arclength.ContinuationSettings`.
    progress
        A tqdm bar.
    rejoin
        End the new branch at the next BP, where it meets a symmetric branch again (the
        sleigh's turning branch joins its two pitchforks); that BP is located on the
        symmetric branch through the meeting point, where the problem is regular
        (:func:`~swimopt.periodic.bifurcation.refine_on_symmetric`).

    Returns
    -------
    Branch
        The new branch; its first point is the BP and its special points start with it.
    """
    require("branch", branch, Branch)
    if not isinstance(point, SpecialPoint) or point.kind not in ("BP", "PD"):
        raise InvalidParameterError("point", point, "a BP or PD SpecialPoint of the branch")
    direction = check_direction(direction)
    check_bool("rejoin", rejoin)
    settings = ContinuationSettings() if settings is None else settings
    require("settings", settings, ContinuationSettings)
    if bounds is None:
        v = branch.values
        width = float(v.max() - v.min()) or 1.0
        bounds = (float(v.min()) - width, float(v.max()) + width)
    bounds = check_bounds(bounds, point.value)
    h = settings.step if step is None else float(step)
    if not (math.isfinite(h) and h > 0):
        raise InvalidParameterError("step", step, "> 0")
    if point.kind == "PD":
        solver, w0, t_old = _doubled(branch, point, settings)
        rejoin = False  # the doubled branch's own BPs are other PDs: keep going
    else:
        solver, w0, t_old = _Solver(branch.problem, settings, False), point.unknowns, point.tangent
    phi = np.append(null_vector(solver, w0, point.value), 0.0)
    phi -= float(np.sum(solver.weights * phi * t_old)) * t_old
    norm = solver.norm(phi)
    if not norm > 0:
        raise ConvergenceError(
            "the second direction at the branch point",
            status="zero",
            hint="the point is not a simple branch point",
        )
    phi *= direction / norm
    first = solver.point(np.append(w0, point.value), phi)
    recorder = _Recorder(solver, True, None, 1, skip_first=True)
    recorder.rejoin = rejoin
    recorder.add(first)
    recorder.special.append(point)
    status = run_branch(solver, first, h, bounds, on_point=recorder, progress=progress)
    return recorder.branch(status)
