"""Issue 11, deliverable 6: interrupted stability maps and identification runs, like the
foil's (tests/foil_swimming/test_free_swimming.py::test_resume_equals_uninterrupted):
interrupt mid-run (a KeyboardInterrupt injected from inside the computation), resume, get
the result of an uninterrupted run, and lose no finished work."""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import numpy as np
import pytest

import swimopt.periodic.stability_map as smod
from swimopt._checkpoint import DirectoryStore
from swimopt.app.cli import main
from swimopt.app.problems import load_problem
from swimopt.app.run import run_problem
from swimopt.periodic.floquet_study import FloquetSettings, _stability_map

ROOT = Path(__file__).resolve().parents[2]
N = 3  # a 3 x 3 map: three rows of three points


class _Interrupt:
    """Wraps ``target``; raises KeyboardInterrupt at call number ``at`` (a Ctrl-C)."""

    def __init__(self, target, at: int | None):
        self.target, self.at, self.calls = target, at, 0

    def __call__(self, *args, **kwargs):
        self.calls += 1
        if self.at is not None and self.calls == self.at:
            raise KeyboardInterrupt
        return self.target(*args, **kwargs)


def test_floquet_stability_map_resumes_from_its_checkpoint_in_the_run_folder(tmp_path, monkeypatch):
    # the Floquet study's map (the report passes DirectoryStore(<run folder>/checkpoints))
    problem = load_problem(ROOT / "problems" / "floquet_fig2.toml")
    s = problem.settings
    assert isinstance(s, FloquetSettings)
    s = dataclasses.replace(s, grid=N)
    P = problem.sleigh
    full = _stability_map(P, None, s, progress=False, store=None)

    out = tmp_path / "run"
    out.mkdir()
    store = DirectoryStore(out / "checkpoints")
    solve = _Interrupt(smod._solve_point, at=2 * N + 1)  # the first point of the third row
    monkeypatch.setattr(smod, "_solve_point", solve)
    with pytest.raises(KeyboardInterrupt):
        _stability_map(P, None, s, progress=False, store=store)
    with np.load(out / "checkpoints" / smod.CHECKPOINT_KEY) as data:  # two rows are kept
        assert data["row_done"].tolist() == [[True, True, False]]

    solve.at, solve.calls = None, 0
    resumed = _stability_map(P, None, s, progress=False, store=store)
    assert solve.calls == N  # only the unfinished row was solved again
    for name in ("spectral_radius", "mean_speed"):
        np.testing.assert_allclose(
            resumed.dataset[name].values,
            full.dataset[name].values,
            rtol=1e-9,
            atol=1e-12,
            err_msg=name,
        )  # atol: a mean speed of 1e-4 agrees to 1e-13 (Newton's last step from another start)
    # the resumed row starts from harmonic balance, not from the previous row's orbit: the
    # same orbit to the solver's tolerance, so its defect (1e-7 here) agrees to ~1e-9
    np.testing.assert_allclose(
        resumed.dataset["relative_defect"].values,
        full.dataset["relative_defect"].values,
        rtol=0,
        atol=1e-8,
    )


def test_identification_run_interrupted_exits_130_and_resumes(tmp_path, monkeypatch, capsys):
    import swimopt.identify.roundtrip as roundtrip

    problem = ROOT / "problems" / "identify_paper_example.toml"
    out = tmp_path / "run"
    args = ["run", str(problem), "--out", str(out), "--quick", "--no-progress"]
    # Ctrl-C during the long part: the surrogate's simulation of hundreds of periods
    # (simulate_from_rest, which the runner calls)
    sim = _Interrupt(roundtrip.simulate, at=1)
    monkeypatch.setattr(roundtrip, "simulate", sim)
    assert main(args) == 130
    assert "--resume" in capsys.readouterr().err
    # an interrupted run never looks finished, and leaves no half-written file
    assert not (out / "result.json").exists()
    assert not [f for f in out.rglob("*") if f.name.endswith(".tmp")]

    assert main([*args, "--resume"]) == 0
    resumed = json.loads((out / "result.json").read_text())
    fresh_out = tmp_path / "fresh"
    assert main(["run", str(problem), "--out", str(fresh_out), "--quick", "--no-progress"]) == 0
    fresh = json.loads((fresh_out / "result.json").read_text())
    for key in ("m", "b", "c", "alpha", "surrogate_mean_speed_simulation"):
        assert resumed["summary"][key] == pytest.approx(fresh["summary"][key], rel=1e-12), key
    # the resumed record is reused as is: no work is done again
    sim.calls = 0
    assert main([*args, "--resume"]) == 0 and sim.calls == 0


SMALL_FOIL = {
    r'name = "foil_identify"': 'name = "foil_identify_small"',
    r"\nperiods = 30[^\n]*": "\nperiods = 6",  # quick: at most 8 periods, 2 fitted, 32 panels
    r"n_panels = 64[^\n]*": "n_panels = 16",
    r"steps_per_period = 32": "steps_per_period = 16",
    r"checkpoint_every = 5.0": "checkpoint_every = 1.0",
}


@pytest.mark.slow
def test_foil_identification_resumes_from_its_checkpoint(tmp_path, monkeypatch):
    import swimopt.foil.free_swimming as fs

    text = (ROOT / "problems" / "foil_identify.toml").read_text()
    for pattern, new in SMALL_FOIL.items():
        text = re.sub(pattern, new, text)
    path = tmp_path / "foil_identify_small.toml"
    path.write_text(text)
    problem = load_problem(path)
    total = 6 * 16  # steps of the quick run
    full = run_problem(problem, tmp_path / "full", quick=True, progress=False)

    step = _Interrupt(fs._after_step, at=40)  # 2.5 periods in: checkpoints at 16 and 32
    monkeypatch.setattr(fs, "_after_step", step)
    out = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        run_problem(problem, out, quick=True, progress=False)
    assert not (out / "result.json").exists()

    step.at, step.calls = None, 0
    resumed = run_problem(problem, out, quick=True, progress=False, resume=True)
    # continued from the checkpoint at step 32: the steps before it were not redone
    assert step.calls == total - 32
    for key in ("m", "b", "c", "alpha", "u_c", "foil_mean_speed_bl_per_s"):
        assert resumed.summary[key] == pytest.approx(full.summary[key], rel=1e-9), key
