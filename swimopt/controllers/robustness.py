"""Monte Carlo robustness of a turn: controllers designed on a nominal surrogate, run on
many sleighs whose parameters are drawn around it.

The maneuver is Fig. 3's: swim at the mean speed ``v_ref`` (18) at heading 0, then turn
to a new heading. Both controllers are designed once, on the nominal sleigh
(:func:`~swimopt.controllers.design.design_turn`): the integral heading law (19)-(20)
with its speed-tracking amplitude ``A`` and gain ``K_I``, and the MPC with the nominal
model. They then drive ``n`` sleighs whose ``m, b, c, I`` are each drawn uniformly within
``+-spread`` of the nominal (seeded): the model error a surrogate identified from data
may have.

* The integral law runs on all sleighs at once in the batch simulator
  (:func:`~swimopt.sleigh.simulate_batch`, the same discrete law vectorized).
* The MPC solves a nonlinear program at every sample (milliseconds each), so it runs
  per sleigh in :func:`~swimopt.sleigh.simulate`, on the first ``n_mpc`` sleighs of the
  same draw (so the two controllers are also compared on the same sleighs). With
  ``checkpoint`` each finished sleigh is appended to a file and a rerun skips it.
* ``mpc="rti"`` replaces the full NMPC by the real-time iteration MPC
  (:class:`~swimopt.controllers.realtime.RealTimeMPC`, one QP per sample) predicting with
  the estimate of a :class:`~swimopt.controllers.estimator.SleighEKF`
  (:class:`~swimopt.controllers.estimator.EstimatedMPC`): the same cost, weights, horizon
  and torque bound, designed on the same nominal sleigh, but offset-free under the
  mismatch of the drawn sleigh.

Metrics, from the per-period averages (windows ``[kT, (k+1)T]``), per sleigh:

* final heading error: the mean heading (its average over the last ``tail_periods``
  periods) minus the target [deg];
* speed error: the mean speed (18) over the same periods relative to ``v_ref``;
* settling time (:func:`swimopt.metrics.settling_time`): from the switch of the reference
  to the end of the first window from which on every mean heading is within ``band_deg`` of
  the target (0 if none is outside; ``inf`` if the last window is still outside) [time].
"""

from __future__ import annotations

import enum
import itertools
import json
import math
import time
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from tqdm.auto import tqdm

from .._checkpoint import CheckpointStore, DirectoryStore, as_store
from .._io import atomic_path, write_json
from .._settings import resolve_settings
from .._validation import check_int, check_positive, check_real, check_size, make_folder
from ..errors import InvalidParameterError, TargetShortfallWarning
from ..metrics import settling_time
from ..periodic.tracking import amplitude_for_speed
from ..sleigh import CosineTorque, IntegralFeedback, SleighParams, Slip, simulate, simulate_batch
from ..sleigh import batch as _batch
from ..sleigh.params import require, resolve_slip
from ..sleigh.trajectory import Trajectory
from .design import design_turn
from .estimator import EstimatedMPC, SleighEKF
from .heading import HeadingSchedule, IntegralHeading
from .mpc import MPCController
from .realtime import RealTimeMPC

if TYPE_CHECKING:  # annotations only: matplotlib is imported where a figure is drawn
    from matplotlib.figure import Figure

__all__ = [
    "MAX_SLEIGHS",
    "MPC_METHODS",
    "RobustnessResult",
    "RobustnessSettings",
    "draw_sleighs",
    "turn_metrics_batch",
    "turn_robustness",
]

#: the most sleighs one draw holds (the paper's Monte Carlo has 1,000; 1e12 ran out of
#: memory). Raise it (``swimopt.controllers.robustness.MAX_SLEIGHS = ...``) for more.
MAX_SLEIGHS = 1_000_000

METRICS = ("heading_error_deg", "speed_error", "settling_time")
#: the MPC variants of the ``"mpc"`` controller: the full NMPC (an NLP per sample) or the
#: real-time iteration MPC with the sleigh EKF (one QP per sample)
MPC_METHODS = ("nmpc", "rti")
PARAM_NAMES = ("m", "b", "c", "I")
CONTROLLERS = ("integral", "mpc")
#: the store key of the finished MPC runs (one JSON line per sleigh)
CHECKPOINT_KEY = "mpc_runs.jsonl"


def _check_sizes(n: object, steps_per_period: object) -> int:
    """``n`` in ``[1, MAX_SLEIGHS]`` and ``steps_per_period`` (``None`` or in ``[4,
    MAX_STEPS_PER_PERIOD]``), checked before the design, not after it (a hang)."""
    if steps_per_period is not None:
        check_size(
            "steps_per_period",
            steps_per_period,
            low=4,
            high=_batch.MAX_STEPS_PER_PERIOD,
            setting="swimopt.sleigh.batch.MAX_STEPS_PER_PERIOD",
        )
    return _check_n(n)


