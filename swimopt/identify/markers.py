"""Tracked markers to body velocities (Sect. 3 of the paper, eq. (21)).

The robot carries two markers on its chord, front and rear, placed so that the centre
of mass is their midpoint (Fig. 5). From their tracked positions:

* centre ``(x, y)`` = the midpoint; heading ``theta`` = the direction rear -> front,
  unwrapped to a continuous angle;
* ``(V_x, V_y) = d(x, y)/dt`` and ``omega = d theta / dt`` by Savitzky-Golay derivatives
  (a local least-squares polynomial), which are robust to tracking noise where the
  paper's forward differences amplify it;
* eq. (21): ``u_x = cos(theta) V_x + sin(theta) V_y``, ``v_y = -sin(theta) V_x +
  cos(theta) V_y`` in the body frame.

``u_x`` is the longitudinal velocity of every point of the chord, so it is the sleigh's
``u_x``; the transverse velocity ``v_y`` of the centre of mass is the sleigh's
``u_y + b omega`` (eq. (9)-(10)), not the slip ``u_y`` itself.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.signal import savgol_filter

from .._io import atomic_path, write_json
from .._validation import check_int, check_positive, make_folder, read_text
from ..errors import InvalidParameterError

__all__ = [
    "BodyVelocities",
    "MarkerDataError",
    "MarkerTrack",
    "body_velocities_from_markers",
    "load_marker_csv",
    "synthetic_marker_track",
]

COLUMNS = ("t", "front_x", "front_y", "rear_x", "rear_y")
ALIASES = {
    "t": ("t", "time", "time_s", "t_s"),
    "front_x": ("front_x", "fx", "x_front", "front x"),
    "front_y": ("front_y", "fy", "y_front", "front y"),
    "rear_x": ("rear_x", "rx", "x_rear", "rear x"),
    "rear_y": ("rear_y", "ry", "y_rear", "rear y"),
}
GAP_FACTOR = 1.5
"""A sampling interval longer than 1.5 times the median one is a gap (a dropped frame)."""
JITTER_TOL = 1e-4
"""Relative spread of the sampling intervals below which the record counts as uniform
(timestamps printed to a few digits); above it (e.g. timestamps rounded to milliseconds)
the positions are resampled onto a uniform grid."""


class MarkerDataError(InvalidParameterError):
    """Malformed or insufficient marker data.

    Attributes
    ----------
    name
        The column or argument at fault (``"t"``, ``"front_x"``, ``"path"``).
    problem
        ``"format"``, ``"nan"``, ``"non_monotonic"``, ``"gap"``, ``"too_few_samples"`` or
        ``"coincident_markers"``.
    """

    def __init__(self, name: str, value, allowed: str, *, problem: str) -> None:
        self.problem = problem
        super().__init__(name, value, allowed)


@dataclass(frozen=True)
class MarkerTrack:
    """Tracked positions of the front and rear markers.

    Parameters
    ----------
    t
        Frame times [time], strictly increasing.
    front, rear
        ``(n, 2)`` positions [length].
    source
        Where the data came from (a file name), for reports.
    """

    t: np.ndarray
    front: np.ndarray
    rear: np.ndarray
    source: str = ""

    def __post_init__(self) -> None:
        t = _finite("t", self.t, ndim=1)
        front = _finite("front", self.front, ndim=2)
        rear = _finite("rear", self.rear, ndim=2)
        for name, a in (("front", front), ("rear", rear)):
            if a.shape != (t.size, 2):
                raise MarkerDataError(
                    name,
                    f"array of shape {a.shape}",
                    f"shape ({t.size}, 2), one (x, y) per time",
                    problem="format",
                )
        steps = np.diff(t)
        if np.any(steps <= 0):
            i = int(np.argmax(steps <= 0))
            raise MarkerDataError(
                "t",
                f"t[{i}]={t[i]!r} followed by t[{i + 1}]={t[i + 1]!r}",
                "strictly increasing (sort the frames, drop duplicates)",
                problem="non_monotonic",
            )
        sep = np.hypot(*(front - rear).T)
        if np.any(sep == 0):
            i = int(np.argmax(sep == 0))
            raise MarkerDataError(
                "front",
                f"front == rear at t={t[i]!r}",
                "distinct from the rear marker (the heading is undefined)",
                problem="coincident_markers",
            )
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "front", front)
        object.__setattr__(self, "rear", rear)

    @property
    def centre(self) -> np.ndarray:
        """The midpoint of the markers, ``(n, 2)`` [length]."""
        return 0.5 * (self.front + self.rear)

    @property
    def heading(self) -> np.ndarray:
        """The direction rear -> front, unwrapped [rad]."""
        d = self.front - self.rear
        return np.unwrap(np.arctan2(d[:, 1], d[:, 0]))

    @property
    def separation(self) -> np.ndarray:
        """The distance between the markers [length] (constant for a rigid body)."""
        return np.hypot(*(self.front - self.rear).T)

    def save_csv(self, path: str | Path) -> Path:
        """Write the track in the format :func:`load_marker_csv` reads."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        data = np.column_stack([self.t, self.front, self.rear])
        with atomic_path(path) as tmp:
            np.savetxt(tmp, data, delimiter=",", header=",".join(COLUMNS), comments="", fmt="%.12g")
        return path


