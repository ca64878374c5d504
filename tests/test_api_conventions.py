"""The argument convention of the public API, checked over every callable in ``swimopt.__all__``.

* the solver tolerance is ``tol`` (integrators ``rtol``/``atol``): no parameter ``tolerance``;
* a callable taking ``**kwargs`` rejects an unknown keyword (``InvalidParameterError`` or
  ``TypeError``), so a misspelt option never passes silently;
* ``slip`` is keyword-only wherever an entry point takes it;
* where the solver chooses the amplitude, the frequency is the keyword ``Omega``.
"""

from __future__ import annotations

import inspect

import numpy as np
import pytest

import swimopt
from swimopt import CosineTorque, InvalidParameterError, SleighParams
from swimopt.controllers import HeadingSchedule

#: names still carrying ``tolerance`` in other owners' areas (the foil's stepping loop is
#: being rewritten on its own branch): strict xfail, so the entry fails once renamed
PENDING_TOLERANCE: set[str] = set()


def _public_callables():
    out = []
    for name in sorted(swimopt.__all__):
        try:
            obj = getattr(swimopt, name)
        except AttributeError:  # a stale __all__ entry: the export test (app layer) reports it
            continue
        if not callable(obj) or (inspect.isclass(obj) and issubclass(obj, BaseException)):
            continue
        target = obj.__init__ if inspect.isclass(obj) else obj
        try:
            sig = inspect.signature(target)
        except (TypeError, ValueError):
            continue
        out.append((name, obj, sig))
    return out


CALLABLES = _public_callables()


@pytest.mark.parametrize(
    "name,sig",
    [
        pytest.param(
            n,
            s,
            marks=pytest.mark.xfail(strict=True, reason="owned by the foil branch")
            if n in PENDING_TOLERANCE
            else (),
            id=n,
        )
        for n, _, s in CALLABLES
    ],
)
def test_no_parameter_named_tolerance(name, sig):
    assert "tolerance" not in sig.parameters, f"{name}: use tol (solvers) or rtol/atol"


def test_slip_is_keyword_only_in_entry_points():
    for name, obj, sig in CALLABLES:
        p = sig.parameters.get("slip")
        is_result = inspect.isclass(obj) and hasattr(obj, "__dataclass_fields__")
        if p is None or is_result:  # result records store the slip as a field
            continue
        assert p.kind is p.KEYWORD_ONLY, f"{name}: slip must be keyword-only"


@pytest.mark.parametrize("name", ["amplitude_for_speed", "peak_speed", "design_turn"])
def test_frequency_is_keyword_where_the_solver_chooses_the_amplitude(name):
    p = inspect.signature(getattr(swimopt, name)).parameters["Omega"]
    assert p.kind is p.KEYWORD_ONLY


# arguments that let each **kwargs-taking callable get past its required parameters
_SLEIGH = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
_REQUIRED = {
    "design_turn": lambda f, **kw: f(_SLEIGH, 0.2, HeadingSchedule.constant(0.0), Omega=1.0, **kw),
    "turn_foil": lambda f, **kw: f(
        None, _SLEIGH, 0.2, 1.0, t_turn=1.0, t_final=2.0, method="mpc", **kw
    ),
    "default_swimmer": lambda f, **kw: f(**kw),
    "MPCController": lambda f, **kw: f(_SLEIGH, CosineTorque(A=1.0, Omega=1.0), v_ref=0.2, **kw),
    "RealTimeMPC": lambda f, **kw: f(_SLEIGH, CosineTorque(A=1.0, Omega=1.0), v_ref=0.2, **kw),
    "integral_gain": lambda f, **kw: f(swimopt.amplitude_for_speed(_SLEIGH, 0.2, Omega=1.0), **kw),
    "turn_robustness": lambda f, **kw: f(_SLEIGH, 0.2, Omega=1.0, **kw),
    "identify_steering": lambda f, **kw: f(
        _SLEIGH, swimopt.CosineTorque(A=1.0, Omega=1.0), offset=0.1, t_on=0.0, t_final=30.0, **kw
    ),
    "robust_integral_gain": lambda f, **kw: f(None, [], **kw),
    "fit_limit_cycle": lambda f, **kw: f(*np.zeros((3, 64)), 1.0, **kw),
    "swim_from_rest": lambda f, **kw: f(None, CosineTorque(A=1.0, Omega=1.0), **kw),
    "identify_foil": lambda f, **kw: f(None, CosineTorque(A=1.0, Omega=1.0), **kw),
    "leave_one_out_grid": lambda f, **kw: f(_SLEIGH, **kw),
    "leave_one_out": lambda f, **kw: f([], **kw),
    "identify_surrogate": lambda f, **kw: f(None, **kw),
    "simulate_free": lambda f, **kw: f(None, None, 1.0, **kw),
    "continuation": lambda f, **kw: f(
        _SLEIGH, CosineTorque(A=1.0, Omega=1.0), "A", (0.5, 2.0), **kw
    ),
    "periodic_orbit": lambda f, **kw: f(_SLEIGH, CosineTorque(A=1.0, Omega=1.0), **kw),
    "stability_map": lambda f, **kw: f(_SLEIGH, [1.0], [1.0], progress=False, **kw),
    "harmonic_balance": lambda f, **kw: f(_SLEIGH, CosineTorque(A=1.0, Omega=1.0), **kw),
    "harmonic_balance_grid": lambda f, **kw: f(_SLEIGH, [1.0], [1.0], **kw),
}


def _var_keyword_callables():
    return [
        (n, o)
        for n, o, s in CALLABLES
        if any(p.kind is p.VAR_KEYWORD for p in s.parameters.values())
    ]


def test_the_var_keyword_list_is_known():
    """A new ``**kwargs`` entry point must be added to ``_REQUIRED`` (and so be checked)."""
    found = {n for n, _ in _var_keyword_callables()}
    generic = {"Controller"}  # the Protocol's generated __init__
    assert found - generic <= set(_REQUIRED), sorted(found - generic - set(_REQUIRED))


@pytest.mark.parametrize("name", sorted(_REQUIRED))
def test_var_keyword_callables_reject_unknown_keywords(name):
    f = getattr(swimopt, name)
    with pytest.raises((InvalidParameterError, TypeError)):
        _REQUIRED[name](f, no_such_option_xyz=1)


def test_torque_is_a_cosine_torque_in_the_feedback_laws():
    law = swimopt.IntegralHeading(CosineTorque(A=1.0, Omega=1.0), K_I=0.0)
    assert law.torque == CosineTorque(A=1.0, Omega=1.0)
    mpc_sig = inspect.signature(swimopt.MPCController.__init__).parameters
    assert "torque" in mpc_sig and "A" not in mpc_sig and "Omega" not in mpc_sig