def _check_n(n: object) -> int:
    return check_size(
        "n", n, low=1, high=MAX_SLEIGHS, setting="swimopt.controllers.robustness.MAX_SLEIGHS"
    )


def draw_sleighs(
    nominal: SleighParams, n: int, *, spread: float = 0.2, seed: int = 0
) -> list[SleighParams]:
    """``n`` sleighs with ``m, b, c, I`` each uniform in ``nominal * [1 - spread, 1 + spread]``.

    Parameters
    ----------
    nominal
        The surrogate the draw is centred on.
    n
        How many, >= 1.
    spread
        Relative half-width, in [0, 0.9].
    seed
        Seed of numpy's default generator.
    """
    require("nominal", nominal, SleighParams)
    n = _check_n(n)
    spread = check_real("spread", spread, low=0.0, high=0.9)
    seed = check_int("seed", seed, low=0)
    rng = np.random.default_rng(seed)
    f = 1.0 + spread * rng.uniform(-1.0, 1.0, size=(n, 4))
    base = np.array([nominal.m, nominal.b, nominal.c, nominal.I])
    out = []
    for row in f * base:
        m, b, c, inertia = (float(v) for v in row)
        if inertia + m * b * b <= 0:  # only for a nominal with I < 0: keep alpha > 0
            inertia = 0.5 * abs(inertia) - m * b * b
        out.append(SleighParams(m=m, b=b, c=c, I=inertia))
    return out


def turn_metrics_batch(
    t_end: np.ndarray,
    mean_heading: np.ndarray,
    mean_speed: np.ndarray,
    *,
    target_deg: float,
    t_switch: float,
    v_ref: float,
    band_deg: float = 2.0,
    tail_periods: int = 5,
) -> dict[str, np.ndarray]:
    """The metrics of the module docstring for ``n`` runs at once.

    Parameters
    ----------
    t_end
        ``(n, k)`` or ``(k,)``: the end of each averaging window [time].
    mean_heading, mean_speed
        ``(n, k)``: per-window mean heading [rad] and mean speed (18).
    target_deg, t_switch
        The reference after the last switch [deg] and the switch time [time].
    v_ref
        The reference mean speed.
    band_deg, tail_periods
        The settling band [deg] and the periods averaged for the final values.
    """
    h = np.degrees(np.atleast_2d(mean_heading))
    v = np.atleast_2d(mean_speed)
    t_end = np.broadcast_to(t_end, h.shape)
    tail = slice(-tail_periods, None)
    heading_error = h[:, tail].mean(axis=1) - target_deg
    speed_error = v[:, tail].mean(axis=1) / v_ref - 1.0
    settle = settling_time(t_end, h, target=target_deg, band=band_deg, t_start=t_switch)
    return {
        "heading_error_deg": heading_error,
        "speed_error": speed_error,
        "settling_time": settle,
    }


