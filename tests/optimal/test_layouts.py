"""swimopt/optimal/ on the ``_symbolic`` boundary (issue 20 item 4): no parameter or decision
vector is indexed by position outside ``swimopt/_symbolic.py`` (its blocks are named:
:class:`swimopt._symbolic.ParameterLayout`), no layout is searched with ``.index``, and CasADi
is imported only by the modules that build a symbolic model or solver."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

from swimopt._symbolic import GAIT_PARAMETERS, OPTIMAL_PHYSICAL

OPTIMAL = Path(__file__).parents[2] / "swimopt" / "optimal"
#: the names this package binds to a parameter or decision vector (numeric or symbolic)
VECTORS = {"p", "p_blunt", "p_last", "phys", "q", "P_", "w", "w0", "x_nlp"}
#: the modules that build a symbolic model or an NLP (CasADi's users)
SYMBOLIC = {"_nlp.py", "_transcription.py", "turn.py"}
#: files left out of the check until their owner brings them onto the boundary (none: the
#: turn files of task B pass it too; their own layout TURN_PARAMS is B's to move)
PENDING: set[str] = set()


def _int_index(node: ast.expr) -> bool:
    """An int constant (``p[4]``, ``p[-1]``) or a slice with int-constant bounds (``p[:4]``)."""
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        node = node.operand
    if isinstance(node, ast.Constant):
        return isinstance(node.value, int) and not isinstance(node.value, bool)
    if isinstance(node, ast.Slice):
        bounds = [b for b in (node.lower, node.upper, node.step) if b is not None]
        return all(_int_index(b) for b in bounds)
    if isinstance(node, ast.Tuple):
        return any(_int_index(e) for e in node.elts)
    return False


def violations(source: str, vectors: frozenset[str] | set[str] = VECTORS) -> list[str]:
    """Positional reads of a vector named in ``vectors`` and ``.index`` calls on a layout
    (an UPPER_CASE name), as ``line: text``."""
    out = []
    for node in ast.walk(ast.parse(source)):
        if (
            isinstance(node, ast.Subscript)
            and isinstance(node.value, ast.Name)
            and node.value.id in vectors
            and _int_index(node.slice)
        ):
            out.append(f"{node.lineno}: {ast.unparse(node)}")
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Attribute)
            and node.func.attr == "index"
            and isinstance(node.func.value, ast.Name)
            and node.func.value.id.isupper()
        ):
            out.append(f"{node.lineno}: {ast.unparse(node)}")
    return out


def test_the_check_finds_what_it_forbids():
    bad = "m = phys[0]\nb = p[4], p[5]\nu = w[:3]\ni = PARAMS.index('T')\nx = q[-1]\n"
    assert len(violations(bad)) == 6
    good = "m = phys.m\nu = w[tr.i_u]\nX = w[Xi[k].tolist()]\nT = L.unpack(p).T\nz = X[0]\n"
    assert violations(good) == []


#: beyond optimal/: the other modules that pack a parameter vector or pose an NLP / Newton
#: system on named unknowns (speed tracking's (z, A), collocation's X, Z, theta_N blocks, the
#: compiled integrators' SLEIGH vectors, the real-time QP's (du, slacks) and its constants, the
#: EKF's augmented state)
BEYOND = (
    "periodic/tracking.py",
    "periodic/collocation.py",
    "sleigh/compiled.py",
    "sleigh/simulate.py",
    "controllers/realtime.py",
    "controllers/estimator.py",
)


@pytest.mark.parametrize(
    "path",
    [f"optimal/{p.name}" for p in sorted(OPTIMAL.glob("*.py")) if p.name not in PENDING]
    + list(BEYOND),
)
def test_no_positional_reads_of_a_parameter_or_decision_vector(path):
    assert violations((OPTIMAL.parent / path).read_text()) == []


#: the continuation's bordered unknowns: a branch point y = (w, lambda) and the fold
#: system's z = (w, v, lambda) (named: arclength.branch_layout, folds.fold_layout)
CONTINUATION = ("periodic/arclength.py", "periodic/bifurcation.py", "periodic/folds.py")


@pytest.mark.parametrize("path", CONTINUATION)
def test_no_positional_reads_of_a_branch_or_fold_vector(path):
    source = (OPTIMAL.parent / path).read_text()
    assert violations(source, VECTORS | {"y", "z", "t", "tangent"}) == []


def test_casadi_only_where_a_symbolic_model_or_solver_is_built():
    users = set()
    for path in OPTIMAL.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names = [node.module or ""]
            if any(n == "casadi" or n.startswith("casadi.") for n in names):
                users.add(path.name)
    assert users <= SYMBOLIC, users - SYMBOLIC


def test_the_gait_layout_keeps_the_vector_order():
    """The named layout reproduces the former positional vector (the NLP's numbers must not
    move): independent reference, the order written out by hand."""
    assert OPTIMAL_PHYSICAL.names == ("m", "b", "c", "alpha", "A_y", "B_y")
    physical = ("m", "b", "c", "alpha", "A_y", "B_y")
    problem = ("T", "tau_max", "v_ref", "turn_rate", "I_r", "rotor_speed_max", "eps_lost", "rho")
    order = physical + problem
    assert GAIT_PARAMETERS.names == order
    v = GAIT_PARAMETERS.pack(**{k: float(i) for i, k in enumerate(order)})
    np.testing.assert_array_equal(v, np.arange(len(order), dtype=float))
    assert GAIT_PARAMETERS.slice("T") == slice(6, 7)
    np.testing.assert_array_equal(GAIT_PARAMETERS.indices("rho"), [13])
