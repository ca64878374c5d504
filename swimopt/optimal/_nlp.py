"""The two CasADi seams of :mod:`swimopt.optimal`: the sleigh's right-hand side and the solve.

Everything symbolic in this package goes through two functions, so that moving to the
project's single CasADi boundary (``swimopt/_symbolic.py``) is a local change:

* :func:`_sleigh_rhs` -- eqs. (7)-(11) plus the rotor, on CasADi symbols, from the
  equations written once in :mod:`swimopt.sleigh.model`;
* :func:`_solve` -- one IPOPT call with the package's defaults and its failure policy
  (a failed solve raises :class:`~swimopt.errors.ConvergenceError`, never returns NaN).

The rotor model (documented once, here). The motor sits between the body and a
reaction wheel of spin inertia ``I_r`` mounted on its own centre (so its mass is part
of the sleigh's ``m`` and ``alpha``, and only its spin is extra). The torque ``tau`` of
the sleigh equations is the torque the motor applies to the body; by reaction it applies
``-tau`` to the rotor, whose absolute angular velocity ``Omega_r`` therefore obeys

    I_r dOmega_r/dt = -tau,    i.e.  I_r d(phi_dot_rel)/dt = -tau - I_r domega/dt,

with ``phi_dot_rel = Omega_r - omega`` the rotor's speed relative to the body (what a
motor's speed limit bounds). In a gait the rotor oscillates about rest relative to the
body, ``mean(phi_dot_rel) = 0`` (this fixes the otherwise free level of its speed).
The mechanical power the motor delivers is the torque it applies to the rotor times the
relative speed,

    P = (-tau) (Omega_r - omega) = tau (omega - Omega_r)               [torque rad/time]

(i.e. "torque times (rotor speed - body speed)" with the torque taken on the rotor).
Without a rotor model the rotor is taken as infinitely heavy and at rest, ``P = tau
omega``: the power delivered to the body. In a periodic gait ``mean(tau) = 0`` (the
rotor speed must be periodic too), so ``mean(tau Omega_r) = mean(I_r Omega_r
dOmega_r/dt) = 0`` and both models give the same mean power; they differ when
negative power is counted as lost.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from functools import lru_cache
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from .._ccompile import cache_directory
from .._symbolic import (
    OPTIMAL_PHYSICAL,
    Expr,
    NLPSolver,
    ParameterFields,
    ParameterLayout,
    nlp_solver,
    slip_velocity,
)
from ..errors import ConvergenceError
from ..sleigh.model import pose_rhs, velocity_rhs

__all__ = [
    "IPOPT_OPTIONS",
    "NLP_CACHE",
    "_nlpsol",
    "_sleigh_rhs",
    "_solve",
    "cached_functions",
    "replay_interval",
    "replay_layout",
]

#: The physical parameter names of every NLP in this package (the layout is
#: :data:`swimopt._symbolic.OPTIMAL_PHYSICAL`; this tuple of its names stays importable)
PHYSICAL = OPTIMAL_PHYSICAL.names
#: the parameters of eqs. (7)-(11) themselves (the slip enters through ``u_y``)
PHYSICAL_RHS = ("m", "b", "c", "alpha")

#: what the right-hand sides take as the sleigh's parameters: named fields (a layout's
#: :class:`~swimopt._symbolic.ParameterFields` or a dict), or ``(m, b, c, alpha, ...)`` in order
Physical = ParameterFields | Mapping[str, Expr] | Sequence[Expr] | ca.SX

#: This package's IPOPT settings on top of the defaults of :func:`swimopt._symbolic.nlp_solver`
#: (collocation NLPs of a few thousand unknowns: the adaptive barrier update converges in
#: fewer iterations than the monotone default).
IPOPT_OPTIONS = {"ipopt.mu_strategy": "adaptive"}


def _sleigh_rhs(
    x: ca.SX,
    tau: Expr,
    u_y: Expr,
    du_y: Expr,
    phys: Physical,
    *,
    rotor_inertia: Expr | None = None,
) -> list[Expr]:
    """``dx/dt`` of the state ``(u_x, omega, theta, [Omega_r])``, eqs. (7)-(8), (11) + rotor.

    Parameters
    ----------
    x
        ``(u_x, omega, theta)`` or, with a rotor, ``(u_x, omega, theta, Omega_r)``.
    tau
        The motor torque on the body [torque].
    u_y, du_y
        The prescribed slip (12) and its time derivative at this instant.
    phys
        The sleigh's ``m, b, c, alpha``: named fields (e.g. a layout's
        :class:`~swimopt._symbolic.ParameterFields`) or a sequence in that order (symbols
        or numbers).
    rotor_inertia
        ``I_r`` (symbol or number) when the rotor's absolute speed is a state.

    Returns
    -------
    list
        The derivatives, in the state's order.
    """
    m, b, c, alpha = _physical(phys)
    du_x, domega = velocity_rhs(x[0], x[1], tau, u_y, du_y, m=m, b=b, c=c, alpha=alpha)
    out = [du_x, domega, x[1]]  # eq. (11): theta' = omega
    if rotor_inertia is not None:
        out.append(-tau / rotor_inertia)  # I_r dOmega_r/dt = -tau (reaction on the rotor)
    return out


def _physical(phys: Physical) -> tuple[Expr, Expr, Expr, Expr]:
    """``(m, b, c, alpha)`` of named fields or of a sequence in :data:`PHYSICAL_RHS` order."""
    if isinstance(phys, ParameterFields | Mapping):
        m, b, c, alpha = (phys[k] for k in PHYSICAL_RHS)
    else:  # a sequence (or a CasADi column) in order, possibly longer
        m, b, c, alpha, *_ = ca.vertsplit(phys) if isinstance(phys, ca.SX) else phys
    return m, b, c, alpha


def _pose_rate(x: ca.SX, u_y: Expr, phys: Physical) -> tuple[Expr, Expr]:
    """``(dx/dt, dy/dt)`` of the centre of mass, eqs. (9)-(10)."""
    _, b, _, _ = _physical(phys)
    dx, dy, _ = pose_rhs(x[0], x[1], x[2], u_y, b=b, cos=ca.cos, sin=ca.sin)
    return dx, dy


def _nlpsol(name: str, nlp: dict, options: dict | None = None) -> NLPSolver:
    """This package's NLP solver: the project's one constructor, with IPOPT at tolerance
    1e-10 and 400 iterations unless ``options`` override them."""
    return nlp_solver(
        name,
        nlp,
        tol=1e-10,
        constr_viol_tol=1e-10,
        max_iter=400,
        options=IPOPT_OPTIONS | (options or {}),
    )


def _solve(
    solver: NLPSolver, *, what: str, hint: str, **args: np.ndarray
) -> tuple[np.ndarray, dict]:
    """Run ``solver`` and apply the failure policy.

    Parameters
    ----------
    solver
        From :func:`_nlpsol`.
    what
        What is being solved (for the error message).
    hint
        What the user can try when it fails.
    **args
        ``x0, p, lbx, ubx, lbg, ubg`` of the CasADi call (internal use only).

    Returns
    -------
    (x, stats)
        The solution and ``{"status", "iterations", "wall_time_s", "objective"}``.

    Raises
    ------
    ConvergenceError
        When IPOPT does not report success or the solution is not finite.
    """
    wall = time.perf_counter()
    sol = solver.solve(**args)
    wall = time.perf_counter() - wall
    stats = {
        "status": sol.return_status,
        "iterations": sol.iterations,
        "wall_time_s": wall,
        "objective": sol.f,
    }
    if not sol.ok:
        raise ConvergenceError(
            f"{what}: {sol.status.message}",
            status=f"ipopt: {sol.return_status}",
            hint=hint,
            stats=stats,
        )
    return sol.x, stats


# --------------------------------------------------------------------------- disk cache
#: keep built NLPs on disk (:func:`cached_functions`); False builds every one in memory
NLP_CACHE = True
#: the most bytes the NLP disk cache keeps: writing an entry removes the least recently used
#: ones beyond it (every change to :data:`NLP_SOURCES` or to CasADi's version makes new
#: entries, 1-8 MB each; a developer's cache had grown to 1.4 GB)
NLP_CACHE_MAX_BYTES = 512 * 2**20
#: the modules whose code shapes a built NLP (its equations, mesh, options and layouts): a
#: change to any of them is a new cache key, so a stale entry is never loaded
NLP_SOURCES = (
    "swimopt.optimal._transcription",
    "swimopt.optimal._nlp",
    "swimopt._symbolic",
    "swimopt.sleigh.model",
    "swimopt.periodic.collocation",
)
_MAGIC = "swimopt-nlp-cache 1"

Built = ca.Function | ca.DM


def _sources_digest() -> str:
    """The sha256 of :data:`NLP_SOURCES`' code (each module is imported by then)."""
    h = hashlib.sha256()
    for name in NLP_SOURCES:
        module = sys.modules.get(name)
        origin = getattr(module, "__file__", None)
        h.update(name.encode())
        if origin is not None:
            h.update(Path(origin).read_bytes())
    return h.hexdigest()