@dataclass(frozen=True)
class RobustnessResult:
    """Distributions of the turn metrics over sleighs drawn around a nominal surrogate.

    Attributes
    ----------
    nominal
        The surrogate both controllers were designed on.
    samples
        ``(n, 4)``: the drawn ``(m, b, c, I)``.
    metrics
        Controller name (``"integral"``, ``"mpc"``) -> metric name -> ``(n_c,)`` array for
        the first ``n_c`` samples (all ``n`` for the integral law, ``n_mpc`` for MPC).
    settings
        The maneuver and the draw (``v_ref``, ``Omega``, headings, ``spread``, ``seed``,
        ``band_deg``, ``A``, ``K_I``, ...).
    stats
        Wall times and sample sizes.
    """

    nominal: SleighParams
    samples: np.ndarray
    metrics: dict[str, dict[str, np.ndarray]]
    settings: dict
    stats: dict = field(default_factory=dict)

    def summary(self) -> dict:
        """Per controller and metric: n, mean, std, percentiles 5/50/95, min, max
        (``settling_time`` over the settled runs; ``unsettled`` counts the others)."""
        out: dict = {}
        for ctrl, mets in self.metrics.items():
            out[ctrl] = {}
            for name, values in mets.items():
                finite = values[np.isfinite(values)]
                row: dict[str, float] = {
                    "n": int(values.size),
                    "unsettled": int(values.size - finite.size),
                }
                if finite.size:
                    p5, p50, p95 = np.percentile(finite, [5, 50, 95])
                    row |= {
                        "mean": float(finite.mean()),
                        "std": float(finite.std()),
                        "p5": float(p5),
                        "p50": float(p50),
                        "p95": float(p95),
                        "min": float(finite.min()),
                        "max": float(finite.max()),
                    }
                out[ctrl][name] = row
        return out

    def plot(self, ax=None) -> Figure:
        """Histograms of the three metrics, one panel each, the controllers overlaid.

        ``ax``: ``None`` (a new figure) or a sequence of three axes.
        """
        import matplotlib.pyplot as plt

        if ax is None:
            fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
        else:
            axes = list(ax)
            if len(axes) != 3:
                raise InvalidParameterError("ax", ax, "None or three matplotlib axes")
            fig = axes[0].figure
        labels = {
            "heading_error_deg": "final heading error [deg]",
            "speed_error": "final speed error (relative)",
            "settling_time": f"settling time into {self.settings['band_deg']:g} deg",
        }
        for a, name in zip(axes, METRICS, strict=True):
            every = np.concatenate([m[name] for m in self.metrics.values()])
            every = every[np.isfinite(every)]
            # shared bins, so the controllers' histograms compare bar for bar
            edges = np.histogram_bin_edges(every, bins=40) if every.size else 40
            for ctrl, mets in self.metrics.items():
                v = mets[name][np.isfinite(mets[name])]
                if v.size:
                    a.hist(v, bins=edges, alpha=0.55, density=True, label=f"{ctrl} (n={v.size})")
            a.set_xlabel(labels[name])
            a.set_ylabel("density")
            a.legend(fontsize=8)
        fig.suptitle(
            f"Turn to {self.settings['target_deg']:g} deg on sleighs within "
            f"+-{100 * self.settings['spread']:g}% of the nominal surrogate",
            fontsize=10,
        )
        return fig

    @classmethod
    def merge(cls, parts: Sequence[RobustnessResult]) -> RobustnessResult:
        """One result of the chunks of one draw (:func:`turn_robustness` with
        ``sleigh_range``), in any order: their ranges must tile ``0 .. stop`` exactly once and
        the draw, the maneuver and the designs must be the same."""
        if not parts or not all(isinstance(p, RobustnessResult) for p in parts):
            raise InvalidParameterError("parts", parts, "a non-empty list of RobustnessResult")
        parts = sorted(parts, key=lambda p: p.settings["sleigh_range"][0])
        ranges = [tuple(p.settings["sleigh_range"]) for p in parts]
        if ranges[0][0] != 0 or any(a[1] != b[0] for a, b in itertools.pairwise(ranges)):
            raise InvalidParameterError("parts", ranges, "chunks tiling 0 .. stop once each")
        head = {k: v for k, v in parts[0].settings.items() if k != "sleigh_range"}
        for p in parts[1:]:
            same = {k: v for k, v in p.settings.items() if k != "sleigh_range"}
            if p.nominal != parts[0].nominal or json.dumps(same, sort_keys=True) != json.dumps(
                head, sort_keys=True
            ):
                raise InvalidParameterError("parts", p.settings, f"the settings of {head}")
        metrics = {
            ctrl: {m: np.concatenate([p.metrics[ctrl][m] for p in parts]) for m in METRICS}
            for ctrl in parts[0].metrics
        }
        stats: dict = {"n": ranges[-1][1], "chunks": len(parts)}
        for key in ("integral_wall_s", "mpc_wall_s", "mpc_cpu_s", "integral_n", "mpc_n"):
            if key in parts[0].stats:
                stats[key] = sum(p.stats.get(key, 0) for p in parts)
        if "mpc_peak_abs_tau" in parts[0].stats:
            stats["mpc_peak_abs_tau"] = max(p.stats["mpc_peak_abs_tau"] for p in parts)
        settings = head | {"sleigh_range": [0, ranges[-1][1]]}
        samples = np.concatenate([p.samples for p in parts])
        return cls(parts[0].nominal, samples, metrics, settings, stats)

    def to_dict(self) -> dict:
        return {
            "nominal": self.nominal.to_dict(),
            "settings": self.settings,
            "summary": self.summary(),
            "stats": self.stats,
        }

    def save(self, directory: str | Path, name: str = "monte_carlo") -> Path:
        """Write ``<name>.json`` (summary), ``<name>.nc`` (per-sleigh metrics) and
        ``<name>.png`` (the histograms) into ``directory``."""
        import matplotlib.pyplot as plt
        import xarray as xr

        d = Path(directory)
        make_folder("directory", directory)
        write_json(d / f"{name}.json", self.to_dict())
        data = {}
        for ctrl, mets in self.metrics.items():
            for metric, values in mets.items():
                full = np.full(self.samples.shape[0], np.nan)
                full[: values.size] = values
                data[f"{ctrl}_{metric}"] = ("sleigh", full)
        coords = {p: ("sleigh", self.samples[:, i]) for i, p in enumerate(PARAM_NAMES)}
        with atomic_path(d / f"{name}.nc") as tmp:
            xr.Dataset(data, coords=coords).to_netcdf(tmp)
        fig = self.plot()
        with atomic_path(d / f"{name}.png") as tmp:
            fig.savefig(tmp, dpi=120, bbox_inches="tight")
        plt.close(fig)
        return d


