"""Kind ``monte_carlo_turn``: the Fig. 3 turn designed on a nominal surrogate and run on
many sleighs drawn around it (:func:`~swimopt.controllers.robustness.turn_robustness`).

The kind's table is :class:`~swimopt.controllers.robustness.RobustnessSettings`, field by
field. ``run`` computes the whole draw in one process, the MPC sleigh by sleigh, each finished
MPC run kept in ``OUT/checkpoints/mpc_runs.jsonl`` (``--resume`` continues them; a run without
it starts over). The quick run (:func:`quick_settings`) is the first 50 sleighs of the same
draw, the MPC on its first 2. A large Monte Carlo runs on the sweep machinery instead
(``problems/monte_carlo_turn_sweep.toml``): a sweep over ``monte_carlo_turn.chunk`` makes
each chunk of ``chunk_size`` sleighs one Dask task (``sweep_point``: both controllers on the
chunk's sleighs, MPC on those below ``n_mpc``), stored as it finishes and resumable
(``swimopt sweep FILE --resume``); ``sweep_report`` joins the chunks into one distribution.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..._checkpoint import DirectoryStore
from ...controllers.mpc import SAFETY_BOUND
from ...controllers.robustness import (
    CHECKPOINT_KEY,
    CONTROLLERS,
    METRICS,
    PARAM_NAMES,
    RobustnessResult,
    RobustnessSettings,
    turn_robustness,
)
from ...errors import InvalidParameterError
from ...sleigh import SleighParams
from ..io import write_json
from .base import ProblemLike, Runner, RunOutput, run_folder
from .base import settings_from_table as _from_table

KIND = "monte_carlo_turn"
#: the kind's table is the settings of turn_robustness, field by field
Settings = RobustnessSettings
#: the quick run: the first QUICK_N sleighs of the same draw, the MPC on its first QUICK_N_MPC
QUICK_N = 50
QUICK_N_MPC = 2


def settings_from_table(table: dict, path: str) -> RobustnessSettings:
    return _from_table(RobustnessSettings, table, path, KIND)


def quick_settings(s: RobustnessSettings) -> RobustnessSettings:
    """The quick run's settings: the first :data:`QUICK_N` sleighs of the same seeded draw
    (a chunk of it keeps its index), the MPC on the first :data:`QUICK_N_MPC` of them."""
    n = min(s.n, QUICK_N)
    n_mpc = min(n, QUICK_N_MPC, s.n_mpc if s.n_mpc is not None else min(20, s.n))
    return dataclasses.replace(s, n=n, n_mpc=n_mpc)


def _robustness(
    problem: ProblemLike,
    settings: RobustnessSettings,
    *,
    store: DirectoryStore | None,
    progress: bool,
) -> RobustnessResult:
    assert problem.sleigh is not None and problem.forcing is not None  # NEEDS: sleigh, Omega
    return turn_robustness(
        problem.sleigh,
        settings=settings,
        Omega=problem.forcing.Omega,
        slip=problem.slip,
        store=store,
        progress=progress,
    )


def run(
    problem: ProblemLike,
    out_dir: Path,
    *,
    quick: bool = False,
    progress: bool = True,
    resume: bool = False,
) -> RunOutput:
    """Run ``problem`` (its quick variant with ``quick``): :meth:`MonteCarloTurnRunner.run`."""
    return MonteCarloTurnRunner().run(
        problem, out_dir, quick=quick, progress=progress, resume=resume
    )


def _execute(problem: ProblemLike, out_dir: Path, *, progress: bool, resume: bool) -> RunOutput:
    out_dir = run_folder(problem, out_dir, needs=("sleigh", "forcing"))
    # finished MPC runs, one line per sleigh; --resume continues them, a fresh run forgets them
    store = DirectoryStore(out_dir / "checkpoints")
    if not resume:
        store.delete(CHECKPOINT_KEY)
    result = _robustness(problem, problem.settings, store=store, progress=progress)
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


def _point_settings(problem: ProblemLike, quick: bool) -> RobustnessSettings:
    """A sweep point's settings: the point's (its :func:`quick_settings` with ``quick``)."""
    return quick_settings(problem.settings) if quick else problem.settings


def sweep_cost(problem: ProblemLike, *, quick: bool = False) -> float:
    """Relative cost of a chunk: its MPC runs dominate (one NLP per sample)."""
    s = _point_settings(problem, quick)
    start, stop = s.sleighs
    return float(max(0, min(stop, s.mpc_runs) - start)) + 1e-3 * (stop - start)


def sweep_point(problem: ProblemLike, *, quick: bool = False) -> dict:
    """One chunk: per sleigh (padded to ``chunk_size`` with index -1 and NaN) its index in the
    draw, its ``m, b, c, I`` and each controller's metrics; the design as JSON."""
    s = _point_settings(problem, quick)
    r = _robustness(problem, s, store=None, progress=False)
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
    result = RobustnessResult(
        nominal=nominal,
        samples=samples,
        metrics=metrics,
        settings=settings | {"sleigh_range": [0, int(index.size)]},
        stats=stats,
    )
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
    """Kind ``monte_carlo_turn``: its runner (the contract: :class:`~.base.Runner`); its table
    is :class:`~swimopt.controllers.robustness.RobustnessSettings`."""

    KIND = KIND
    Settings = RobustnessSettings
    NEEDS = ("sleigh", "Omega")

    def quick(self, settings: RobustnessSettings) -> RobustnessSettings:
        return quick_settings(settings)

    def execute(
        self, problem: ProblemLike, out_dir: Path, *, quick: bool, progress: bool, resume: bool
    ) -> RunOutput:
        return _execute(problem, out_dir, progress=progress, resume=resume)

    def sweep_warm(self) -> None:
        return sweep_warm()

    def sweep_cost(self, problem: ProblemLike, *, quick: bool) -> float:
        return sweep_cost(problem, quick=quick)

    def sweep_point(self, problem: ProblemLike, *, quick: bool) -> dict:
        return sweep_point(problem, quick=quick)

    def sweep_report(
        self, ds: Any, out_dir: Path, *, spec: Any = None
    ) -> tuple[dict[str, Path], str]:
        return sweep_report(ds, out_dir, spec=spec)
