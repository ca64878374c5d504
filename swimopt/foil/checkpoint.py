"""Checkpoints of a free-swimming run: everything needed to continue it bit for bit.

A checkpoint is one ``.npz`` file (no pickles) holding the flow state
(:class:`~swimopt.foil.solver.FlowState`: wake, singularity strengths, surface potential, the
last wake panel and the body kinematics), the body velocities of the last two steps, the pose,
the coupling Jacobian, the time series recorded so far, the controller's samples (the plant
states it was called with, replayed on resume to rebuild its internal state) and the run's
settings as JSON, compared on load so that a checkpoint of another run is never continued.
It is written to a temporary file and renamed, so an interruption while writing leaves the
previous checkpoint intact.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from ..errors import InvalidParameterError
from .motion import BodyKinematics
from .record import FreeSwimRecord
from .solver import FlowState

__all__ = ["FILE_NAME", "load", "save"]

FILE_NAME = "free_swim_checkpoint.npz"
_KIN = ("t", "x", "y", "theta", "u", "v", "omega", "du", "dv", "domega")


def _settings_json(settings: dict) -> str:
    return json.dumps(settings, sort_keys=True, default=float)


def save(path: Path, settings: dict, flow: FlowState, V_prev, V_prev2, pose, k: int, J, rec,
         samples, extra: dict[str, np.ndarray] | None = None) -> Path:  # fmt: skip
    """Write the checkpoint atomically; returns its path.

    ``extra``: further named arrays (e.g. the held wake induction's state), stored with an
    ``extra_`` prefix and returned by :func:`load`.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    kin = flow.kinematics
    kin_vec = np.array([getattr(kin, n) for n in _KIN]) if kin is not None else np.zeros(0)
    arrays = {f"rec_{name}": arr[: k + 1] for name, arr in rec.a.items()}
    arrays.update({f"extra_{name}": np.asarray(a) for name, a in (extra or {}).items()})
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez(
        tmp,
        settings=np.array(_settings_json(settings)),
        meta=np.array(json.dumps(rec.meta, default=float)),
        flow_scalars=np.array([flow.t, flow.step, flow.gamma, flow.kutta_jump]),
        wake_panel=np.array([flow.wake_panel]),
        wake_z=flow.wake_z, wake_gamma=flow.wake_gamma, wake_velocity=flow.wake_velocity,
        sigma=flow.sigma, phi=flow.phi, kinematics=kin_vec,
        V_prev=np.asarray(V_prev), V_prev2=np.asarray(V_prev2), pose=np.asarray(pose),
        k=np.array(k), J=np.zeros(0) if J is None else J,
        samples=np.asarray(samples, dtype=float).reshape(-1, 6), **arrays,
    )  # fmt: skip
    os.replace(tmp, path)
    return path


def load(path: Path, settings: dict):
    """Read a checkpoint written by :func:`save` for a run with the same ``settings``.

    Returns ``(flow, V_prev, V_prev2, pose, k, J, record, samples, extra)``.

    Raises
    ------
    InvalidParameterError
        If the file is not a checkpoint, or belongs to a run with other settings.
    """
    path = Path(path)
    try:
        d = np.load(path, allow_pickle=False)
    except Exception as exc:  # a truncated or foreign file
        raise InvalidParameterError(
            "checkpoint", str(path), f"a readable checkpoint ({exc})"
        ) from None
    with d:
        stored = str(d["settings"])
        if stored != _settings_json(settings):
            a, b = json.loads(stored), json.loads(_settings_json(settings))
            diff = sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
            raise InvalidParameterError(
                "checkpoint",
                str(path),
                f"a checkpoint of the same run (settings differ in: {', '.join(diff)})",
            )
        fs = d["flow_scalars"]
        kv = d["kinematics"]
        kin = BodyKinematics(**dict(zip(_KIN, map(float, kv), strict=True))) if kv.size else None
        flow = FlowState(
            t=float(fs[0]), step=int(fs[1]), wake_z=d["wake_z"].copy(),
            wake_gamma=d["wake_gamma"].copy(), wake_velocity=d["wake_velocity"].copy(),
            gamma=float(fs[2]), sigma=d["sigma"].copy(), phi=d["phi"].copy(),
            kutta_jump=float(fs[3]), wake_panel=complex(d["wake_panel"][0]), kinematics=kin,
        )  # fmt: skip
        k = int(d["k"])
        J = d["J"].copy() if d["J"].size else None
        rec = FreeSwimRecord(k)
        for name in rec.a:
            rec.a[name] = d[f"rec_{name}"].copy()
        rec.meta = json.loads(str(d["meta"]))
        samples = [tuple(map(float, row)) for row in d["samples"]]
        extra = {name[6:]: d[name].copy() for name in d.files if name.startswith("extra_")}
        return (flow, d["V_prev"].copy(), d["V_prev2"].copy(), tuple(map(float, d["pose"])), k,
                J, rec, samples, extra)  # fmt: skip