#: Fig. 3's turn: heading 0, then 90 deg from t = 100 [(time, deg)]
FIG3_SCHEDULE = ((0.0, 0.0), (100.0, 90.0))


def _as_schedule(value: object) -> HeadingSchedule:
    """A :class:`HeadingSchedule` with a turn, or ``[[t, heading_deg], ...]`` (a problem
    file's form) as one."""
    value = HeadingSchedule.of(value)
    if len(value.times) < 2:
        raise InvalidParameterError("schedule", value.to_dict(), "a schedule with a turn")
    return value


def _check_mpc_options(value: object) -> dict[str, Any]:
    """The MPC's keywords as a plain dict (a TOML table is one; ``None`` is none). Their
    values are validated by the MPC's constructor, which the design runs before any sleigh."""
    if value is None:
        return {}
    if not isinstance(value, Mapping) or not all(isinstance(k, str) for k in value):
        raise InvalidParameterError("mpc_options", value, "a mapping of MPC keywords (or None)")
    return dict(value)


@dataclass(frozen=True, kw_only=True)
class RobustnessSettings:
    """The settings of :func:`turn_robustness` (the ``[monte_carlo_turn]`` table of a problem
    file): the maneuver, the draw, the controllers and the metrics.

    Parameters
    ----------
    v_ref
        Target mean speed (18) [length/time], > 0 and reachable at the forcing frequency.
    schedule
        The reference heading: a :class:`~swimopt.controllers.heading.HeadingSchedule` or
        ``[[t, heading_deg], ...]`` (a problem file's form) [time, deg], with at least one
        switch: the last is the turn. Default: Fig. 3's, 0 then 90 deg from t = 100.
    t_final
        Duration of each run [time], > the last switch time plus ``tail_periods + 1``
        periods (checked with the frequency); rounded up to whole forcing periods.
    n
        Sleighs drawn (:func:`draw_sleighs`), in ``[1, MAX_SLEIGHS]``.
    spread, seed
        Relative half-width of the draw in [0, 0.9], and its seed (>= 0).
    controllers
        A non-empty subset of ``("integral", "mpc")``.
    n_mpc
        MPC runs, on the first ``n_mpc`` drawn sleighs, in [1, n]; None: ``min(20, n)``.
    mpc
        One of :data:`MPC_METHODS`: ``"nmpc"`` (the full NMPC, an NLP per sample) or
        ``"rti"`` (the real-time iteration MPC, one QP per sample, predicting with the
        estimate of the sleigh EKF: offset-free under the drawn sleigh's mismatch); the same
        cost, weights, horizon and torque bound either way. The metrics keep the key
        ``"mpc"``.
    mpc_options
        Keywords of :class:`~swimopt.controllers.mpc.MPCController` (``samples_per_period``,
        ``horizon_periods``, ``weights``, ``tau_max``, ``jit``, ...) or, with
        ``mpc = "rti"``, of :class:`~swimopt.controllers.realtime.RealTimeMPC` (``jit``: its
        compiled preparation, cached on disk); validated by the MPC's constructor. ``jit``
        compiles the NMPC's NLP to C: about a minute once per process, then each MPC run
        ~1.6x faster (measured 5.5 s -> 3.5 s per sleigh), worth it for hundreds of runs.
    band_deg
        Settling band [deg], > 0 (:func:`swimopt.metrics.settling_time`).
    tail_periods
        Periods averaged for the final heading and speed, >= 1.
    steps_per_period
        Steps of the batch simulator (None: one per sample of the integral law), in
        ``[4, swimopt.sleigh.batch.MAX_STEPS_PER_PERIOD]``.
    sleigh_range
        ``(start, stop)``, ``0 <= start < stop <= n``: run only the sleighs ``start`` to
        ``stop - 1`` of the draw of ``n`` (MPC on those below ``n_mpc``), a chunk of a Monte
        Carlo spread over tasks (:meth:`RobustnessResult.merge` joins the chunks). None: all
        ``n`` (or the ``chunk``).
    chunk, chunk_size
        The same by index: the sleighs ``chunk * chunk_size`` to ``(chunk + 1) * chunk_size
        - 1`` of the draw (a task of a sweep over ``monte_carlo_turn.chunk``); ``chunk``
        None: all. ``chunk_size`` >= 1; not with ``sleigh_range``.
    """

    v_ref: float = 0.2
    schedule: HeadingSchedule = field(default_factory=lambda: _as_schedule(FIG3_SCHEDULE))
    t_final: float = 350.0
    n: int = 1000
    spread: float = 0.2
    seed: int = 0
    controllers: tuple[str, ...] = CONTROLLERS
    n_mpc: int | None = None
    mpc: str = "nmpc"
    mpc_options: Mapping[str, Any] = field(default_factory=dict)
    band_deg: float = 2.0
    tail_periods: int = 5
    steps_per_period: int | None = None
    sleigh_range: tuple[int, int] | None = None
    chunk: int | None = None
    chunk_size: int = 20

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "v_ref", check_positive("v_ref", self.v_ref))
        set_(self, "schedule", _as_schedule(self.schedule))
        set_(self, "t_final", check_positive("t_final", self.t_final))
        set_(self, "n", _check_sizes(self.n, self.steps_per_period))
        set_(self, "spread", check_real("spread", self.spread, low=0.0, high=0.9))
        set_(self, "seed", check_int("seed", self.seed, low=0))
        c = self.controllers
        if isinstance(c, str) or not c or not set(c) <= set(CONTROLLERS):
            raise InvalidParameterError("controllers", c, f"a non-empty subset of {CONTROLLERS}")
        set_(self, "controllers", tuple(c))
        if self.n_mpc is not None:
            set_(self, "n_mpc", check_int("n_mpc", self.n_mpc, low=1, high=self.n))
        if not isinstance(self.mpc, str) or self.mpc not in MPC_METHODS:
            raise InvalidParameterError("mpc", self.mpc, f"one of {MPC_METHODS}")
        set_(self, "mpc_options", _check_mpc_options(self.mpc_options))
        set_(self, "band_deg", check_positive("band_deg", self.band_deg))
        set_(self, "tail_periods", check_int("tail_periods", self.tail_periods, low=1))
        set_(self, "chunk_size", check_int("chunk_size", self.chunk_size, low=1))
        if self.sleigh_range is not None:
            set_(self, "sleigh_range", _check_range(self.sleigh_range, self.n))
        if self.chunk is not None:
            if self.sleigh_range is not None:
                raise InvalidParameterError("chunk", self.chunk, "None with a sleigh_range")
            n_chunks = math.ceil(self.n / self.chunk_size)  # of the draw of n
            set_(self, "chunk", check_int("chunk", self.chunk, low=0, high=n_chunks - 1))

    @property
    def mpc_runs(self) -> int:
        """How many sleighs (the first of the draw) the MPC runs on (0 without the MPC)."""
        if "mpc" not in self.controllers:
            return 0
        return min(20, self.n) if self.n_mpc is None else self.n_mpc

    @property
    def sleighs(self) -> tuple[int, int]:
        """The ``(start, stop)`` of the draw this run covers (``sleigh_range``, ``chunk``)."""
        if self.sleigh_range is not None:
            return self.sleigh_range
        if self.chunk is not None:
            start = self.chunk * self.chunk_size
            return start, min(self.n, start + self.chunk_size)
        return 0, self.n