def _encode(obj: Built) -> str:
    s = ca.StringSerializer()
    s.pack(obj)
    return s.encode()


def _decode(text: str) -> Built:
    return ca.StringDeserializer(text).unpack()


def _read_entry(path: Path, key: str) -> dict[str, Built] | None:
    """The objects of a cache entry, or None when it is absent, foreign (another key) or
    corrupt (a wrong checksum: checked before CasADi reads a byte of it)."""
    try:
        header, _, body = path.read_text(encoding="ascii").partition("\n")
        meta = json.loads(header)
        if meta.get("magic") != _MAGIC or meta.get("key") != key:
            return None
        if hashlib.sha256(body.encode("ascii")).hexdigest() != meta.get("sha256"):
            return None
        chunks = json.loads(body)
        return {name: _decode(text) for name, text in chunks.items()}
    except (OSError, ValueError, UnicodeError, RuntimeError, TypeError, AttributeError):
        return None


def _write_entry(path: Path, key: str, objects: Mapping[str, Built]) -> None:
    """Write atomically: a temporary file in the same folder renamed into place (a
    concurrent process sees the whole entry or none); a failed write only skips the cache."""
    body = json.dumps({name: _encode(obj) for name, obj in objects.items()})
    meta = {"magic": _MAGIC, "key": key, "sha256": hashlib.sha256(body.encode()).hexdigest()}
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        with os.fdopen(fd, "w", encoding="ascii") as f:
            f.write(json.dumps(meta) + "\n" + body)
        os.replace(tmp, path)
    except OSError:  # a read-only or full cache: the NLP is still built, just not kept
        return


