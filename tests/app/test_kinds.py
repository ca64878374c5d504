"""The runner contract and the registry of kinds: every kind is a Runner subclass registered by
name, and the README's worked example of adding a kind (its runner, one registry line, its
problem file) runs and reproduces the paper's printed Fig. 2 mean speed."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path
from typing import ClassVar

import pytest
from doc_blocks import blocks

from swimopt.app.kinds import KINDS, runner_for
from swimopt.app.results import RunOutput
from swimopt.app.runners.base import Runner

ROOT = Path(__file__).resolve().parents[2]


def test_every_kind_is_a_runner_registered_under_its_name():
    assert len(KINDS) == 15
    for name, cls in KINDS.items():
        assert issubclass(cls, Runner) and cls.KIND == name
        assert dataclasses.is_dataclass(cls.Settings), name
        assert cls.Settings.__dataclass_params__.frozen, name  # type: ignore[attr-defined]
        assert isinstance(runner_for(name), cls)  # no abstract hook left undefined
        assert set(cls.PAPER_KEYS.values()) <= {"finite", "positive", "nonnegative"}
    with pytest.raises(KeyError, match="unknown kind 'nope'"):
        runner_for("nope")


def test_hooks_are_declared_not_discovered():
    """No kind's hook is found by hasattr or inspect.signature, and no module by importlib."""
    app = ROOT / "swimopt" / "app"
    for path in app.rglob("*.py"):
        text = path.read_text()
        assert not re.search(r"hasattr\(runner|inspect\.signature|import_module", text), path


def test_run_output_is_immutable():
    out = RunOutput(summary={"x": 1.0})
    with pytest.raises(dataclasses.FrozenInstanceError):
        out.markdown = "changed"  # type: ignore[misc]


def _readme_kind_block() -> str:
    text = (ROOT / "README.md").read_text()
    start = text.index("## Adding a problem kind")
    (block,) = [
        b
        for b in blocks(ROOT / "README.md")
        if b.language == "python" and start < text.index(b.code) < text.index("\n## ", start + 1)
    ]
    assert block.not_run is None
    return block.code


def test_readme_adding_a_kind_runs_and_reproduces_fig2():
    namespace: dict = {"__name__": "__doc_blocks__"}
    exec(compile(_readme_kind_block(), "README.md", "exec", dont_inherit=True), namespace)
    full, quick = namespace["full"], namespace["quick"]
    # the paper's printed mean u_x of Fig. 2 (u_y = 0), 0.2533 to four digits
    assert full.comparisons[0].paper == 0.2533
    assert full.comparisons[0].rel_error < 5e-4
    assert full.summary["harmonics"] == 7 and quick.summary["harmonics"] == 3  # quick(settings)
    assert abs(quick.summary["u_c"] - 0.2533) / 0.2533 < 5e-4
    assert "cycle_speed" not in KINDS  # the example leaves the registry as it found it


# ---------------------------------------------------------------------------------------------
# the schema: [forcing] A where the kind runs the given torque, Omega alone where it chooses it
def _shipped_with(tmp_path, name: str, old: str, new: str) -> Path:
    """The shipped problem ``name`` with ``old`` (once in its [forcing] table) made ``new``."""
    text = (ROOT / "problems" / f"{name}.toml").read_text()
    forcing = text.index("[forcing]\n")
    i = text.index(old, forcing)
    path = tmp_path / f"{name}.toml"
    path.write_text(text[:i] + new + text[i + len(old) :])
    return path


@pytest.mark.parametrize(
    "name", ["gait_max_speed", "turn_optimal", "fig3_turn", "turn_comparison", "monte_carlo_turn"]
)
def test_a_kind_that_chooses_the_torque_takes_omega_alone_and_refuses_a(tmp_path, name):
    from swimopt.app.problems import load_problem
    from swimopt.app.runners.base import ForcingFrequency
    from swimopt.errors import ProblemFileError

    problem = load_problem(_shipped_with(tmp_path, name, "Omega = 1.0", "Omega = 1.5"))
    assert problem.forcing == ForcingFrequency(Omega=1.5)
    assert problem.forcing.period == pytest.approx(2 * 3.141592653589793 / 1.5)
    with pytest.raises(ProblemFileError, match=r"forcing\.A.*not used by kind"):
        load_problem(_shipped_with(tmp_path, name, "Omega = 1.0", "A = 1.0\nOmega = 1.0"))
    with pytest.raises(ProblemFileError, match=r"forcing\.Omega"):
        load_problem(_shipped_with(tmp_path, name, "Omega = 1.0", "Omega = -1.0"))