def _check_range(sleigh_range: object, n: int) -> tuple[int, int]:
    if isinstance(sleigh_range, str) or not isinstance(sleigh_range, Sequence):
        raise InvalidParameterError("sleigh_range", sleigh_range, "None or (start, stop)")
    if len(sleigh_range) != 2:
        raise InvalidParameterError("sleigh_range", sleigh_range, "None or (start, stop)")
    start = check_int("sleigh_range[0]", sleigh_range[0], low=0, high=n - 1)
    stop = check_int("sleigh_range[1]", sleigh_range[1], low=start + 1, high=n)
    return start, stop


@dataclass(frozen=True, kw_only=True)
class _Plan:
    """What every run of one Monte Carlo shares: the model, the settings, the metrics'
    arguments, the whole-period duration and where finished MPC runs are kept."""

    params: SleighParams
    Omega: float
    slip: Slip
    settings: RobustnessSettings
    t_final: float
    metric_args: dict[str, Any]
    store: CheckpointStore | None = None
    store_key: str = CHECKPOINT_KEY
    progress: bool = False


def _integral_runs(
    sleighs: Sequence[SleighParams], law: IntegralHeading, plan: _Plan
) -> tuple[dict[str, np.ndarray], _batch.BatchResult]:
    T = 2.0 * math.pi / law.Omega
    n_periods = round(plan.t_final / T)
    res = simulate_batch(
        sleighs,
        CosineTorque(A=law.A, Omega=law.Omega),
        n_periods,
        slip=plan.slip,
        feedback=IntegralFeedback.from_law(law),
        steps_per_period=plan.settings.steps_per_period,
        progress=plan.progress,
    )
    t_end = T * np.arange(1, n_periods + 1)
    metrics = turn_metrics_batch(t_end, res.mean_heading, res.mean_speed, **plan.metric_args)
    return metrics, res


