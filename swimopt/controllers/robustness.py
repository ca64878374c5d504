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

import itertools
import json
import math
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from tqdm.auto import tqdm

from .._io import atomic_path, write_json
from .._validation import check_int, check_positive, check_real, check_size, make_folder
from ..errors import InvalidParameterError, TargetShortfallWarning
from ..metrics import settling_time
from ..periodic.tracking import amplitude_for_speed
from ..sleigh import CosineTorque, IntegralFeedback, SleighParams, Slip, simulate, simulate_batch
from ..sleigh import batch as _batch
from ..sleigh.params import require, resolve_slip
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


def _check_sizes(n, steps_per_period) -> int:
    """``n`` in ``[1, MAX_SLEIGHS]`` and ``steps_per_period`` (``None`` or in ``[4,
    MAX_STEPS_PER_PERIOD]``), checked before the design, not after it (a hang)."""
    if steps_per_period is not None:
        check_size("steps_per_period", steps_per_period, low=4,
                   high=_batch.MAX_STEPS_PER_PERIOD,
                   setting="swimopt.sleigh.batch.MAX_STEPS_PER_PERIOD")  # fmt: skip
    return check_size("n", n, low=1, high=MAX_SLEIGHS,
                      setting="swimopt.controllers.robustness.MAX_SLEIGHS")  # fmt: skip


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
    n = check_size("n", n, low=1, high=MAX_SLEIGHS,
                   setting="swimopt.controllers.robustness.MAX_SLEIGHS")  # fmt: skip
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


def _turn(schedule: HeadingSchedule) -> tuple[float, float]:
    if len(schedule.times) < 2:
        raise InvalidParameterError("headings", schedule.to_dict(), "a schedule with a turn")
    return math.degrees(schedule.final), schedule.times[-1]


def _integral_runs(
    sleighs: Sequence[SleighParams],
    law: IntegralHeading,
    slip: Slip,
    t_final: float,
    metric_args: dict[str, Any],
    steps_per_period: int | None,
    progress: bool,
) -> tuple[dict[str, np.ndarray], _batch.BatchResult]:
    T = 2.0 * math.pi / law.Omega
    n_periods = round(t_final / T)
    res = simulate_batch(
        sleighs,
        CosineTorque(A=law.A, Omega=law.Omega),
        n_periods,
        slip=slip,
        feedback=IntegralFeedback.from_law(law),
        steps_per_period=steps_per_period,
        progress=progress,
    )
    t_end = T * np.arange(1, n_periods + 1)
    return turn_metrics_batch(t_end, res.mean_heading, res.mean_speed, **metric_args), res


def _mpc_runs(
    sleighs: Sequence[SleighParams],
    mpc: MPCController | EstimatedMPC,
    slip: Slip,
    t_final: float,
    metric_args: dict[str, Any],
    checkpoint: str | Path | None,
    progress: bool,
    first: int = 0,
) -> tuple[dict[str, np.ndarray], float]:
    """MPC on each sleigh (``first`` is the index of ``sleighs[0]`` in the draw)."""
    done: dict[int, dict] = {}
    if checkpoint is not None:
        checkpoint = Path(checkpoint)
        if checkpoint.exists():
            for line in checkpoint.read_text().splitlines():
                row = json.loads(line)
                done[row["index"]] = row
    bar = tqdm(sleighs, desc="MPC runs", disable=not progress, unit="sleigh")
    for i, p in enumerate(bar, start=first):
        if i in done:
            if not np.allclose(done[i]["params"], [p.m, p.b, p.c, p.I], rtol=1e-12):
                raise InvalidParameterError(
                    "checkpoint", str(checkpoint), "a checkpoint of the same draw (seed, spread)"
                )
            continue
        with warnings.catch_warnings():
            # a perturbed sleigh settling off the nominal target is what this Monte Carlo
            # measures (its speed_error distribution), not a failed result
            warnings.simplefilter("ignore", TargetShortfallWarning)
            traj = simulate(p, mpc, t_final, slip=slip)
        pa = traj.period_averages()
        m = turn_metrics_batch(pa.t_end, pa.mean_heading, pa.mean_speed, **metric_args)
        row = {"index": i, "params": [p.m, p.b, p.c, p.I], "peak_abs_tau": _peak(traj)}
        row |= {k: float(v[0]) for k, v in m.items()}
        done[i] = row
        if checkpoint is not None:
            with checkpoint.open("a") as fh:
                fh.write(json.dumps(row) + "\n")
    index = range(first, first + len(sleighs))
    peak = max((done[i].get("peak_abs_tau", math.nan) for i in index), default=math.nan)
    out = {k: np.array([done[i][k] for i in index], dtype=float) for k in METRICS}
    return out, float(peak)


