"""Kind ``monte_carlo_turn``: the Fig. 3 turn designed on a nominal surrogate and run on
many sleighs drawn around it (:func:`~swimopt.controllers.robustness.turn_robustness`).

``run`` computes the whole draw in one process (the MPC sleigh by sleigh, with a checkpoint
file). A large Monte Carlo runs on the sweep machinery instead
(``problems/monte_carlo_turn_sweep.toml``): a sweep over ``monte_carlo_turn.chunk`` makes
each chunk of ``chunk_size`` sleighs one Dask task (``sweep_point``: both controllers on the
chunk's sleighs, MPC on those below ``n_mpc``), stored as it finishes and resumable
(``swimopt sweep FILE --resume``); ``sweep_report`` joins the chunks into one distribution.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..._validation import check_int, check_positive, check_real
from ...controllers.heading import HeadingSchedule
from ...controllers.mpc import SAFETY_BOUND
from ...controllers.robustness import (
    METRICS,
    MPC_METHODS,
    PARAM_NAMES,
    RobustnessResult,
    turn_robustness,
)
from ...errors import InvalidParameterError
from ...sleigh import SleighParams
from ..io import write_json
from .base import Runner, RunOutput, run_folder
from .base import settings_from_table as _from_table

KIND = "monte_carlo_turn"
CONTROLLERS = ("integral", "mpc")


@dataclass(frozen=True, kw_only=True)
class Settings:
    """Settings of a ``monte_carlo_turn`` problem.

    Parameters
    ----------
    v_ref
        Target mean speed (18), > 0.
    headings
        ``[[t, heading_deg], ...]`` with at least one switch (the last is the turn).
    t_final
        Duration of each run, > 0 (rounded up to whole periods).
    n, spread, seed
        Sleighs drawn (>= 1), the relative half-width of the draw ([0, 0.9]), its seed.
    controllers
        Subset of ``["integral", "mpc"]``.
    n_mpc
        MPC runs (the first ``n_mpc`` sleighs of the draw), in [1, n].
    mpc
        Which MPC the ``mpc`` controller is: ``"nmpc"`` (the full NMPC, an NLP per sample)
        or ``"rti"`` (the real-time iteration MPC, one QP per sample, predicting with the
        estimate of the sleigh EKF: offset-free under the drawn sleigh's mismatch); the
        same cost, weights, horizon and torque bound either way.
    mpc_samples_per_period, mpc_horizon_periods
        MPC sampling ([4, 64]) and horizon ([2, 10] periods).
    mpc_jit
        Compile the MPC to C (the system's C compiler). The NMPC: its NLP (CasADi jit),
        about a minute once per process, then each MPC run ~1.6x faster (measured 5.5 s
        -> 3.5 s per sleigh); worth it only for hundreds of MPC runs, as in the sweep.
        The RTI: its preparation, a few seconds once, cached on disk across processes.
    band_deg, tail_periods
        Settling band [deg] > 0; periods averaged for the final values, >= 1.
    quick_n, quick_n_mpc
        ``n`` and ``n_mpc`` of the quick run.
    chunk, chunk_size
        Run only the sleighs ``chunk * chunk_size`` to ``(chunk + 1) * chunk_size - 1`` of the
        draw (a task of a sweep over ``monte_carlo_turn.chunk``); ``chunk = -1`` (default): all.
    """

    v_ref: float = 0.2
    headings: tuple[tuple[float, float], ...] = ((0.0, 0.0), (100.0, 90.0))
    t_final: float = 350.0
    n: int = 1000
    spread: float = 0.2
    seed: int = 0
    controllers: tuple[str, ...] = CONTROLLERS
    n_mpc: int = 20
    mpc: str = "nmpc"
    mpc_samples_per_period: int = 8
    mpc_horizon_periods: int = 2
    mpc_jit: bool = False
    band_deg: float = 2.0
    tail_periods: int = 5
    quick_n: int = 50
    quick_n_mpc: int = 2
    chunk: int = -1
    chunk_size: int = 20

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "v_ref", check_positive("v_ref", self.v_ref))
        set_(self, "t_final", check_positive("t_final", self.t_final))
        set_(self, "headings", HeadingSchedule.validate_steps(self.headings))
        if len(self.headings) < 2:
            raise InvalidParameterError("headings", self.headings, "at least one switch")
        set_(self, "n", check_int("n", self.n, low=1))
        set_(self, "spread", check_real("spread", self.spread, low=0.0, high=0.9))
        set_(self, "seed", check_int("seed", self.seed, low=0))
        if isinstance(self.controllers, str) or not set(self.controllers) <= set(CONTROLLERS):
            raise InvalidParameterError(
                "controllers", self.controllers, f"a subset of {CONTROLLERS}"
            )
        set_(self, "controllers", tuple(self.controllers))
        if not self.controllers:
            raise InvalidParameterError("controllers", self.controllers, "not empty")
        set_(self, "n_mpc", check_int("n_mpc", self.n_mpc, low=1, high=self.n))
        if self.mpc not in MPC_METHODS:
            raise InvalidParameterError("mpc", self.mpc, f"one of {MPC_METHODS}")
        for name, low, high in (("mpc_samples_per_period", 4, 64), ("mpc_horizon_periods", 2, 10)):
            set_(self, name, check_int(name, getattr(self, name), low=low, high=high))
        if not isinstance(self.mpc_jit, bool):
            raise InvalidParameterError("mpc_jit", self.mpc_jit, "true or false")
        set_(self, "band_deg", check_positive("band_deg", self.band_deg))
        set_(self, "tail_periods", check_int("tail_periods", self.tail_periods, low=1))
        set_(self, "quick_n", check_int("quick_n", self.quick_n, low=1))
        set_(
            self,
            "quick_n_mpc",
            check_int("quick_n_mpc", self.quick_n_mpc, low=1, high=self.quick_n),
        )
        set_(self, "chunk_size", check_int("chunk_size", self.chunk_size, low=1))
        n_chunks = math.ceil(self.n / self.chunk_size)
        set_(self, "chunk", check_int("chunk", self.chunk, low=-1, high=n_chunks - 1))

    def sleigh_range(self, quick: bool = False) -> tuple[int, int] | None:
        """The chunk's ``(start, stop)`` in the draw of ``n`` (``quick_n``), ``None`` for all."""
        if self.chunk < 0:
            return None
        n = self.quick_n if quick else self.n
        start = self.chunk * self.chunk_size
        if start >= n:
            raise InvalidParameterError(
                "chunk", self.chunk, f"< {math.ceil(n / self.chunk_size)} (n = {n} sleighs)"
            )
        return start, min(n, start + self.chunk_size)


def settings_from_table(table: dict, path: str) -> Settings:
    return _from_table(Settings, table, path, KIND)


def _robustness(problem, *, quick: bool, checkpoint: Path | None, progress: bool):
    s: Settings = problem.settings
    return turn_robustness(
        problem.sleigh,
        s.v_ref,
        Omega=problem.forcing.Omega,
        headings=HeadingSchedule.from_degrees(s.headings),
        t_final=s.t_final,
        slip=problem.slip,
        n=s.quick_n if quick else s.n,
        spread=s.spread,
        seed=s.seed,
        controllers=s.controllers,
        n_mpc=s.quick_n_mpc if quick else s.n_mpc,
        band_deg=s.band_deg,
        tail_periods=s.tail_periods,
        mpc_options={
            "samples_per_period": s.mpc_samples_per_period,
            "horizon_periods": s.mpc_horizon_periods,
            "jit": s.mpc_jit,
        },
        checkpoint=checkpoint,
        sleigh_range=s.sleigh_range(quick),
        progress=progress,
        mpc=s.mpc,
    )


def run(problem, out_dir: Path, *, quick: bool = False, progress: bool = True) -> RunOutput:
    out_dir = run_folder(problem, out_dir)
    result = _robustness(problem, quick=quick, checkpoint=out_dir / "mpc_runs.jsonl",
                         progress=progress)  # fmt: skip
    result.save(out_dir)
    summary = result.summary()
    write_json(out_dir / "summary.json", summary)
    return RunOutput(
        summary=summary,
        figures={"monte_carlo": out_dir / "monte_carlo.png"},
        markdown=markdown(result),
    )


def markdown(result) -> str:
    """A report section: the distributions of the three metrics per controller."""
    st = result.settings
    lines = [
        f"Turn {st['headings']['headings_deg'][-2]:g} -> {st['target_deg']:g} deg at "
        f"t = {st['t_switch']:g}, v_ref = {st['v_ref']:g}, designed on the nominal sleigh, run "
        f"on sleighs with m, b, c, I uniform within +-{100 * st['spread']:g}% (seed "
        f"{st['seed']}). Settling: into {st['band_deg']:g} deg of the target, from the switch.",
        "",
        "| controller | n | metric | mean | p5 | p50 | p95 | max | unsettled |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    rti = st.get("mpc", {}).get("method") == "rti"
    for ctrl, mets in result.summary().items():
        label = "mpc (RTI + EKF)" if rti and ctrl == "mpc" else ctrl
        for name, row in mets.items():
            vals = [row.get(k, math.nan) for k in ("mean", "p5", "p50", "p95", "max")]
            cells = " | ".join(f"{v:.4g}" for v in vals)
            lines.append(f"| {label} | {row['n']} | {name} | {cells} | {row['unsettled']} |")
    counts = {ctrl: len(next(iter(m.values()))) for ctrl, m in result.metrics.items() if m}
    if rti and "mpc" in result.metrics:
        lines += ["", *_rti_lines(result)]
    if "mpc" in counts and counts["mpc"] < counts.get("integral", 0):
        what, sweep, folder = (
            ("a QP per sample", "monte_carlo_turn_rti_sweep", "realtime_mpc")
            if rti
            else ("an NLP per sample", "monte_carlo_turn_sweep", "monte_carlo_turn_1000")
        )
        lines += [
            "",
            f"The MPC ran on the first {counts['mpc']} of the {counts['integral']} sleighs "
            f"(`n_mpc`: {what}). `problems/{sweep}.toml` runs it on "
            f"all 1,000 as a sweep (its measured report: docs/results/{folder}/).",
        ]
    return "\n".join(lines)


#: the targets of issue 21 for the real-time MPC with the estimator on this Monte Carlo
RTI_TARGETS = {"heading_deg": 0.05, "speed_abs_p95": 0.01, "settling": 30.0}


def _rti_lines(result) -> list[str]:
    """The real-time MPC's worst cases against :data:`RTI_TARGETS`, its torque bound and
    its CPU time per sleigh."""
    m = result.metrics["mpc"]
    h = float(np.max(np.abs(m["heading_error_deg"])))
    v = float(np.percentile(np.abs(m["speed_error"]), 95))
    st = m["settling_time"]
    worst = float(np.max(st)) if st.size else math.nan
    n = st.size
    cpu = result.stats.get("mpc_cpu_s", math.nan) / max(n, 1)
    cfg = result.settings["mpc"]
    bound = cfg["tau_max"] if cfg.get("tau_max") is not None else SAFETY_BOUND * cfg["A"]
    peak = result.stats.get("mpc_peak_abs_tau", math.nan)
    t = RTI_TARGETS
    return [
        "| real-time MPC + EKF | value | target | met |",
        "|---|---|---|---|",
        f"| worst abs final heading error | {h:.3g} deg | {t['heading_deg']:g} deg | "
        f"{h <= t['heading_deg']} |",
        f"| abs speed error p95 | {100 * v:.3g}% | {100 * t['speed_abs_p95']:g}% | "
        f"{v <= t['speed_abs_p95']} |",
        f"| worst settling (2 deg) | {worst:.3g} | {t['settling']:g} | {worst <= t['settling']} |",
        f"| peak abs torque / bound | {peak:.4g} / {bound:.4g} | <= bound | "
        f"{peak <= bound * (1 + 1e-12)} |",
        f"| MPC CPU time per sleigh | {cpu:.3g} s | | |",
    ]


# ---------------------------------------------------------------------------------------------
# On the sweep machinery: one chunk of sleighs per task
def sweep_warm() -> None:
    """Import what a chunk loads (the MPC's CasADi/IPOPT, python-control, the RTI and its
    EKF), once per worker."""
    import swimopt.controllers.estimator
    import swimopt.controllers.mpc  # noqa: F401


def sweep_cost(problem, *, quick: bool = False) -> float:
    """Relative cost of a chunk: its MPC runs dominate (one NLP per sample)."""
    s: Settings = problem.settings
    start, stop = s.sleigh_range(quick) or (0, s.quick_n if quick else s.n)
    n_mpc = (s.quick_n_mpc if quick else s.n_mpc) if "mpc" in s.controllers else 0
    return float(max(0, min(stop, n_mpc) - start)) + 1e-3 * (stop - start)


def sweep_point(problem, *, quick: bool = False) -> dict:
    """One chunk: per sleigh (padded to ``chunk_size`` with index -1 and NaN) its index in the
    draw, its ``m, b, c, I`` and each controller's metrics; the design as JSON."""
    s: Settings = problem.settings
    r = _robustness(problem, quick=quick, checkpoint=None, progress=False)
    start, stop = r.settings["sleigh_range"]
    size = max(s.chunk_size, stop - start)

    def pad(values, fill=np.nan) -> tuple[tuple[str], np.ndarray]:
        out = np.full(size, fill, dtype=float)
        out[: len(values)] = values
        return ("sleigh",), out

    values: dict = {"index": pad(np.arange(start, stop), -1.0)}
    values |= {p: pad(r.samples[:, k]) for k, p in enumerate(PARAM_NAMES)}
    for ctrl in CONTROLLERS:
        for metric in METRICS:
            values[f"{ctrl}_{metric}"] = pad(r.metrics.get(ctrl, {}).get(metric, []))
    settings = {k: v for k, v in r.settings.items() if k != "sleigh_range"}
    values["settings_json"] = json.dumps(settings, sort_keys=True)
    keys = ("integral_wall_s", "mpc_wall_s", "mpc_cpu_s")
    values |= {k: float(r.stats.get(k, 0.0)) for k in keys}
    values["mpc_peak_abs_tau"] = float(r.stats.get("mpc_peak_abs_tau", np.nan))
    return values


def result_from_sweep(ds, nominal: SleighParams) -> tuple[RobustnessResult, dict]:
    """The chunks of a sweep store joined into one result (of the sleighs it holds), and the
    coverage: sleighs found, expected, chunks ok/failed/missing."""
    status = ds["status"].values.ravel()
    ok = status == "ok"
    settings = json.loads(str(ds["settings_json"].values.ravel()[ok][0])) if ok.any() else {}
    names = ["index", *PARAM_NAMES, *(f"{c}_{m}" for c in CONTROLLERS for m in METRICS)]
    flat = {k: ds[k].values.reshape(status.size, -1)[ok].ravel() for k in names}
    keep = flat["index"] >= 0
    order = np.argsort(flat["index"][keep], kind="stable")
    col = {k: v[keep][order] for k, v in flat.items()}
    index = col["index"].astype(int)
    if len(set(index)) != index.size:
        raise InvalidParameterError("sweep", "chunks", "chunks that do not overlap")
    metrics = {}
    n_mpc = settings.get("n_mpc", 0)
    for ctrl in CONTROLLERS:
        mine = index < n_mpc if ctrl == "mpc" else np.ones(index.size, dtype=bool)
        # a controller the chunks did not run is NaN padding only (the settings do not list
        # the controllers)
        ran = np.isfinite(col[f"{ctrl}_heading_error_deg"][mine]).any()
        if ctrl in settings.get("controllers", CONTROLLERS) and mine.any() and ran:
            metrics[ctrl] = {m: col[f"{ctrl}_{m}"][mine] for m in METRICS}
    samples = np.column_stack([col[p] for p in PARAM_NAMES])
    coverage = {
        "sleighs": int(index.size),
        "expected": int(settings.get("n", 0)),
        "chunks_ok": int(ok.sum()),
        "chunks_failed": int((status == "failed").sum()),
        "chunks_missing": int((status == "missing").sum()),
        "contiguous": bool(index.size and (index == np.arange(index.size)).all()),
    }
    stats = {"n": int(index.size), "coverage": coverage}
    for k in ("integral_wall_s", "mpc_wall_s", "mpc_cpu_s"):
        stats[k] = float(np.nansum(ds[k].values)) if k in ds else 0.0
    if "mpc_peak_abs_tau" in ds and np.isfinite(ds["mpc_peak_abs_tau"].values).any():
        stats["mpc_peak_abs_tau"] = float(np.nanmax(ds["mpc_peak_abs_tau"].values))
    result = RobustnessResult(nominal=nominal, samples=samples, metrics=metrics,
                              settings=settings | {"sleigh_range": [0, int(index.size)]},
                              stats=stats)  # fmt: skip
    return result, coverage


def sweep_report(ds, out_dir: Path, *, spec=None) -> tuple[dict[str, Path], str]:
    """The report section of a Monte Carlo swept over ``monte_carlo_turn.chunk``: the joined
    distributions (``monte_carlo.{json,nc,png}`` in ``out_dir``) and the table."""
    if spec is None or spec.base.sleigh is None:
        raise InvalidParameterError("spec", spec, "the sweep (its base problem's nominal sleigh)")
    if "index" not in ds or not (ds["status"].values == "ok").any():
        return {}, "No chunk of the Monte Carlo finished.\n"
    result, cov = result_from_sweep(ds, spec.base.sleigh)
    out_dir = Path(out_dir)
    result.save(out_dir)
    note = (
        f"#### Monte Carlo on the sweep machinery\n\n{cov['sleighs']} of {cov['expected']} "
        f"sleighs in {cov['chunks_ok']} chunks ({cov['chunks_failed']} failed, "
        f"{cov['chunks_missing']} missing); CPU time integral law "
        f"{result.stats['integral_wall_s']:.1f} s, MPC {result.stats['mpc_wall_s']:.1f} s.\n\n"
    )
    body = markdown(result) + "\n\n![Monte Carlo distributions](monte_carlo.png)\n"
    return {"monte_carlo": out_dir / "monte_carlo.png"}, note + body


class MonteCarloTurnRunner(Runner):
    """Kind ``monte_carlo_turn``: its runner (the contract: :class:`~.base.Runner`)."""

    KIND = KIND
    Settings = Settings
    NEEDS = ("sleigh", "Omega")

    def execute(
        self, problem, out_dir: Path, *, quick: bool, progress: bool, resume: bool
    ) -> RunOutput:
        return run(problem, out_dir, quick=quick, progress=progress)

    def sweep_warm(self) -> None:
        return sweep_warm()

    def sweep_cost(self, problem, *, quick: bool) -> float:
        return sweep_cost(problem, quick=quick)

    def sweep_point(self, problem, *, quick: bool) -> dict:
        return sweep_point(problem, quick=quick)

    def sweep_report(self, ds, out_dir: Path, *, spec=None) -> tuple[dict[str, Path], str]:
        return sweep_report(ds, out_dir, spec=spec)
