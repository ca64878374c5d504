"""Property-based tests of the problem-file loader: random bytes, mutated shipped files and
random values for every key end in a Problem or a ProblemFileError naming the file, never in
another exception.

The default profile runs a short check; ``HYPOTHESIS_PROFILE=ci`` runs 2,000 cases per test.
"""

from __future__ import annotations

import os
import tomllib
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swimopt import ProblemFileError
from swimopt.app.problems import Problem, load_problem, problem_paths

settings.register_profile(
    "default", max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile(
    "ci", max_examples=2000, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))

SHIPPED = [p.read_bytes() for p in problem_paths()]
TOML_VALUES = st.recursive(
    st.none().map(lambda _: "nan")
    | st.booleans().map(lambda b: "true" if b else "false")
    | st.integers(min_value=-(10**20), max_value=10**20).map(str)
    | st.floats(allow_nan=True, allow_infinity=True).map(
        lambda f: (
            "nan" if f != f else ("inf" if f == float("inf") else "-inf" if f < -1e308 else repr(f))
        )
    )
    | st.text(max_size=30).map(lambda s: '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'),
    lambda inner: st.lists(inner, max_size=4).map(lambda xs: "[" + ", ".join(xs) + "]"),
    max_leaves=8,
)


def _load(tmp_path: Path, data: bytes):
    path = tmp_path / "case.toml"
    path.write_bytes(data)
    try:
        return load_problem(path)
    except ProblemFileError as exc:
        assert str(path) in str(exc)
        return exc


@given(data=st.binary(max_size=400))
def test_random_bytes(tmp_path_factory, data):
    out = _load(tmp_path_factory.mktemp("b"), data)
    assert isinstance(out, Problem | ProblemFileError)


@given(
    index=st.integers(0, len(SHIPPED) - 1),
    cut=st.integers(0, 10_000),
    junk=st.binary(max_size=8),
)
def test_mutated_shipped_files(tmp_path_factory, index, cut, junk):
    base = SHIPPED[index]
    cut = cut % (len(base) + 1)
    out = _load(tmp_path_factory.mktemp("m"), base[:cut] + junk + base[cut + len(junk) :])
    assert isinstance(out, Problem | ProblemFileError)


@given(index=st.integers(0, len(SHIPPED) - 1), key_pick=st.integers(0, 10_000), value=TOML_VALUES)
def test_random_value_for_a_shipped_key(tmp_path_factory, index, key_pick, value):
    """Replace one ``key = value`` line of a shipped file by a random value."""
    lines = SHIPPED[index].decode().splitlines()
    keyed = [i for i, line in enumerate(lines) if "=" in line and not line.lstrip().startswith("#")]
    i = keyed[key_pick % len(keyed)]
    key = lines[i].split("=", 1)[0]
    lines[i] = f"{key}= {value}"
    text = "\n".join(lines)
    try:
        tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        pass  # still a valid case: the loader must say "invalid TOML"
    out = _load(tmp_path_factory.mktemp("v"), text.encode())
    assert isinstance(out, Problem | ProblemFileError)