def _peak(traj) -> float:
    """The largest |torque| a closed-loop run applied, on its output grid [torque]."""
    return float(np.max(np.abs(traj.tau)))


#: Designs kept per process: the chunks of one Monte Carlo that a worker runs one after the
#: other share their design (an integral-law design and an MPC build take seconds).
_DESIGNS: dict[str, Any] = {}
_MAX_DESIGNS = 8


def _design(
    nominal: SleighParams,
    v_ref: float,
    headings: HeadingSchedule,
    Omega: float,
    method: str,
    slip: Slip,
    options: dict[str, Any],
) -> Any:
    """``design_turn(...).controller`` (``method="rti"``: :func:`_rti_design`), remembered by
    its arguments. The serial Monte Carlo runs every sleigh with one controller object too:
    the controllers keep no state between simulations that changes a run (``simulate``
    resets them)."""
    key = json.dumps([nominal.to_dict(), v_ref, headings.to_dict(), Omega, method,
                      slip.to_dict(), options], sort_keys=True, default=repr)  # fmt: skip
    if key not in _DESIGNS:
        if len(_DESIGNS) >= _MAX_DESIGNS:
            _DESIGNS.pop(next(iter(_DESIGNS)))
        if method == "rti":
            _DESIGNS[key] = _rti_design(nominal, v_ref, headings, Omega, slip, options)
        else:
            _DESIGNS[key] = design_turn(nominal, v_ref, headings, Omega=Omega, method=method,
                                        slip=slip, **options).controller  # fmt: skip
    return _DESIGNS[key]


def _rti_design(nominal, v_ref, headings, Omega, slip, options) -> EstimatedMPC:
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
    lc = amplitude_for_speed(nominal, v_ref, Omega=Omega, slip=slip)
    assert lc.torque is not None  # amplitude_for_speed returns the cycle of its torque
    rti = RealTimeMPC(nominal, lc.torque, v_ref=v_ref, schedule=headings, slip=slip,
                      compiled=compiled, **opts)  # fmt: skip
    ekf = SleighEKF(nominal, slip=slip, Omega=Omega, samples_per_period=rti.samples_per_period,
                    substeps=rti.substeps)  # fmt: skip
    return EstimatedMPC(rti, ekf)


def _mpc_settings(ctrl) -> dict:
    """The MPC's settings (JSON-ready); the RTI's with the estimator's."""
    if isinstance(ctrl, EstimatedMPC):
        est = ctrl.estimator
        return ctrl.controller.settings() | {
            "estimator": {"kind": "SleighEKF", "warmup_periods": ctrl.warmup_periods,
                          "samples_per_period": est.samples_per_period,
                          "substeps": est.substeps},
        }  # fmt: skip
    return ctrl.settings()