def cached_functions(
    name: str, key: str, build: Callable[[], Mapping[str, Built]]
) -> dict[str, Built]:
    """Built CasADi objects (an NLP solver, its helper Functions, its bound vectors) from the
    disk cache, or ``build()`` and keep them there.

    Building the gait NLP (its expression graph and ``nlpsol``) is most of a cold
    :func:`~swimopt.optimal.optimize_gait` (issue 22: measured 2.8 s against 0.44 s to load
    it). An entry is keyed by ``key`` (what shapes the NLP: its structure), CasADi's version
    and the code of :data:`NLP_SOURCES`; it lives under the compile cache
    (:func:`swimopt._ccompile.cache_directory`, ``nlp/``), is written atomically, and an
    absent, foreign or corrupt entry is rebuilt and rewritten. Nothing is downloaded.

    Parameters
    ----------
    name
        The entry's file name stem (the NLP's name).
    key
        What shapes the built objects besides the code (e.g. ``repr`` of a structure).
    build
        Builds the objects: name -> ``casadi.Function`` or ``casadi.DM``.

    Returns
    -------
    dict
        name -> the built or loaded object.
    """
    if not NLP_CACHE:
        return dict(build())
    full = json.dumps([key, ca.CasadiMeta.version(), _sources_digest()])
    digest = hashlib.sha256(full.encode()).hexdigest()[:20]
    path = cache_directory() / "nlp" / f"{name}_{digest}.json"
    found = _read_entry(path, full)
    if found is not None:
        try:
            os.utime(path)  # used now: the last the pruning removes
        except OSError:
            pass
        return found
    objects = dict(build())
    _write_entry(path, full, objects)
    _prune(path.parent, keep=path)
    return objects