def _finite(name, value, *, ndim) -> np.ndarray:
    try:
        if value is None or isinstance(value, str) or np.iscomplexobj(value):
            raise TypeError  # complex values lost their imaginary part
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise MarkerDataError(name, value, "an array of real numbers", problem="format") from None
    if a.ndim != ndim:
        raise MarkerDataError(
            name, f"array of shape {a.shape}", f"{ndim}-dimensional", problem="format"
        )
    bad = ~np.isfinite(a)
    if bad.any():
        i = int(np.argmax(bad.reshape(a.shape[0], -1).any(axis=1)))
        raise MarkerDataError(
            name,
            f"NaN or inf in sample {i}",
            "finite (a lost marker: interpolate it or split the record)",
            problem="nan",
        )
    return a


def load_marker_csv(path: str | Path) -> MarkerTrack:
    """Read a marker track: columns time, front x, front y, rear x, rear y.

    A header row naming the columns is optional (``t``/``time``, ``front_x``,
    ``front_y``, ``rear_x``, ``rear_y`` in any order); without one the five columns are
    taken in that order. Empty cells and ``nan`` are reported as lost markers.

    Raises
    ------
    MarkerDataError
        A missing file, a wrong number of columns, a non-numeric or missing value (with
        its line), non-increasing time; see :class:`MarkerTrack` for the rest.
    """
    path = Path(path)
    if not path.is_file():
        raise MarkerDataError("path", str(path), "an existing CSV file", problem="format")
    text = read_text("path", path)
    try:
        rows = [
            (i + 1, r)
            for i, r in enumerate(csv.reader(io.StringIO(text, newline="")))
            if r and not r[0].lstrip().startswith("#")
        ]
    except csv.Error as exc:
        raise MarkerDataError("path", str(path), f"a CSV file ({exc})", problem="format") from None
    if not rows:
        raise MarkerDataError("path", str(path), "a CSV with data rows", problem="too_few_samples")
    order = list(range(5))
    _, first = rows[0]
    if not _is_number(first[0]):
        names = [c.strip().lower() for c in first]
        order = []
        for col in COLUMNS:
            hit = [j for j, n in enumerate(names) if n in ALIASES[col]]
            if not hit:
                raise MarkerDataError(
                    col,
                    f"header {first}",
                    f"a column named one of {ALIASES[col]}",
                    problem="format",
                )
            order.append(hit[0])
        rows = rows[1:]
    data = np.empty((len(rows), 5))
    for k, (line, r) in enumerate(rows):
        if len(r) <= max(order):
            raise MarkerDataError(
                "path", f"line {line}: {r}", f"at least {max(order) + 1} columns", problem="format"
            )
        for j, icol in enumerate(order):
            cell = r[icol].strip()
            if cell == "" or cell.lower() in ("nan", "na", "null"):
                raise MarkerDataError(
                    COLUMNS[j],
                    f"missing value at line {line} of {path.name}",
                    "present in every frame (interpolate lost markers or split the record)",
                    problem="nan",
                )
            try:
                data[k, j] = float(cell)
            except ValueError:
                raise MarkerDataError(
                    COLUMNS[j],
                    f"{cell!r} at line {line} of {path.name}",
                    "a number",
                    problem="format",
                ) from None
    return MarkerTrack(t=data[:, 0], front=data[:, 1:3], rear=data[:, 3:5], source=str(path))


def _is_number(s: str) -> bool:
    try:
        float(s)
        return True
    except ValueError:
        return False


