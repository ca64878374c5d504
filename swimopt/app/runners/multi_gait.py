"""Kind ``multi_gait``: one surrogate sleigh across gaits, with the leave-one-out check
(:func:`swimopt.identify.leave_one_out`, the stacked problem (39) over several limit cycles).

The "truth" is the ``[sleigh]`` with the ``[slip]`` (periodic, prescribed), its limit cycles
computed by harmonic balance with ``truth_harmonics`` harmonics over the grid of gaits
``amplitudes`` x ``frequencies``. Surrogates are identified from the paper's balance equations
(``harmonics`` = 1: problem (39)) in one or both ``fits``:

* ``slip``: the slip is known and used in the balance equations (the model error is only the
  one-harmonic truncation);
* ``no_slip``: a no-slip sleigh is fitted, as the paper does for the foil (the model error
  includes the unmodelled slip).

The ``[multi_gait]`` table is :class:`~swimopt.identify.MultiGaitSettings`, the settings of
:func:`swimopt.identify.leave_one_out_grid`, which computes the maps; ``--quick`` runs the
grid :data:`QUICK_AMPLITUDES` x :data:`QUICK_FREQUENCIES`.

For each fit: the leave-one-out map (a sleigh fitted on all the other gaits predicts the
left-out gait's mean speed (18) by its own harmonic balance), against the per-gait surrogates
(each fitted on its own gait) and the surrogate of one reference gait predicting all others.
The report states the largest block of gaits (a range of A times a range of Omega) over which
each surrogate predicts every gait's mean speed within 1% and 5% (:func:`good_rectangle`).
``python studies/multi_gait_surrogate.py`` runs the same from the command line.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from ...errors import InvalidParameterError
from ...identify.settings import MultiGaitSettings
from ..io import write_json
from .base import ProblemLike, Runner, RunOutput, run_folder

KIND = "multi_gait"
#: the grid of gaits of the ``--quick`` run (9 gaits)
QUICK_AMPLITUDES = (0.5, 1.0, 2.0)
QUICK_FREQUENCIES = (0.6, 1.0, 1.4)


def leave_one_out_maps(problem: ProblemLike, *, progress: bool = False) -> dict:
    """The truth's limit cycles over the gaits and the leave-one-out check of each fit."""
    from ...identify import leave_one_out_grid

    if problem.sleigh is None:  # NEEDS: load_problem refuses such a file; a hand-made one
        raise InvalidParameterError("problem", problem.name, "a problem with a [sleigh] table")
    return leave_one_out_grid(
        problem.sleigh, problem.settings, slip=problem.slip, progress=progress
    )


def good_rectangle(loo, name: str = "loo_error", tol: float = 0.01) -> dict:
    """The largest block of the grid of gaits (a range of ``A`` times a range of ``Omega``)
    over which every ``|error| <= tol``: ``{"A": [lo, hi], "Omega": [lo, hi], "n": gaits}``
    (``n = 0`` if none). Unlike the span of the good gaits, every gait inside is good."""
    amps, freqs = np.unique(loo.A), np.unique(loo.Omega)
    good = np.zeros((freqs.size, amps.size), dtype=bool)
    e = np.abs(getattr(loo, name))
    for A, W, v in zip(loo.A, loo.Omega, e, strict=True):
        good[np.searchsorted(freqs, W), np.searchsorted(amps, A)] = bool(v <= tol)
    best: tuple[int, tuple[int, int, int, int] | None] = (0, None)
    for i0 in range(freqs.size):
        for i1 in range(i0, freqs.size):
            rows = np.all(good[i0 : i1 + 1], axis=0).tolist()
            j0 = 0
            for j in range(amps.size + 1):  # the longest runs of good columns
                if j == amps.size or not rows[j]:
                    area = (i1 - i0 + 1) * (j - j0)
                    if area > best[0]:
                        best = (area, (i0, i1, j0, j - 1))
                    j0 = j + 1
    if best[1] is None:
        return {"A": None, "Omega": None, "n": 0}
    i0, i1, j0, j1 = best[1]
    return {
        "A": [float(amps[j0]), float(amps[j1])],
        "Omega": [float(freqs[i0]), float(freqs[i1])],
        "n": best[0],
    }