def _prune(folder: Path, *, keep: Path) -> None:
    """Remove the least recently used entries of ``folder`` (by modification time, which a
    read refreshes) until it holds at most :data:`NLP_CACHE_MAX_BYTES`; ``keep`` stays. A
    file another process removes or reads meanwhile is skipped (a reader of a removed entry
    rebuilds it)."""
    entries = []
    for f in folder.glob("*.json"):
        try:
            st = f.stat()
        except OSError:
            continue
        entries.append((st.st_mtime, st.st_size, f))
    total = sum(size for _, size, _ in entries)
    for _, size, f in sorted(entries):
        if total <= NLP_CACHE_MAX_BYTES:
            return
        if f == keep:
            continue
        try:
            f.unlink()
        except OSError:
            continue
        total -= size


# --------------------------------------------------------------------------- the replay
def replay_layout(control: str, K: int) -> ParameterLayout:
    """The parameters of one interval of the replay (:func:`replay_interval`): the physical
    block, the gait frequency ``Omega``, the interval's start ``t_start`` and length ``h``
    [time], and the torque's coefficients ``coef`` (piecewise: the interval's torque; cosine:
    ``A``; Fourier: ``(a_1..a_K, b_1..b_K)``)."""
    n_coef = 2 * K if control == "fourier" else 1
    return OPTIMAL_PHYSICAL.extend(("Omega", 1), ("t_start", 1), ("h", 1), ("coef", n_coef))


@lru_cache(maxsize=16)
def replay_interval(control: str, K: int, rtol: float, atol: float) -> ca.Function:
    """CVODES over one mesh interval of a gait: ``(x0, p) -> xf`` of the state ``(u_x,
    omega, x, y, theta)``, eqs. (7)-(11), driven by the gait's exact waveform (``p`` in
    :func:`replay_layout`; the interval is scaled to ``[0, 1]``).

    The accuracy check of :func:`~swimopt.optimal.optimize_gait` replays with it (CasADi's
    own integrator, already loaded: scipy's import was most of a cold gait's replay);
    :func:`~swimopt.optimal.simulate_gait` stays scipy's DOP853.
    """
    L = replay_layout(control, K)
    y, s, p = ca.SX.sym("y", 5), ca.SX.sym("s"), L.symbol()
    q = L.unpack(p)
    t = q.t_start + q.h * s
    if control == "piecewise":
        tau = q.coef
    elif control == "cosine":
        tau = q.coef * ca.cos(q.Omega * t)
    else:
        a, b = ca.vertsplit(q.coef, [0, K, 2 * K])
        harmonics = ca.DM(np.arange(1, K + 1))
        tau = ca.dot(a, ca.cos(harmonics * q.Omega * t)) + ca.dot(
            b, ca.sin(harmonics * q.Omega * t)
        )
    u_x, omega, _, _, theta = ca.vertsplit(y)
    u_y, du_y = slip_velocity(q.A_y, q.B_y, ca.sin(q.Omega * t), ca.cos(q.Omega * t), q.Omega)
    du_x, domega = velocity_rhs(u_x, omega, tau, u_y, du_y, m=q.m, b=q.b, c=q.c, alpha=q.alpha)
    dx, dy, dth = pose_rhs(u_x, omega, theta, u_y, b=q.b, cos=ca.cos, sin=ca.sin)
    ode = q.h * ca.vertcat(du_x, domega, dx, dy, dth)
    opts: dict[str, Any] = {
        "abstol": atol,
        "reltol": rtol,
        "max_num_steps": 100000,
        "linear_multistep_method": "adams",
        "disable_internal_warnings": True,
    }
    dae = {"x": y, "p": p, "t": s, "ode": ode}
    return ca.integrator("gait_replay", "cvodes", dae, 0.0, 1.0, opts)
