"""Checkpoints of a free-swimming run: everything needed to continue it bit for bit.

A checkpoint is one ``.npz`` blob (no pickles) under the key :data:`FILE_NAME` of a
:class:`~swimopt._checkpoint.CheckpointStore`, holding the flow state
(:class:`~swimopt.foil.solver.FlowState`: wake, singularity strengths, surface potential, the
last wake panel and the body kinematics), the body velocities of the last two steps, the pose,
the coupling Jacobian, the time series recorded so far, the controller's samples (the plant
states it was called with, replayed on resume to rebuild its internal state) and the run's
settings as JSON, compared on load so that a checkpoint of another run is never continued.
The store replaces the blob atomically, so an interruption while writing leaves the previous
checkpoint intact; this module opens no file itself.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._checkpoint import CheckpointStore, read_arrays, write_arrays
from ..errors import InvalidParameterError
from .motion import BodyKinematics
from .record import FreeSwimRecord
from .solver import FlowState

__all__ = ["FILE_NAME", "Checkpoint", "load", "save"]

FILE_NAME = "free_swim_checkpoint.npz"
_KIN = ("t", "x", "y", "theta", "u", "v", "omega", "du", "dv", "domega")


@dataclass
class Checkpoint:
    """The state of a free-swimming run after step ``k``: what :func:`save` writes and
    :func:`load` returns.

    Attributes
    ----------
    flow
        The flow state after step ``k``.
    V_prev, V_prev2
        Body velocities ``(u, v, omega)`` of steps ``k`` and ``k - 1`` (m/s, rad/s).
    pose
        ``(x, y, theta)`` after step ``k`` (m, m, rad).
    k
        Steps done.
    J
        The coupling's last Jacobian, or None.
    rec
        The series recorded so far (its ``meta`` included).
    samples
        The controller's samples ``(t, u_x, omega, x, y, theta)``.
    extra
        Further named arrays (the phase Jacobians, the held wake induction).
    """

    flow: FlowState
    V_prev: np.ndarray
    V_prev2: np.ndarray
    pose: tuple[float, float, float]
    k: int
    J: np.ndarray | None
    rec: FreeSwimRecord
    samples: list[tuple[float, ...]]
    extra: dict[str, np.ndarray] = field(default_factory=dict)


def _settings_json(settings: dict[str, Any]) -> str:
    return json.dumps(settings, sort_keys=True, default=float)


def save(store: CheckpointStore, settings: dict[str, Any], state: Checkpoint) -> None:
    """Write ``state`` of the run with ``settings`` into ``store`` (key :data:`FILE_NAME`)."""
    flow, k = state.flow, state.k
    kin = flow.kinematics
    kin_vec = np.array([getattr(kin, n) for n in _KIN]) if kin is not None else np.zeros(0)
    arrays: dict[str, Any] = {
        "settings": np.array(_settings_json(settings)),
        "meta": np.array(json.dumps(state.rec.meta, default=float)),
        "flow_scalars": np.array([flow.t, flow.step, flow.gamma, flow.kutta_jump]),
        "wake_panel": np.array([flow.wake_panel]),
        "wake_z": flow.wake_z,
        "wake_gamma": flow.wake_gamma,
        "wake_velocity": flow.wake_velocity,
        "sigma": flow.sigma,
        "phi": flow.phi,
        "kinematics": kin_vec,
        "V_prev": np.asarray(state.V_prev),
        "V_prev2": np.asarray(state.V_prev2),
        "pose": np.asarray(state.pose),
        "k": np.array(k),
        "J": np.zeros(0) if state.J is None else state.J,
        "samples": np.asarray(state.samples, dtype=float).reshape(-1, 6),
    }
    arrays.update({f"rec_{name}": arr[: k + 1] for name, arr in state.rec.a.items()})
    arrays.update({f"extra_{name}": np.asarray(a) for name, a in state.extra.items()})
    write_arrays(store, FILE_NAME, arrays)


def _check_settings(store: CheckpointStore, stored: str, settings: dict[str, Any]) -> None:
    if stored != _settings_json(settings):
        a, b = json.loads(stored), json.loads(_settings_json(settings))
        diff = sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
        raise InvalidParameterError(
            "checkpoint",
            f"{store!r}[{FILE_NAME!r}]",
            f"a checkpoint of the same run (settings differ in: {', '.join(diff)})",
        )


def load(store: CheckpointStore, settings: dict[str, Any]) -> Checkpoint:
    """Read the checkpoint written by :func:`save` for a run with the same ``settings``.

    Raises
    ------
    InvalidParameterError
        If there is none, if the blob is not a checkpoint, or if it belongs to a run with
        other settings.
    """
    d = read_arrays(store, FILE_NAME)
    if d is None or "settings" not in d:
        raise InvalidParameterError("checkpoint", f"{store!r}[{FILE_NAME!r}]", "a checkpoint")
    _check_settings(store, str(d["settings"]), settings)
    fs = d["flow_scalars"]
    kv = d["kinematics"]
    kin = BodyKinematics(**dict(zip(_KIN, map(float, kv), strict=True))) if kv.size else None
    flow = FlowState(
        t=float(fs[0]),
        step=int(fs[1]),
        wake_z=d["wake_z"].copy(),
        wake_gamma=d["wake_gamma"].copy(),
        wake_velocity=d["wake_velocity"].copy(),
        gamma=float(fs[2]),
        sigma=d["sigma"].copy(),
        phi=d["phi"].copy(),
        kutta_jump=float(fs[3]),
        wake_panel=complex(d["wake_panel"][0]),
        kinematics=kin,
    )
    k = int(d["k"])
    rec = FreeSwimRecord(k)
    for name in rec.a:
        rec.a[name] = d[f"rec_{name}"].copy()
    rec.meta = json.loads(str(d["meta"]))
    x, y, theta = map(float, d["pose"])
    return Checkpoint(
        flow=flow,
        V_prev=d["V_prev"].copy(),
        V_prev2=d["V_prev2"].copy(),
        pose=(x, y, theta),
        k=k,
        J=d["J"].copy() if d["J"].size else None,
        rec=rec,
        samples=[tuple(map(float, row)) for row in d["samples"]],
        extra={name[6:]: d[name].copy() for name in d if name.startswith("extra_")},
    )
