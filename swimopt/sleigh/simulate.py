"""Direct simulation of the sleigh: compiled fixed-step RK8 by default, or CasADi's CVODES.

The default ``method="rk8"`` marches DOP853's 8th-order formula with a fixed step per
output interval in compiled C, each step checked by DOP853's own error estimate at the
caller's ``rtol, atol`` (:mod:`swimopt.sleigh.compiled`); ``method="cvodes"`` is the
adaptive CVODES integrator (and the fallback when the fixed steps cannot meet tolerances).
Open-loop runs are one march over the whole output grid. Feedback runs step from one
sampling instant of the controller to the next, the controller's command held in between
(see :mod:`swimopt.torque`).
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable, Sequence
from functools import lru_cache
from typing import Any, NamedTuple

import casadi as ca
import numpy as np
from tqdm.auto import tqdm

from .._symbolic import SLEIGH, ParameterLayout
from .._validation import MIN_TOLERANCE as _MIN_TOLERANCE
from .._validation import check_array, check_int, check_positive, check_tolerance
from ..errors import InvalidParameterError, SimulationError
from ..torque import Controller, CosineTorque, OpenLoop, PlantState, TorqueCommand, check_frequency
from . import compiled
from .model import parameter_vector, sleigh_functions
from .params import SleighParams, Slip, require, resolve_slip
from .trajectory import Trajectory

__all__ = ["simulate"]

# The sleigh is not stiff (its time scales m/c, alpha/(m b u_c) and 1/Omega are of one
# order), so CVODES's variable-order Adams method takes about half the steps of BDF.
#: (``disable_internal_warnings``: SUNDIALS' "t + h = t" lines flood stderr before the
#: step limit fails, which is raised as a SimulationError anyway; issue 11's "noise")
CVODES_OPTIONS = {"linear_multistep_method": "adams", "disable_internal_warnings": True}


#: the parameters of one feedback step: its start time and the model's SLEIGH vector
STEP = ParameterLayout((("t_start", 1), ("model", SLEIGH.size)))


@lru_cache(maxsize=32)
def _step_integrator(step: float, n_out: int, rtol: float, atol: float) -> ca.Function:
    """CVODES from ``t_start`` to ``t_start + step`` with ``n_out`` equal output intervals.

    Parameters are in the :data:`STEP` layout.
    """
    f = sleigh_functions().forced
    t = ca.SX.sym("t")
    s = ca.SX.sym("s", 5)
    p = STEP.symbol()
    q = STEP.unpack(p)
    dae = {"x": s, "p": p, "t": t, "ode": f(q.t_start + t, s, q.model)}
    grid = [step * (k + 1) / n_out for k in range(n_out)]
    opts: dict[str, Any] = {
        "abstol": atol,
        "reltol": rtol,
        "max_num_steps": 100000,
        **CVODES_OPTIONS,
    }
    return ca.integrator("sleigh_step", "cvodes", dae, 0.0, grid, opts)


def _as_controller(controller) -> Controller:
    if isinstance(controller, CosineTorque):
        return OpenLoop.from_torque(controller)
    if not isinstance(controller, Controller):  # the runtime-checkable protocol
        raise InvalidParameterError(
            "controller",
            controller,
            "a CosineTorque or an object with the Controller interface (swimopt.torque)",
        )
    return controller


def simulate(
    params: SleighParams,
    controller: Controller | CosineTorque,
    t_final: float,
    *,
    slip: Slip | None = None,
    x0=None,
    points_per_period: int = 64,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    progress: bool = False,
    method: str = "rk8",
) -> Trajectory:
    """Simulate the sleigh, eqs. (7)-(11), under a torque law.

    Parameters
    ----------
    params
        The sleigh.
    controller
        A :class:`~swimopt.sleigh.CosineTorque` (open loop) or any object with the
        controller interface of :mod:`swimopt.torque` (``OpenLoop``,
        ``IntegralHeading``, an MPC).
    t_final
        Duration [time], > 0. Feedback runs end at the first sampling instant at or
        after it.
    slip
        The prescribed slip (12) at the controller's frequency, or ``None``.
    x0
        Initial state ``(u_x, omega, x, y, theta)``; default at rest at the origin.
    points_per_period
        Output samples per forcing period, >= 8 (rounded up to a multiple of the
        controller's samples per period).
    rtol, atol
        Tolerances, in [1e-16, 1e-2]: CVODES's, or, for ``"rk8"``, DOP853's error test
        that every fixed step must pass (else the steps are halved, up to 16 per output
        interval, then CVODES takes over in open loop).
    progress
        Show a progress bar (feedback runs).
    method
        ``"rk8"`` (default): compiled fixed-step 8th-order Dormand-Prince, one step per
        output interval (mean-speed error ~1e-14 at 64 points per period on Fig. 3's
        sleigh); ``"cvodes"``: CasADi's CVODES (Adams).

    Returns
    -------
    Trajectory
        The time series on a uniform grid aligned with the forcing periods.

    Raises
    ------
    InvalidParameterError
        For a bad argument (named).
    SimulationError
        When the integrator fails or the state becomes non-finite.
    """
    require("params", params, SleighParams)
    ctrl = _as_controller(controller)
    slip = resolve_slip(slip)
    t_final = check_positive("t_final", t_final)
    points_per_period = check_int("points_per_period", points_per_period, low=8)
    rtol, atol = _check_tolerance("rtol", rtol), _check_tolerance("atol", atol)
    s0 = _initial_state(x0)
    if method not in METHODS:
        raise InvalidParameterError("method", method, f"one of {METHODS}")
    Omega = check_frequency("controller.Omega", ctrl.Omega)
    period = 2.0 * math.pi / Omega
    _check_samples(t_final, period, points_per_period)

    model_parameters = _model_parameters(params, slip, Omega)

    ctrl.reset()
    wall = _time.perf_counter()
    run = _open_run if ctrl.sample_time is None else _feedback_run
    t, S, commands, cmd_index, n_samples, sub, n_steps, used = run(
        ctrl,
        model_parameters,
        s0,
        t_final=t_final,
        period=period,
        points_per_period=points_per_period,
        rtol=rtol,
        atol=atol,
        progress=progress,
        method=method,
    )
    wall = _time.perf_counter() - wall

    amp = np.array([c.amplitude for c in commands])[cmd_index]
    om = np.array([c.Omega for c in commands])[cmd_index]
    off = np.array([c.offset for c in commands])[cmd_index]
    tau = amp * np.cos(om * t) + off
    return Trajectory(
        t=t,
        u_x=S[:, 0],
        omega=S[:, 1],
        x=S[:, 2],
        y=S[:, 3],
        theta=S[:, 4],
        tau=tau,
        tau_feedback=off,
        u_y=np.asarray(slip.u_y(t, Omega)),
        params=params,
        slip=slip,
        Omega=Omega,
        points_per_period=n_samples * sub,
        stats={
            "wall_time_s": wall,
            "integrator": used,
            "rtol": rtol,
            "atol": atol,
            "feedback_steps": 0 if ctrl.sample_time is None else n_steps,
        },
    )


METHODS = ("rk8", "cvodes")

# the tightest integrator tolerance accepted (shared by every integrator's rtol/atol):
# below it CVODES cannot meet the tolerance in double precision and steps without end
# (atol=1e-300 never returned)
MIN_TOLERANCE = _MIN_TOLERANCE

#: the most output samples of one simulation (t_final / (period / points_per_period));
#: beyond it the arrays alone take gigabytes. Raise it (``swimopt.sleigh.simulate.
#: MAX_SAMPLES = ...``) for a legitimately longer run.
MAX_SAMPLES = 10**7


def _model_parameters(
    params: SleighParams, slip: Slip, Omega: float
) -> Callable[[TorqueCommand], np.ndarray]:
    """``command -> SLEIGH vector``: the sleigh, the slip and the command's forcing."""
    base = parameter_vector(params, slip, Omega)
    i_A, i_Omega, i_offset = (SLEIGH.position(n) for n in ("A", "Omega", "offset"))

    def model_parameters(cmd: TorqueCommand) -> np.ndarray:
        # the slip oscillates at the command's frequency, like the torque. The vector is
        # the base with the command's three fields set: SLEIGH.pack's checks took 16% of a
        # feedback run's time, once per sample (profiled)
        p = base.copy()
        p[i_A], p[i_Omega], p[i_offset] = cmd.amplitude, cmd.Omega, cmd.offset
        return p

    return model_parameters


def _check_tolerance(name: str, value: float) -> float:
    return check_tolerance(name, value, high=1e-2)


def _check_samples(t_final: float, period: float, points_per_period: int) -> None:
    n = t_final / period * points_per_period
    if n > MAX_SAMPLES:
        raise InvalidParameterError(
            "t_final",
            t_final,
            f"<= {MAX_SAMPLES * period / points_per_period:.6g} ({MAX_SAMPLES:g} output samples "
            f"at {points_per_period} per period; raise swimopt.sleigh.simulate.MAX_SAMPLES "
            "for a longer run)",
        )


def _initial_state(x0) -> np.ndarray:
    """``(u_x, omega, x, y, theta)`` at ``t = 0``; at rest at the origin by default."""
    if x0 is None:
        return np.zeros(5)
    s0 = check_array("x0", x0, ndim=1)
    if s0.shape != (5,):
        raise InvalidParameterError("x0", x0, "5 numbers (u_x, omega, x, y, theta)")
    return s0


#: what a run returns: the grid, the states, the commands, which command holds at each
#: output, the samples per period, outputs per sample and samples, the integrator used
_Run = tuple[
    np.ndarray, np.ndarray, Sequence["TorqueCommand | _Held"], np.ndarray, int, int, int, str
]


def _open_run(
    ctrl: Controller,
    model_parameters: Callable[[TorqueCommand], np.ndarray],
    s0: np.ndarray,
    *,
    t_final: float,
    period: float,
    points_per_period: int,
    rtol: float,
    atol: float,
    progress: bool,
    method: str,
) -> _Run:
    """Open loop: one command, one march over the whole output grid (``progress`` unused)."""
    first = ctrl.command(PlantState.from_vector(0.0, s0))
    t, S, used = _open_loop(
        model_parameters(first),
        s0,
        t_final,
        period,
        points_per_period,
        rtol=rtol,
        atol=atol,
        method=method,
    )
    n_steps = max(1, math.ceil(t_final / period - 1e-9))
    return t, S, [first], np.zeros(t.size, dtype=int), 1, points_per_period, n_steps, used


def _feedback_run(
    ctrl: Controller,
    model_parameters: Callable[[TorqueCommand], np.ndarray],
    s0: np.ndarray,
    *,
    t_final: float,
    period: float,
    points_per_period: int,
    rtol: float,
    atol: float,
    progress: bool,
    method: str,
) -> _Run:
    """Step from one sampling instant to the next with the held command; returns the grid,
    the states, the commands, which command holds at each output, the step counts and the
    integrator used."""
    step, n_samples, sub, n_steps = _sample_grid(ctrl, period, points_per_period, t_final)
    if method == "rk8" and _is_integral_heading(ctrl):
        run = _integral_run(
            ctrl, model_parameters, s0, step=step, sub=sub, n_steps=n_steps, rtol=rtol, atol=atol
        )
        if run is not None:
            return *run, n_samples, sub, n_steps, "rk8 (integral law compiled)"
    stepper = _sample_stepper(step, sub, rtol, atol, method)
    S = np.empty((n_steps * sub + 1, 5))
    S[0] = s0
    commands: list[TorqueCommand] = []
    s = s0
    command, append = ctrl.command, commands.append
    for k in tqdm(range(n_steps), desc="simulate", disable=not progress, unit="step"):
        cmd = command(_plant_state(k * step, s))
        append(cmd)
        out = stepper(s, k, model_parameters(cmd))
        if not stepper.finite:
            raise SimulationError("non-finite state", time=k * step, step=k)
        S[k * sub + 1 : (k + 1) * sub + 1] = out
        s = out[-1]
    cmd_index = np.concatenate([[0], np.repeat(np.arange(n_steps), sub)])
    t = step * np.arange(n_steps * sub + 1) / sub
    used = method if method == "cvodes" or stepper.tolerance_met else "rk8 (tolerance not met)"
    return t, S, commands, cmd_index, n_samples, sub, n_steps, used


def _plant_state(t: float, s: np.ndarray) -> PlantState:
    """:meth:`PlantState.from_vector` without its per-field checks: ``t`` and ``s`` are
    finite here (the initial state is validated, every later one checked after its step),
    and the six checks took a third of a generic controller's sample (profiled)."""
    state = object.__new__(PlantState)
    u_x, omega, x, y, theta = s.tolist()
    set_t, set_u, set_w, set_x, set_y, set_theta = _STATE_SETTERS
    set_t(state, float(t))
    set_u(state, u_x)
    set_w(state, omega)
    set_x(state, x)
    set_y(state, y)
    set_theta(state, theta)
    return state


# the slots' own setters (a frozen dataclass refuses setattr; its slots do not)
_STATE_SETTERS = tuple(
    PlantState.__dict__[name].__set__ for name in ("t", "u_x", "omega", "x", "y", "theta")
)


def _sample_grid(
    ctrl: Controller, period: float, points_per_period: int, t_final: float
) -> tuple[float, int, int, int]:
    """The sample time, samples per period, outputs per sample and samples of a run."""
    step = check_positive("controller.sample_time", ctrl.sample_time)
    n_samples = max(1, round(period / step))
    if abs(n_samples * step - period) > 1e-9 * period:
        raise InvalidParameterError(
            "controller.sample_time", step, f"a whole fraction of the period T={period:.6g}"
        )
    sub = max(1, math.ceil(points_per_period / n_samples))
    return step, n_samples, sub, math.ceil(t_final / step - 1e-9)


class _Held(NamedTuple):
    """A held command of the compiled integral law (the fields simulate reads)."""

    amplitude: float
    Omega: float
    offset: float


def _is_integral_heading(ctrl) -> bool:
    # the exact class (read by name: the sleigh does not import the controllers): a subclass
    # may change the law, which the compiled march would silently ignore
    cls = type(ctrl)
    return (cls.__module__, cls.__qualname__) == ("swimopt.controllers.heading", "IntegralHeading")


def _integral_run(  # ctrl: an IntegralHeading (the sleigh does not import the controllers)
    ctrl: Any,
    model_parameters: Callable[[TorqueCommand], np.ndarray],
    s0: np.ndarray,
    *,
    step: float,
    sub: int,
    n_steps: int,
    rtol: float,
    atol: float,
) -> tuple[np.ndarray, np.ndarray, list[_Held], np.ndarray] | None:
    """The integral heading law in compiled code (:func:`compiled.integral_heading`): the
    grid, states, commands and command index of :func:`_feedback_run`, or ``None``."""
    refs = np.asarray(ctrl.schedule(step * np.arange(n_steps)), dtype=float).reshape(-1)
    p = model_parameters(TorqueCommand(ctrl.A, ctrl.Omega, 0.0))
    run = compiled.integral_heading(
        p, s0, refs, sample_time=step, sub=sub, gain=ctrl.K_I * step, rtol=rtol, atol=atol
    )
    if run is None:
        return None
    S, offsets = run
    _check_finite(S, step / sub)
    # the commands as the loop would have made them, without TorqueCommand's validation
    # per sample (30 us each: a second over 1,000 periods)
    commands = [_Held(ctrl.A, ctrl.Omega, o) for o in offsets.tolist()]
    cmd_index = np.concatenate([[0], np.repeat(np.arange(n_steps), sub)])
    return step * np.arange(n_steps * sub + 1) / sub, S, commands, cmd_index


def _sample_stepper(
    step: float, sub: int, rtol: float, atol: float, method: str
) -> compiled.FeedbackStepper | _CvodesStepper:
    """``(s, k, p) -> (sub, 5)`` states over sample ``k`` (from ``t = k step``)."""
    if method == "rk8":
        return compiled.FeedbackStepper(step, sub, rtol, atol)
    return _CvodesStepper(_step_integrator(step, sub, rtol, atol), step)


class _CvodesStepper:
    """CVODES over one sample, with :class:`compiled.FeedbackStepper`'s interface."""

    #: CVODES meets its tolerances or raises (a class, not a function's attribute, for mypy)
    tolerance_met = True
    #: whether the last sample's states were all finite
    finite = True

    def __init__(self, F: ca.Function, step: float) -> None:
        self.F, self.step = F, step

    def __call__(self, s: np.ndarray, k: int, p: np.ndarray) -> np.ndarray:
        step = self.step
        try:
            out = np.asarray(self.F(x0=s, p=STEP.pack(t_start=k * step, model=p))["xf"]).T
        except RuntimeError as exc:
            raise SimulationError(f"CVODES failed: {exc}", time=k * step, step=k) from None
        self.finite = bool(np.isfinite(out).all())
        return out


def _open_loop(
    p: np.ndarray,
    s0: np.ndarray,
    t_final: float,
    period: float,
    n_per: int,
    *,
    rtol: float,
    atol: float,
    method: str,
) -> tuple[np.ndarray, np.ndarray, str]:
    """Open loop over ``t_final``: the output grid (``n_per`` per period), the states and the
    integrator used (the compiled fixed steps, else CVODES)."""
    dt = period / n_per
    n = math.ceil(t_final / dt - 1e-9)
    grid = dt * np.arange(1, n + 1)
    if method == "rk8":
        fixed = compiled.open_loop(p, s0, n, dt, rtol, atol)
        if fixed is not None:
            S, per_interval = fixed
            _check_finite(S, dt)
            used = f"rk8 (fixed step, {per_interval} per output interval)"
            return np.concatenate([[0.0], grid]), S, used
    f = sleigh_functions().forced
    t = ca.SX.sym("t")
    s = ca.SX.sym("s", 5)
    q = SLEIGH.symbol()
    dae = {"x": s, "p": q, "t": t, "ode": f(t, s, q)}
    opts: dict[str, Any] = {
        "abstol": atol,
        "reltol": rtol,
        "max_num_steps": 10**7,
        **CVODES_OPTIONS,
    }
    F = ca.integrator("sleigh_open_loop", "cvodes", dae, 0.0, list(grid), opts)
    try:
        out = np.asarray(F(x0=s0, p=p)["xf"]).T
    except RuntimeError as exc:
        raise SimulationError(f"CVODES failed: {exc}") from None
    S = np.vstack([s0, out])
    _check_finite(S, dt)
    return np.concatenate([[0.0], grid]), S, "cvodes"


def _check_finite(S: np.ndarray, dt: float) -> None:
    bad = ~np.all(np.isfinite(S), axis=1)
    if bad.any():
        raise SimulationError("non-finite state", time=float(dt * np.argmax(bad)))