def _run_controllers(
    nominal: SleighParams,
    v_ref: float,
    Omega: float,
    headings: HeadingSchedule,
    slip: Slip,
    sleighs: Sequence[SleighParams],
    controllers: tuple[str, ...],
    n_mpc: int,
    settings: dict[str, Any],
    metric_args: dict[str, Any],
    t_final: float,
    mpc_options: dict | None,
    steps_per_period: int | None,
    checkpoint: str | Path | None,
    progress: bool,
    mpc_method: str = "nmpc",
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Design each controller on ``nominal`` and run it on ``sleighs[start:stop]`` (MPC on
    those below ``n_mpc``); records the design in ``settings`` (a dict owned by the caller,
    before the result is frozen)."""
    start, stop = settings["sleigh_range"]
    n = stop - start
    mine = sleighs[start:stop]
    mpc_stop = max(start, min(stop, n_mpc))
    metrics, stats = {}, {"n": n}
    if "integral" in controllers:
        law = _design(nominal, v_ref, headings, Omega, "integral", slip, {})
        settings |= {"A": law.A, "K_I": law.K_I, "samples_per_period": law.samples_per_period}
        wall = time.perf_counter()
        metrics["integral"], batch = _integral_runs(
            mine, law, slip, t_final, metric_args, steps_per_period, progress
        )
        stats |= {
            "integral_n": n,
            "integral_wall_s": time.perf_counter() - wall,
            "integral_steps_per_period": batch.stats["steps_per_period"],
        }
    if "mpc" in controllers:
        method = "rti" if mpc_method == "rti" else "mpc"
        mpc = _design(nominal, v_ref, headings, Omega, method, slip, mpc_options or {})
        settings["mpc"] = _mpc_settings(mpc)
        wall, cpu = time.perf_counter(), time.process_time()
        metrics["mpc"], peak = _mpc_runs(
            sleighs[start:mpc_stop], mpc, slip, t_final, metric_args, checkpoint, progress,
            first=start,
        )  # fmt: skip
        stats |= {"mpc_n": mpc_stop - start, "mpc_wall_s": time.perf_counter() - wall,
                  "mpc_cpu_s": time.process_time() - cpu, "mpc_peak_abs_tau": peak}  # fmt: skip
    return metrics, stats


def _check_range(sleigh_range, n: int) -> tuple[int, int]:
    if sleigh_range is None:
        return 0, n
    if isinstance(sleigh_range, str) or len(sleigh_range) != 2:
        raise InvalidParameterError("sleigh_range", sleigh_range, "None or (start, stop)")
    start = check_int("sleigh_range[0]", sleigh_range[0], low=0, high=n - 1)
    stop = check_int("sleigh_range[1]", sleigh_range[1], low=start + 1, high=n)
    return start, stop


def _check_controllers(controllers, n_mpc, n: int, mpc_options, mpc="nmpc") -> int:
    """Validate the controller choice; the number of MPC runs."""
    if isinstance(controllers, str) or not controllers or set(controllers) - {"integral", "mpc"}:
        raise InvalidParameterError("controllers", controllers, "a subset of (integral, mpc)")
    if mpc not in MPC_METHODS:
        raise InvalidParameterError("mpc", mpc, f"one of {MPC_METHODS}")
    if mpc_options is not None and not isinstance(mpc_options, dict):
        raise InvalidParameterError("mpc_options", mpc_options, "a dict or None")
    return min(20, n) if n_mpc is None else check_int("n_mpc", n_mpc, low=1, high=n)


def turn_robustness(
    nominal: SleighParams,
    v_ref: float,
    *,
    Omega: float,
    headings: HeadingSchedule,
    t_final: float,
    slip: Slip | None = None,
    n: int = 1000,
    spread: float = 0.2,
    seed: int = 0,
    controllers: tuple[str, ...] = ("integral", "mpc"),
    n_mpc: int | None = None,
    band_deg: float = 2.0,
    tail_periods: int = 5,
    mpc_options: dict | None = None,
    steps_per_period: int | None = None,
    checkpoint: str | Path | None = None,
    sleigh_range: tuple[int, int] | None = None,
    progress: bool = False,
    mpc: str = "nmpc",
) -> RobustnessResult:
    """Design the turn on ``nominal``; run it on ``n`` sleighs drawn around it.

    Parameters
    ----------
    nominal
        The surrogate the controllers are designed on.
    v_ref
        Reference mean speed (18) [length/time], > 0, reachable at ``Omega``.
    Omega
        Forcing frequency [rad/time], > 0.
    headings
        The reference heading schedule, with at least one switch: the last is the turn.
    t_final
        Duration of each run [time], > the last switch time plus ``tail_periods`` periods;
        rounded up to whole forcing periods.
    slip
        The prescribed slip (12) of the model and of the drawn sleighs, or ``None``.
    n
        Sleighs drawn (:func:`draw_sleighs`), in ``[1, MAX_SLEIGHS]``.
    spread, seed
        Relative half-width of the draw in [0, 0.9], and its seed.
    controllers
        A non-empty subset of ``("integral", "mpc")``.
    n_mpc
        MPC runs, on the first ``n_mpc`` drawn sleighs, in [1, n]; default ``min(20, n)``.
    band_deg, tail_periods
        Settling band [deg], > 0; periods averaged for the final heading and speed, >= 1.
    mpc_options
        Keywords of :class:`~swimopt.controllers.mpc.MPCController` (``horizon_periods``,
        ``samples_per_period``, ``weights``, ``tau_max``, ...), or with ``mpc="rti"`` of
        :class:`~swimopt.controllers.realtime.RealTimeMPC` (``jit``: compiled).
    steps_per_period
        Steps of the batch simulator (default: one per sample of the integral law), in
        ``[4, swimopt.sleigh.batch.MAX_STEPS_PER_PERIOD]``.
    checkpoint
        A file collecting finished MPC runs; a rerun with the same draw skips them.
    sleigh_range
        ``(start, stop)``, ``0 <= start < stop <= n``: run only the sleighs ``start`` to
        ``stop - 1`` of the draw of ``n`` (MPC on those below ``n_mpc``), a chunk of a Monte
        Carlo spread over tasks (:meth:`RobustnessResult.merge` joins the chunks). Default:
        all ``n``.
    progress
        Show progress bars.
    mpc
        One of :data:`MPC_METHODS`: ``"nmpc"`` (the full NMPC) or ``"rti"`` (the real-time
        MPC with the sleigh EKF); the metrics keep the key ``"mpc"`` either way.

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
    require("nominal", nominal, SleighParams)
    v_ref = check_positive("v_ref", v_ref)
    Omega = check_positive("Omega", Omega)
    require("headings", headings, HeadingSchedule)
    target_deg, t_switch = _turn(headings)
    t_final = check_positive("t_final", t_final)
    tail_periods = check_int("tail_periods", tail_periods, low=1)
    if t_final < t_switch + (tail_periods + 1) * 2 * math.pi / Omega:
        raise InvalidParameterError("t_final", t_final, f"> {t_switch:g} + {tail_periods + 1} T")
    slip = resolve_slip(slip)
    n = _check_sizes(n, steps_per_period)
    n_mpc = _check_controllers(controllers, n_mpc, n, mpc_options, mpc)
    band_deg = check_positive("band_deg", band_deg)
    start, stop = _check_range(sleigh_range, n)
    sleighs = draw_sleighs(nominal, n, spread=spread, seed=seed)
    # every run covers the same whole periods, so the final windows are the same
    t_final = (2.0 * math.pi / Omega) * math.ceil(t_final * Omega / (2.0 * math.pi) - 1e-9)
    metric_args = {"target_deg": target_deg, "t_switch": t_switch, "v_ref": v_ref,
                   "band_deg": band_deg, "tail_periods": tail_periods}  # fmt: skip
    settings = metric_args | {
        "Omega": Omega, "headings": headings.to_dict(), "t_final": t_final,
        "slip": slip.to_dict(), "spread": spread, "seed": seed, "n": n,
        "n_mpc": n_mpc if "mpc" in controllers else 0, "sleigh_range": [start, stop],
    }  # fmt: skip
    metrics, stats = _run_controllers(nominal, v_ref, Omega, headings, slip, sleighs,
                                      controllers, n_mpc, settings, metric_args, t_final,
                                      mpc_options, steps_per_period, checkpoint,
                                      progress, mpc)  # fmt: skip
    samples = np.array([[p.m, p.b, p.c, p.I] for p in sleighs[start:stop]])
    return RobustnessResult(
        nominal=nominal, samples=samples, metrics=metrics, settings=settings, stats=stats
    )