def _finished_runs(plan: _Plan) -> dict[int, dict]:
    """The MPC runs the store holds (by index in the draw)."""
    if plan.store is None:
        return {}
    rows = (json.loads(line) for line in plan.store.records(plan.store_key))
    return {row["index"]: row for row in rows}


def _mpc_runs(
    sleighs: Sequence[SleighParams],
    mpc: MPCController | EstimatedMPC,
    plan: _Plan,
    first: int = 0,
) -> tuple[dict[str, np.ndarray], float]:
    """MPC on each sleigh (``first`` is the index of ``sleighs[0]`` in the draw); each finished
    run is appended to the store and a rerun skips it."""
    done = _finished_runs(plan)
    bar = tqdm(sleighs, desc="MPC runs", disable=not plan.progress, unit="sleigh")
    for i, p in enumerate(bar, start=first):
        if i in done:
            if not np.allclose(done[i]["params"], [p.m, p.b, p.c, p.I], rtol=1e-12):
                raise InvalidParameterError(
                    "store",
                    f"{plan.store!r}[{plan.store_key!r}]",
                    "a checkpoint of the same draw (seed, spread)",
                )
            continue
        with warnings.catch_warnings():
            # a perturbed sleigh settling off the nominal target is what this Monte Carlo
            # measures (its speed_error distribution), not a failed result
            warnings.simplefilter("ignore", TargetShortfallWarning)
            traj = simulate(p, mpc, plan.t_final, slip=plan.slip)
        pa = traj.period_averages()
        m = turn_metrics_batch(pa.t_end, pa.mean_heading, pa.mean_speed, **plan.metric_args)
        row = {"index": i, "params": [p.m, p.b, p.c, p.I], "peak_abs_tau": _peak(traj)}
        row |= {k: float(v[0]) for k, v in m.items()}
        done[i] = row
        if plan.store is not None:
            plan.store.append(plan.store_key, json.dumps(row))
    index = range(first, first + len(sleighs))
    peak = max((done[i].get("peak_abs_tau", math.nan) for i in index), default=math.nan)
    out = {k: np.array([done[i][k] for i in index], dtype=float) for k in METRICS}
    return out, float(peak)


def _peak(traj: Trajectory) -> float:
    """The largest |torque| a closed-loop run applied, on its output grid [torque]."""
    return float(np.max(np.abs(traj.tau)))


#: Designs kept per process: the chunks of one Monte Carlo that a worker runs one after the
#: other share their design (an integral-law design and an MPC build take seconds).
_DESIGNS: dict[str, Any] = {}
_MAX_DESIGNS = 8


def _design(plan: _Plan, method: str, options: Mapping[str, Any]) -> Any:
    """``design_turn(...).controller`` (``method="rti"``: :func:`_rti_design`) on the nominal
    sleigh, remembered by its arguments. The serial Monte Carlo runs every sleigh with one
    controller object too: the controllers keep no state between simulations that changes a
    run (``simulate`` resets them)."""
    s = plan.settings
    inputs = [plan.params.to_dict(), s.v_ref, s.schedule.to_dict(), plan.Omega, method]
    inputs += [plan.slip.to_dict(), dict(options)]
    key = json.dumps(inputs, sort_keys=True, default=repr)
    if key not in _DESIGNS:
        if len(_DESIGNS) >= _MAX_DESIGNS:
            _DESIGNS.pop(next(iter(_DESIGNS)))
        if method == "rti":
            _DESIGNS[key] = _rti_design(plan, options)
        else:
            design = design_turn(
                plan.params,
                s.v_ref,
                s.schedule,
                Omega=plan.Omega,
                method=method,
                slip=plan.slip,
                **options,
            )
            _DESIGNS[key] = design.controller
    return _DESIGNS[key]