def _range_text(r: dict) -> str:
    if not r["n"]:
        return "no block of gaits"
    return (
        f"A {r['A'][0]:g}-{r['A'][1]:g} x Omega {r['Omega'][0]:g}-{r['Omega'][1]:g} "
        f"({r['n']} gaits)"
    )


def markdown(maps: dict, n_gaits: int) -> str:
    """The report section: per fit the error table and the ranges of good gaits."""
    lines = [
        f"One sleigh fitted across {n_gaits} gaits (stacked (39)); leave-one-out: the sleigh "
        "fitted without a gait predicts its mean speed (18). |error| of the predicted mean "
        "speed, in %:",
        "",
        "| setting | surrogate | median | max | within 1% | within 5% | failed |",
        "|---|---|---|---|---|---|---|",
    ]
    labels = {
        "loo_error": "leave-one-out (one sleigh, gait left out)",
        "own_error": "per-gait (each gait its own sleigh)",
        "reference_error": "one reference gait's sleigh",
        "all_error": "one sleigh on all gaits (in sample)",
    }
    for name, loo in maps.items():
        for key, row in loo.summary().items():
            lines.append(
                f"| {name} | {labels[key]} | {100 * row['median']:.3g} | {100 * row['max']:.3g}"
                f" | {row['within_1pct']}/{row['n']} | {row['within_5pct']}/{row['n']} | "
                f"{row['failed']} |"
            )
    lines.append("")
    lines.append(
        "Largest blocks of gaits (a range of A times a range of Omega) over which "
        "every gait's mean speed is predicted within the tolerance:"
    )
    lines.append("")
    for name, loo in maps.items():
        ref = f"A = {loo.A[loo.reference]:g}, Omega = {loo.Omega[loo.reference]:g}"
        keys = ("loo_error", "own_error", "reference_error")
        block = {(k, t): _range_text(good_rectangle(loo, k, t / 100)) for k in keys for t in (1, 5)}
        lines.append(
            f"- **{name}**: one sleigh (leave-one-out) within 1% over {block['loo_error', 1]},"
            f" within 5% over {block['loo_error', 5]}; per-gait surrogates within 1% over "
            f"{block['own_error', 1]}, within 5% over {block['own_error', 5]}; the sleigh of "
            f"the one gait {ref} within 1% over {block['reference_error', 1]}, within 5% over"
            f" {block['reference_error', 5]}."
        )
    return "\n".join(lines) + "\n"


def _run(problem: ProblemLike, out_dir: Path, *, progress: bool = True) -> RunOutput:
    out_dir = run_folder(problem, out_dir, needs=("sleigh",))
    maps = leave_one_out_maps(problem, progress=progress)
    figures = {}
    summary: dict = {"gaits": len(problem.settings.gaits())}
    for name, loo in maps.items():
        loo.save(out_dir / name)
        figures[f"leave_one_out_{name}"] = out_dir / name / "leave_one_out.png"
        summary[name] = {
            "summary": loo.summary(),
            **{
                f"{k}_block_{p}pct": good_rectangle(loo, k, p / 100)
                for k in ("loo_error", "own_error", "reference_error")
                for p in (1, 5)
            },
            "all_gaits_sleigh": loo.all_fit.to_dict()["params"],
        }
    write_json(out_dir / "summary_multi_gait.json", summary)  # NaN: null, noted
    return RunOutput(summary=summary, figures=figures, markdown=markdown(maps, summary["gaits"]))


class MultiGaitRunner(Runner):
    """Kind ``multi_gait``: its runner (the contract: :class:`~.base.Runner`)."""

    KIND = KIND
    Settings = MultiGaitSettings
    NEEDS = ("sleigh",)

    def quick(self, settings: MultiGaitSettings) -> MultiGaitSettings:
        """The ``--quick`` run's grid: :data:`QUICK_AMPLITUDES` x :data:`QUICK_FREQUENCIES`."""
        return dataclasses.replace(
            settings, amplitudes=QUICK_AMPLITUDES, frequencies=QUICK_FREQUENCIES
        )

    def execute(
        self, problem, out_dir: Path, *, quick: bool, progress: bool, resume: bool
    ) -> RunOutput:
        return _run(problem, out_dir, progress=progress)


#: ``run(problem, out_dir, *, quick=False, progress=True)``: the quick variant applied
run = MultiGaitRunner().run
settings_from_table = MultiGaitRunner.settings_from_table