@pytest.mark.parametrize(
    "name", ["fig2_homogeneous", "floquet_fig2", "continuation_fig2", "identify_paper_example"]
)
def test_a_kind_that_runs_the_given_torque_requires_a(tmp_path, name):
    from swimopt.app.problems import load_problem
    from swimopt.errors import ProblemFileError
    from swimopt.torque import CosineTorque

    text = (ROOT / "problems" / f"{name}.toml").read_text()
    line = next(x for x in text[text.index("[forcing]") :].splitlines() if x.startswith("A "))
    kind = load_problem(ROOT / "problems" / f"{name}.toml").kind
    with pytest.raises(ProblemFileError, match=rf"forcing\.A.*required by kind {kind}"):
        load_problem(_shipped_with(tmp_path, name, line + "\n", ""))
    problem = load_problem(_shipped_with(tmp_path, name, line, "A = 0.5"))
    assert isinstance(problem.forcing, CosineTorque) and problem.forcing.A == 0.5


def test_the_shipped_problems_give_no_dummy_amplitude():
    from swimopt.app.problems import load_problem, problem_paths
    from swimopt.app.runners.base import ForcingFrequency

    omega_only = {p.stem for p in problem_paths() if "Omega" in load_problem(p).runner.NEEDS}
    assert omega_only == {
        "gait_max_speed", "gait_cost_of_transport", "turn_optimal", "fig3_turn",
        "turn_comparison", "monte_carlo_turn", "monte_carlo_turn_rti",
    }  # fmt: skip
    for name in omega_only:
        assert isinstance(load_problem(ROOT / "problems" / f"{name}.toml").forcing,
                          ForcingFrequency)  # fmt: skip


def test_problem_settings_are_its_kinds():
    from swimopt.app.problems import Problem, load_problem
    from swimopt.errors import InvalidParameterError

    gait = load_problem(ROOT / "problems" / "gait_max_speed.toml")
    assert isinstance(gait.settings, KINDS["gait"].Settings)
    with pytest.raises(InvalidParameterError, match=r"invalid settings=.*of kind limit_cycle"):
        Problem(name="p", kind="limit_cycle", description="", path="p.toml",
                settings=gait.settings)  # fmt: skip


def test_declared_tables_map_onto_their_settings_and_are_checked(tmp_path, monkeypatch):
    """A kind's further tables (Runner.TABLES) are built by field name; a bad key names
    ``table.key``; an undeclared table is refused; --quick applies quick_tables."""
    from swimopt.app import kinds, problems
    from swimopt.errors import ProblemFileError

    @dataclasses.dataclass(frozen=True, kw_only=True)
    class Extra:
        n: int = 3

    base = KINDS["limit_cycle"]

    class WithExtra(base):  # type: ignore[misc, valid-type]
        TABLES: ClassVar = {"extra": Extra}

        def quick_tables(self, tables):
            return {**tables, "extra": Extra(n=1)}

        def execute(self, problem, out_dir, *, quick, progress, resume):
            return RunOutput(summary={"n": float(problem.tables["extra"].n)})

    monkeypatch.setitem(kinds.KINDS, "limit_cycle", WithExtra)
    text = (ROOT / "problems" / "fig2_homogeneous.toml").read_text()
    path = tmp_path / "p.toml"
    path.write_text(text + "\n[extra]\nn = 7\n")
    problem = problems.load_problem(path)
    assert problem.tables == {"extra": Extra(n=7)}
    assert WithExtra().run(problem, tmp_path / "o", quick=True).summary["n"] == 1.0
    assert WithExtra().run(problem, tmp_path / "o", quick=False).summary["n"] == 7.0
    path.write_text(text)
    assert problems.load_problem(path).tables == {"extra": None}
    path.write_text(text + "\n[extra]\nm = 7\n")
    with pytest.raises(ProblemFileError, match=r"extra\.m"):
        problems.load_problem(path)
    monkeypatch.setitem(kinds.KINDS, "limit_cycle", base)
    path.write_text(text + "\n[extra]\nn = 7\n")
    with pytest.raises(ProblemFileError, match="extra"):
        problems.load_problem(path)


def test_a_sweep_varies_a_declared_table(tmp_path):
    """A sweep's grid may name a kind's further table (Runner.TABLES), e.g. the foil's
    ``[swimmer]``; an unknown field there names the key."""
    from swimopt.app.problems import load_problem
    from swimopt.app.sweeping.spec import make_spec
    from swimopt.errors import ProblemFileError

    base = load_problem(ROOT / "problems" / "foil_identify.toml")
    spec = make_spec(base, {"swimmer.n_panels": [24, 40], "forcing.A": [8.1]})
    assert [p.tables["swimmer"].n_panels for p in spec.problems] == [24, 40]
    assert base.tables["swimmer"].n_panels == 64  # the base is untouched
    with pytest.raises(ProblemFileError, match=r"swimmer\.n_pannels"):
        make_spec(base, {"swimmer.n_pannels": [24]})
