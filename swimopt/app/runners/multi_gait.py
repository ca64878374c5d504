"""Kind ``multi_gait``: one surrogate sleigh across gaits, with the leave-one-out check
(:func:`swimopt.identify.leave_one_out`, the stacked problem (39) over several limit cycles).

The "truth" is the ``[sleigh]`` with the ``[slip]`` (periodic, prescribed), its limit cycles
computed by harmonic balance with ``truth_harmonics`` harmonics over the grid of gaits
``amplitudes`` x ``frequencies``. Surrogates are identified from the paper's balance equations
(``harmonics`` = 1: problem (39)) in one or both settings:

* ``slip``: the slip is known and used in the balance equations (the model error is only the
  one-harmonic truncation);
* ``no_slip``: a no-slip sleigh is fitted, as the paper does for the foil (the model error
  includes the unmodelled slip).

For each setting: the leave-one-out map (a sleigh fitted on all the other gaits predicts the
left-out gait's mean speed (18) by its own harmonic balance), against the per-gait surrogates
(each fitted on its own gait) and the surrogate of one reference gait predicting all others.
The report states the largest block of gaits (a range of A times a range of Omega) over which
each surrogate predicts every gait's mean speed within 1% and 5% (:func:`good_rectangle`).
``python studies/multi_gait_surrogate.py`` runs the same from the command line.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from ..._validation import check_array, check_int
from ...errors import InvalidParameterError
from ...periodic import harmonic_balance
from ...sleigh import CosineTorque
from ..io import write_json
from .base import Runner, RunOutput, run_folder

KIND = "multi_gait"
SETTINGS = ("slip", "no_slip")


@dataclass(frozen=True, kw_only=True)
class Settings:
    """Settings of a ``multi_gait`` problem.

    Parameters
    ----------
    amplitudes, frequencies
        The grid of gaits: torque amplitudes ``A`` > 0 and frequencies ``Omega`` > 0 [rad/time]
        (at least 3 gaits in all).
    quick_amplitudes, quick_frequencies
        The grid of the quick run.
    truth_harmonics
        Harmonics of the truth's limit cycles, in [1, 40].
    harmonics
        ``K`` of the balance equations of the fits, in [1, truth_harmonics].
    predict_harmonics
        Harmonics of the surrogates' own balance predicting the speed, in [1, 40].
    settings
        A non-empty subset of ``["slip", "no_slip"]``.
    reference
        ``[A, Omega]``: the single-gait surrogate compared with is the gait nearest to it.
    """

    amplitudes: tuple[float, ...] = (0.4, 0.8, 1.2, 1.6, 2.0, 2.4)
    frequencies: tuple[float, ...] = (0.5, 0.7, 0.9, 1.1, 1.3, 1.5)
    quick_amplitudes: tuple[float, ...] = (0.5, 1.0, 2.0)
    quick_frequencies: tuple[float, ...] = (0.6, 1.0, 1.4)
    truth_harmonics: int = 3
    harmonics: int = 1
    predict_harmonics: int = 3
    settings: tuple[str, ...] = SETTINGS
    reference: tuple[float, float] = (1.0, 1.0)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        for name in ("amplitudes", "frequencies", "quick_amplitudes", "quick_frequencies"):
            v = check_array(name, getattr(self, name), ndim=1)
            if v.size < 1 or np.any(v <= 0) or len(set(v.tolist())) != v.size:
                raise InvalidParameterError(name, getattr(self, name), "distinct numbers > 0")
            set_(self, name, tuple(float(x) for x in v))
        for a, f in (("amplitudes", "frequencies"), ("quick_amplitudes", "quick_frequencies")):
            if len(getattr(self, a)) * len(getattr(self, f)) < 3:
                raise InvalidParameterError(a, getattr(self, a), f"at least 3 gaits with {f}")
        set_(
            self,
            "truth_harmonics",
            check_int("truth_harmonics", self.truth_harmonics, low=1, high=40),
        )
        set_(
            self,
            "harmonics",
            check_int("harmonics", self.harmonics, low=1, high=self.truth_harmonics),
        )
        set_(
            self,
            "predict_harmonics",
            check_int("predict_harmonics", self.predict_harmonics, low=1, high=40),
        )
        if (
            isinstance(self.settings, str)
            or not self.settings
            or set(self.settings) - set(SETTINGS)
        ):
            raise InvalidParameterError("settings", self.settings, f"a subset of {SETTINGS}")
        set_(self, "settings", tuple(self.settings))
        ref = check_array("reference", self.reference, ndim=1)
        if ref.size != 2:
            raise InvalidParameterError("reference", self.reference, "[A, Omega]")
        set_(self, "reference", (float(ref[0]), float(ref[1])))

    def gaits(self, quick: bool = False) -> list[tuple[float, float]]:
        """``(A, Omega)`` of every gait, the amplitude varying fastest."""
        amps = self.quick_amplitudes if quick else self.amplitudes
        freqs = self.quick_frequencies if quick else self.frequencies
        return [(A, W) for W in freqs for A in amps]


def _reference_index(gaits, ref) -> int:
    return int(np.argmin([abs(A - ref[0]) + abs(W - ref[1]) for A, W in gaits]))


def leave_one_out_maps(problem, *, quick: bool = False, progress: bool = False) -> dict:
    """The truth's limit cycles over the gaits and the leave-one-out check of each setting."""
    from ...identify import leave_one_out

    s: Settings = problem.settings
    gaits = s.gaits(quick)
    cycles = [
        harmonic_balance(
            problem.sleigh,
            CosineTorque(A=A, Omega=W),
            slip=problem.slip,
            harmonics=s.truth_harmonics,
        )
        for A, W in tqdm(gaits, desc="truth limit cycles", disable=not progress)
    ]
    ref = _reference_index(gaits, s.reference)
    return {
        name: leave_one_out(
            cycles,
            harmonics=s.harmonics,
            predict_harmonics=s.predict_harmonics,
            use_slip=name == "slip",
            reference=ref,
        )
        for name in s.settings
    }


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
    """The report section: per setting the error table and the ranges of good gaits."""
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


def run(problem, out_dir: Path, *, quick: bool = False, progress: bool = True) -> RunOutput:
    out_dir = run_folder(problem, out_dir, needs=("sleigh",))
    maps = leave_one_out_maps(problem, quick=quick, progress=progress)
    figures = {}
    summary: dict = {"gaits": len(problem.settings.gaits(quick))}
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
    Settings = Settings
    NEEDS = ("sleigh",)

    def execute(
        self, problem, out_dir: Path, *, quick: bool, progress: bool, resume: bool
    ) -> RunOutput:
        return run(problem, out_dir, quick=quick, progress=progress)


settings_from_table = MultiGaitRunner.settings_from_table
