"""The import contracts of pyproject.toml ([tool.importlinter]), one test each: one-way
layers, the foil independent of the sleigh, no cycles, cvxpy / casadi / dask behind their
boundaries. import-linter (grimp) reads every import statement, function-level ones
included.

A contract broken until another branch lands goes into ``PENDING`` (``xfail(strict=True)``,
so it turns into a failure, and the entry must go, the moment it is kept); none is.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CONTRACTS = [
    c["id"]
    for c in tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"][
        "contracts"
    ]
]
PENDING: dict[str, str] = {}  # every contract holds since h1-symbolic and h3-foil landed


def _lint_imports() -> str:
    exe = shutil.which("lint-imports", path=str(Path(sys.executable).parent))
    return exe or shutil.which("lint-imports") or "lint-imports"


@pytest.mark.parametrize(
    "contract",
    [
        pytest.param(c, marks=pytest.mark.xfail(strict=True, reason=PENDING[c]))
        if c in PENDING
        else c
        for c in CONTRACTS
    ],
)
def test_contract_is_kept(contract, tmp_path_factory):
    cache = tmp_path_factory.getbasetemp() / "import-linter-cache"
    proc = subprocess.run(
        [_lint_imports(), "--no-logo", "--contract", contract, "--cache-dir", str(cache)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-2000:]


def test_every_contract_has_an_id():
    assert len(CONTRACTS) == len(set(CONTRACTS)) >= 6