@dataclass(frozen=True)
class BodyVelocities:
    """Body-frame velocities of a tracked robot, eq. (21).

    Attributes
    ----------
    t
        Times [time] (uniform).
    x, y, theta
        Smoothed centre [length] and unwrapped heading [rad].
    u_x
        Longitudinal velocity [length/time] (the sleigh's ``u_x``).
    v_y
        Transverse velocity of the centre [length/time] (the sleigh's ``u_y + b omega``).
    omega
        Angular velocity [rad/time].
    stats
        ``dt``, ``window`` (samples), ``window_time``, ``polyorder``, ``resampled``,
        ``marker_separation_mean`` / ``_std``.
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    u_x: np.ndarray
    v_y: np.ndarray
    omega: np.ndarray
    stats: dict = field(default_factory=dict)

    def limit_cycle(self, Omega: float, **kwargs):
        """:func:`~swimopt.identify.fit_limit_cycle` on these velocities."""
        from .fit import fit_limit_cycle

        return fit_limit_cycle(self.t, self.u_x, self.omega, Omega, **kwargs)

    def plot(self, ax=None, *, limit_cycle=None, speed_unit: str = "", omega_deg: bool = True):
        """The velocity portrait ``(u_x, omega)`` (Fig. 7), with a fitted limit cycle."""
        import matplotlib.pyplot as plt

        if ax is None:
            fig, ax = plt.subplots(figsize=(5.5, 4.2))
        else:
            fig = ax.figure
        k = 180.0 / math.pi if omega_deg else 1.0
        ax.plot(self.u_x, k * self.omega, color="0.55", lw=0.6, label="markers, eq. (21)")
        if limit_cycle is not None:
            tt = np.linspace(0.0, limit_cycle.period, 400)
            ax.plot(
                limit_cycle.u_x(tt),
                k * limit_cycle.omega(tt),
                "k--",
                lw=1.8,
                label=f"fitted limit cycle (K={limit_cycle.harmonics})",
            )
        ax.set_xlabel(f"$u_x$ {speed_unit}".strip())
        ax.set_ylabel(r"$\omega$ [deg/time]" if omega_deg else r"$\omega$ [rad/time]")
        ax.legend(loc="best", fontsize=8)
        return fig

    def to_dict(self) -> dict:
        return {
            "samples": int(self.t.size),
            "t_start": float(self.t[0]),
            "t_end": float(self.t[-1]),
            "stats": self.stats,
        }

    def save(self, directory: str | Path, name: str = "body_velocities") -> Path:
        d = Path(directory)
        make_folder("directory", directory)
        cols = ["t", "x", "y", "theta", "u_x", "v_y", "omega"]
        with atomic_path(d / f"{name}.csv") as tmp:
            np.savetxt(
                tmp,
                np.column_stack([getattr(self, c) for c in cols]),
                delimiter=",",
                header=",".join(cols),
                comments="",
            )
        write_json(d / f"{name}.json", self.to_dict())
        return d


def body_velocities_from_markers(
    track: MarkerTrack,
    *,
    window: int | None = None,
    window_time: float | None = None,
    polyorder: int = 3,
) -> BodyVelocities:
    """Body-frame velocities from tracked markers: Savitzky-Golay derivatives, eq. (21).

    Parameters
    ----------
    track
        The marker positions (:func:`load_marker_csv` or :class:`MarkerTrack`).
    window
        Savitzky-Golay window in samples (odd, > ``polyorder``).
    window_time
        Or the window as a duration [time] (rounded to an odd number of samples). Choose
        it well below the shortest period in the motion: with ``polyorder = 3`` a window
        of ``T/8`` (a quarter of the ``2 Omega`` period) biases the derivative of the
        ``Omega`` and ``2 Omega`` harmonics by less than 0.2 % (``4 Omega``: 2 %), ``T/4``
        by 1 % at ``2 Omega``; ``polyorder = 5`` on ``T/4`` by less than 0.02 % (``4
        Omega``: 1 %) with half the noise of the cubic on ``T/8``. Default: 11 samples.
    polyorder
        Polynomial order, in [2, 6].

    Returns
    -------
    BodyVelocities

    Raises
    ------
    MarkerDataError
        A gap (an interval longer than 1.5 times the median: dropped frames), or fewer
        samples than the window.
    InvalidParameterError
        Bad ``window``, ``window_time`` or ``polyorder``.
    """
    if not isinstance(track, MarkerTrack):
        raise InvalidParameterError("track", track, "a MarkerTrack (see load_marker_csv)")
    polyorder = check_int("polyorder", polyorder, low=2, high=6)
    t = track.t
    if t.size < 2:
        raise MarkerDataError(
            "t", f"{t.size} samples", "at least polyorder + 2 samples", problem="too_few_samples"
        )
    steps = np.diff(t)
    dt = float(np.median(steps))
    if steps.max() > GAP_FACTOR * dt:
        i = int(np.argmax(steps))
        raise MarkerDataError(
            "t",
            f"a gap of {steps[i]:.6g} between t={t[i]:.6g} and t={t[i + 1]:.6g} "
            f"({steps[i] / dt:.1f} frames)",
            f"frames at most {GAP_FACTOR} x the median interval {dt:.6g} apart (split the "
            "record at the gap or interpolate the lost frames)",
            problem="gap",
        )
    if window is not None and window_time is not None:
        raise InvalidParameterError("window", window, "not given together with window_time")
    if window_time is not None:
        window = round(check_positive("window_time", window_time) / dt) | 1
        if window < polyorder + 1:
            # name the parameter the user set, not the derived sample count
            raise InvalidParameterError(
                "window_time",
                window_time,
                f">= {(polyorder + 0.5) * dt:.6g} (it must round to polyorder + 1 = "
                f"{polyorder + 1} samples of dt={dt:.6g} or more)",
            )
    elif window is None:
        window = 11
    window = check_int("window", window, low=polyorder + 1)
    if window % 2 == 0:
        raise InvalidParameterError("window", window, "an odd number of samples")
    if t.size < window:
        raise MarkerDataError(
            "t", f"{t.size} samples", f"at least the window, {window}", problem="too_few_samples"
        )

    centre, theta = track.centre, track.heading
    resampled = bool(np.max(np.abs(steps - dt)) > JITTER_TOL * dt)
    if resampled:
        t, centre, theta = _resample_uniform(t, centre, theta, dt)

    def sg(v: np.ndarray, deriv: int) -> np.ndarray:
        return savgol_filter(v, window, polyorder, deriv=deriv, delta=dt, axis=0, mode="interp")

    pos = sg(centre, 0)
    vel = sg(centre, 1)
    th = sg(theta, 0)
    omega = sg(theta, 1)
    c, s = np.cos(th), np.sin(th)
    u_x = c * vel[:, 0] + s * vel[:, 1]  # eq. (21)
    v_y = -s * vel[:, 0] + c * vel[:, 1]
    sep = track.separation
    return BodyVelocities(
        t=t,
        x=pos[:, 0],
        y=pos[:, 1],
        theta=th,
        u_x=u_x,
        v_y=v_y,
        omega=omega,
        stats={
            "dt": dt,
            "window": window,
            "window_time": window * dt,
            "polyorder": polyorder,
            "resampled": resampled,
            "marker_separation_mean": float(sep.mean()),
            "marker_separation_std": float(sep.std()),
            "source": track.source,
        },
    )


def _resample_uniform(t, centre, theta, dt: float):
    """Savitzky-Golay assumes uniform samples: interpolate the positions (not the
    derivatives) onto a uniform grid of step ``dt`` over the same span."""
    n = round((t[-1] - t[0]) / dt) + 1
    tu = t[0] + dt * np.arange(n)
    tu = tu[tu <= t[-1] + 1e-9 * dt]
    return tu, CubicSpline(t, centre, axis=0)(tu), CubicSpline(t, theta)(tu)


def synthetic_marker_track(
    t,
    x,
    y,
    theta,
    *,
    separation: float,
    noise: float = 0.0,
    rng: np.random.Generator | int | None = None,
) -> MarkerTrack:
    """Markers a camera would see on a body with centre ``(x, y)`` and heading ``theta``.

    The front and rear markers sit ``separation / 2`` ahead of and behind the centre on
    the chord; each coordinate gets independent Gaussian tracking noise of standard
    deviation ``noise`` [length].
    """
    separation = check_positive("separation", separation)
    noise = float(check_positive("noise", noise)) if noise else 0.0
    t = _finite("t", t, ndim=1)
    centre = np.column_stack([_finite("x", x, ndim=1), _finite("y", y, ndim=1)])
    theta = _finite("theta", theta, ndim=1)
    half = 0.5 * separation * np.column_stack([np.cos(theta), np.sin(theta)])
    front, rear = centre + half, centre - half
    if noise:
        gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
        front = front + gen.normal(0.0, noise, front.shape)
        rear = rear + gen.normal(0.0, noise, rear.shape)
    return MarkerTrack(t=t, front=front, rear=rear, source="synthetic")