def _rti_design(plan: _Plan, options: Mapping[str, Any]) -> EstimatedMPC:
    """The real-time MPC on the nominal sleigh's speed-tracking feedforward (as
    ``design_turn(method="mpc")`` builds the NMPC), wrapped with the EKF of the same sample
    time. ``options``: the MPC keywords; ``jit`` means the compiled preparation here (C,
    cached on disk), the RTI's counterpart of the NMPC's compiled NLP."""
    opts = dict(options)
    compiled = bool(opts.pop("jit", False))
    # the pure real-time iteration (one linearization a sample): it meets the Monte Carlo's
    # targets (0.0007 deg, 0.16%, 6.8 on the first 40 sleighs) at 0.45 CPU-s a sleigh; the
    # preparation converged to the NMPC (RealTimeMPC's default) costs ~0.1 s a sample
    opts.setdefault("preparation_iterations", 1)
    s = plan.settings
    lc = amplitude_for_speed(plan.params, s.v_ref, Omega=plan.Omega, slip=plan.slip)
    assert lc.torque is not None  # amplitude_for_speed returns the cycle of its torque
    rti = RealTimeMPC(
        plan.params,
        lc.torque,
        v_ref=s.v_ref,
        schedule=s.schedule,
        slip=plan.slip,
        compiled=compiled,
        **opts,
    )
    ekf = SleighEKF(
        plan.params,
        slip=plan.slip,
        Omega=plan.Omega,
        samples_per_period=rti.samples_per_period,
        substeps=rti.substeps,
    )
    return EstimatedMPC(rti, ekf)


def _mpc_settings(ctrl: MPCController | EstimatedMPC) -> dict:
    """The MPC's settings (JSON-ready); the RTI's with the estimator's."""
    if isinstance(ctrl, EstimatedMPC):
        est = ctrl.estimator
        estimator = {
            "kind": "SleighEKF",
            "warmup_periods": ctrl.warmup_periods,
            "samples_per_period": est.samples_per_period,
            "substeps": est.substeps,
        }
        return ctrl.controller.settings() | {"estimator": estimator}
    return ctrl.settings()


def _run_controllers(
    plan: _Plan, sleighs: Sequence[SleighParams], record: dict[str, Any]
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Design each controller on the nominal sleigh and run it on the plan's sleighs of the
    draw ``sleighs`` (MPC on those below ``n_mpc``); records the design in ``record`` (the
    result's settings, a dict owned by the caller, before the result is frozen)."""
    s = plan.settings
    start, stop = s.sleighs
    n = stop - start
    mpc_stop = max(start, min(stop, s.mpc_runs))
    metrics: dict[str, Any] = {}
    stats: dict[str, Any] = {"n": n}
    if "integral" in s.controllers:
        law = _design(plan, "integral", {})
        record |= {"A": law.A, "K_I": law.K_I, "samples_per_period": law.samples_per_period}
        wall = time.perf_counter()
        metrics["integral"], batch = _integral_runs(sleighs[start:stop], law, plan)
        stats |= {
            "integral_n": n,
            "integral_wall_s": time.perf_counter() - wall,
            "integral_steps_per_period": batch.stats["steps_per_period"],
        }
    if "mpc" in s.controllers:
        mpc = _design(plan, "rti" if s.mpc == "rti" else "mpc", s.mpc_options)
        record["mpc"] = _mpc_settings(mpc)
        wall, cpu = time.perf_counter(), time.process_time()
        metrics["mpc"], peak = _mpc_runs(sleighs[start:mpc_stop], mpc, plan, first=start)
        stats |= {
            "mpc_n": mpc_stop - start,
            "mpc_wall_s": time.perf_counter() - wall,
            "mpc_cpu_s": time.process_time() - cpu,
            "mpc_peak_abs_tau": peak,
        }
    return metrics, stats


def _renamed(shorthand: dict[str, Any], old: str, new: str, caller: str) -> Any:
    """Pop the deprecated keyword ``old`` of ``caller`` (one release), warning; its value."""
    value = shorthand.pop(old)
    warnings.warn(
        f"{caller}({old}=...) is deprecated: pass {new}=... (the same value)",
        DeprecationWarning,
        stacklevel=4,  # the caller of turn_robustness (via _legacy_keywords)
    )
    return value


def _legacy_keywords(
    params: SleighParams | None, shorthand: dict[str, Any]
) -> tuple[SleighParams | None, str, CheckpointStore | None, str]:
    """The old keywords of :func:`turn_robustness` mapped onto the new ones (in place in
    ``shorthand``): ``nominal`` -> ``params``, ``headings`` -> ``schedule``, ``checkpoint``
    (a file) -> a store in its folder with the file's name as key. Returns ``params``, the
    name it came by (for messages), the store and its key of an old ``checkpoint``."""
    name = "params"
    if "nominal" in shorthand:
        nominal = _renamed(shorthand, "nominal", "params", "turn_robustness")
        if params is not None:
            raise InvalidParameterError("nominal", nominal, "not given with params")
        params, name = nominal, "nominal"
    if "headings" in shorthand:
        headings = _renamed(shorthand, "headings", "schedule", "turn_robustness")
        if "schedule" in shorthand:
            raise InvalidParameterError("headings", headings, "not given with schedule")
        shorthand["schedule"] = headings
    store, key = None, CHECKPOINT_KEY
    if "checkpoint" in shorthand:
        path = _renamed(shorthand, "checkpoint", "store", "turn_robustness")
        if path is not None:
            if not isinstance(path, str | Path):
                raise InvalidParameterError("checkpoint", path, "a file path or None")
            store, key = DirectoryStore(Path(path).parent), Path(path).name
    return params, name, store, key


class _Unset(enum.Enum):
    """The default of an argument that was not given (``None`` is a value, refused)."""

    UNSET = "unset"


_UNSET = _Unset.UNSET


def turn_robustness(
    params: SleighParams | None = None,
    v_ref: float | Literal[_Unset.UNSET] = _UNSET,
    settings: RobustnessSettings | None = None,
    *,
    Omega: float,
    slip: Slip | None = None,
    store: CheckpointStore | None = None,
    progress: bool = False,
    **shorthand: Any,
) -> RobustnessResult:
    """Design the turn on ``params``; run it on ``n`` sleighs drawn around it.

    Parameters
    ----------
    params
        The nominal sleigh (the surrogate) the controllers are designed on.
    v_ref
        Reference mean speed (18) [length/time]: shorthand for ``settings.v_ref`` (given,
        it replaces it; not given, the settings' value).
    settings
        The maneuver, the draw, the controllers and the metrics
        (:class:`RobustnessSettings`; default its defaults, Fig. 3's turn on 1,000 sleighs).
    Omega
        Forcing frequency [rad/time], > 0.
    slip
        The prescribed slip (12) of the model and of the drawn sleighs, or ``None``.
    store
        Where finished MPC runs are kept (:class:`~swimopt._checkpoint.CheckpointStore`, one
        JSON line per sleigh under ``"mpc_runs.jsonl"``); a rerun with the same draw skips
        them. None: no checkpoints.
    progress
        Show progress bars.
    **shorthand
        Fields of :class:`RobustnessSettings` (``schedule=..., n=..., mpc_options=...``),
        replacing those of ``settings``. Deprecated (one release): ``nominal`` (now
        ``params``), ``headings`` (now ``schedule``), ``checkpoint`` (a file: now ``store``).

    Returns
    -------
    RobustnessResult

    Raises
    ------
    InvalidParameterError
        For a bad argument (named).
    InfeasibleTargetError
        When ``v_ref`` is out of the nominal sleigh's reach at ``Omega``.
    """
    params, params_name, old_store, key = _legacy_keywords(params, shorthand)
    require(params_name, params, SleighParams)
    assert params is not None  # for mypy: require raised otherwise
    if v_ref is not _UNSET:  # given (None too: refused by the settings, naming v_ref)
        shorthand["v_ref"] = v_ref
    s = resolve_settings(RobustnessSettings, settings, shorthand, caller="turn_robustness")
    Omega = check_positive("Omega", Omega)
    target_deg, t_switch = math.degrees(s.schedule.final), s.schedule.times[-1]
    if s.t_final < t_switch + (s.tail_periods + 1) * 2 * math.pi / Omega:
        limit = f"> {t_switch:g} + {s.tail_periods + 1} T"
        raise InvalidParameterError("t_final", s.t_final, limit)
    store = as_store(store) if old_store is None else old_store
    sleighs = draw_sleighs(params, s.n, spread=s.spread, seed=s.seed)
    # every run covers the same whole periods, so the final windows are the same
    t_final = (2.0 * math.pi / Omega) * math.ceil(s.t_final * Omega / (2.0 * math.pi) - 1e-9)
    metric_args = {
        "target_deg": target_deg,
        "t_switch": t_switch,
        "v_ref": s.v_ref,
        "band_deg": s.band_deg,
        "tail_periods": s.tail_periods,
    }
    plan = _Plan(
        params=params,
        Omega=Omega,
        slip=resolve_slip(slip),
        settings=s,
        t_final=t_final,
        metric_args=metric_args,
        store=store,
        store_key=key,
        progress=progress,
    )
    record = metric_args | {
        "Omega": Omega,
        "headings": s.schedule.to_dict(),
        "t_final": t_final,
        "slip": plan.slip.to_dict(),
        "spread": s.spread,
        "seed": s.seed,
        "n": s.n,
        "n_mpc": s.mpc_runs,
        "sleigh_range": list(s.sleighs),
    }
    metrics, stats = _run_controllers(plan, sleighs, record)
    start, stop = s.sleighs
    samples = np.array([[p.m, p.b, p.c, p.I] for p in sleighs[start:stop]])
    return RobustnessResult(
        nominal=params, samples=samples, metrics=metrics, settings=record, stats=stats
    )
