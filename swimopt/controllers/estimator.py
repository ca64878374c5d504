"""Offset-free MPC under model mismatch: an extended Kalman filter of the sleigh's
parameters from the measured state, feeding the MPC's prediction model.

Why the parameters, not integrating disturbances
------------------------------------------------
The velocity equations (7)-(8) are linear in ``b, c/m, m b/alpha, 1/alpha``, four
combinations that fix ``m, b, c, alpha``, and the limit cycle excites all of them (the
rotor torque oscillates at every instant). So with the full state measured, an EKF on
the state augmented by ``(m, b, c, alpha)`` (random walks) identifies the plant in a few
periods, and the MPC then predicts with the plant itself: offset-free in the mean speed
and heading for any constant mismatch of the four, including the 15 slow sleighs of
the 1,000-sleigh Monte Carlo. Integrating disturbances on ``du_x/dt`` and
``domega/dt`` would remove the steady offset too, but not the wrong transient
(gain and damping) of a wrong sleigh, and would need a change of both MPCs' models.

:class:`SleighEKF` is the filter; :class:`EstimatedMPC` wraps an
:class:`~swimopt.controllers.mpc.MPCController` or a
:class:`~swimopt.controllers.realtime.RealTimeMPC` (the controller interface of
:mod:`swimopt.torque`): at each sample it updates the filter with the torque held since
the last one and, after a warm-up, hands the estimate to the controller.
"""

from __future__ import annotations

import math
from functools import lru_cache

import casadi as ca
import numpy as np

from .._symbolic import SLEIGH, ParameterLayout
from .._validation import check_int, check_positive
from ..errors import ConvergenceError, InvalidParameterError, SwimoptError
from ..periodic.tracking import amplitude_for_speed
from ..sleigh.model import parameter_vector
from ..sleigh.params import SleighParams, Slip, require, resolve_slip
from ..torque import PlantState, TorqueCommand
from .mpc import MPCController, _rk4
from .realtime import RealTimeMPC

__all__ = ["EstimatedMPC", "SleighEKF"]

_NAMES = ("m", "b", "c", "alpha")
#: the filter's state: the plant's ``(u_x, omega, x, y, theta)``, then the sleigh's
#: parameters ``(m, b, c, alpha)`` (constant in the model)
EKF_STATE = ParameterLayout((("plant", 5), ("theta", len(_NAMES))))
#: the filter's fixed inputs: the slip (12) and the forcing frequency
EKF_FIXED = ParameterLayout.scalars("A_y", "B_y", "Omega")


@lru_cache(maxsize=8)
def _augmented(n_per: int, substeps: int) -> ca.Function:
    """``(t, x, u, fixed) -> (x_next, dx_next/dx)`` of the RK4 step of the state augmented
    by ``(m, b, c, alpha)`` (constant): ``x`` in :data:`EKF_STATE`, ``fixed`` in
    :data:`EKF_FIXED`."""
    F = _rk4(n_per, substeps, False)
    t, u = ca.SX.sym("t"), ca.SX.sym("u")
    x, fx = EKF_STATE.symbol("x"), EKF_FIXED.symbol("fixed")
    state, fixed = EKF_STATE.unpack(x), EKF_FIXED.unpack(fx)
    theta = dict(zip(_NAMES, ca.vertsplit(state.theta), strict=True))
    # the MPC model's parameters (SLEIGH): the estimated sleigh, the slip, no torque of its
    # own (the held input is u)
    named = {**theta, "A_y": fixed.A_y, "B_y": fixed.B_y, "Omega": fixed.Omega}
    named |= {"A": 0.0, "offset": 0.0}
    model = ca.vertcat(*(named[n] for n in SLEIGH.names))
    x_next = ca.vertcat(F(t, state.plant, u, model), state.theta)
    return ca.Function("ekf_step", [t, x, u, fx], [x_next, ca.jacobian(x_next, x)])


class SleighEKF:
    """Extended Kalman filter of the sleigh's state and parameters ``(m, b, c, alpha)``.

    The model is the MPC's own RK4 step (``substeps`` per sample) with a held torque;
    the measurement is the full state ``(u_x, omega, x, y, theta)``.

    Parameters
    ----------
    params
        The nominal sleigh: the initial estimate.
    slip
        The slip (12), known.
    Omega
        Forcing frequency [rad/time] (sets the RK4 step with ``samples_per_period``).
    samples_per_period
        Samples per forcing period, in [4, 64] (the controller's).
    substeps
        RK4 steps per sample, in [1, 8].
    param_std
        Initial standard deviation of each parameter, relative to its nominal value, > 0
        (0.3: the +-20% spread is about 2/3 sigma).
    param_walk
        Random-walk standard deviation per sample of each parameter, relative, > 0.
    state_std
        Process noise of the state per sample (the RK4 model's error against the plant),
        > 0 [state units].
    measurement_std
        Measurement noise, > 0 [state units].
    """

    def __init__(
        self,
        params: SleighParams,
        *,
        slip: Slip | None = None,
        Omega: float = 1.0,
        samples_per_period: int = 8,
        substeps: int = 2,
        param_std: float = 0.3,
        param_walk: float = 1e-4,
        state_std: float = 1e-4,
        measurement_std: float = 1e-4,
    ) -> None:
        require("params", params, SleighParams)
        self.nominal = params
        self.slip = resolve_slip(slip)
        self.Omega = check_positive("Omega", Omega)
        self.samples_per_period = check_int(
            "samples_per_period", samples_per_period, low=4, high=64
        )
        self.substeps = check_int("substeps", substeps, low=1, high=8)
        self.sample_time = 2 * math.pi / self.Omega / self.samples_per_period
        self._f = _augmented(self.samples_per_period, self.substeps)
        self._fixed = EKF_FIXED.pack(A_y=self.slip.A_y, B_y=self.slip.B_y, Omega=self.Omega)
        theta0 = np.array([params.m, params.b, params.c, params.alpha])
        scale = np.maximum(np.abs(theta0), 1e-3)  # b may be 0
        rel = [check_positive("param_std", param_std), check_positive("param_walk", param_walk)]
        self._P0 = np.diag(np.r_[np.full(5, 1e-6), (rel[0] * scale) ** 2])
        self._Q = np.diag(
            np.r_[np.full(5, check_positive("state_std", state_std) ** 2), (rel[1] * scale) ** 2]
        )
        self._R = np.eye(5) * check_positive("measurement_std", measurement_std) ** 2
        self._theta0 = theta0
        self.reset()

    def reset(self) -> None:
        """Back to the nominal sleigh, before any measurement."""
        self.x: np.ndarray | None = None
        self.P = self._P0.copy()
        self.updates = 0

    @property
    def theta(self) -> np.ndarray:
        """The estimate of ``(m, b, c, alpha)``."""
        return self._theta0.copy() if self.x is None else EKF_STATE.unpack(self.x).theta.copy()

    @property
    def params(self) -> SleighParams:
        """The estimate as a :class:`SleighParams` (each parameter kept within a factor
        of 3 of the nominal one, so a bad transient cannot make the model singular)."""
        lo, hi = self._theta0 / 3, self._theta0 * 3
        m, b, c, alpha = np.clip(self.theta, lo, hi)
        return SleighParams(m=float(m), b=float(b), c=float(c), alpha=float(alpha))

    def update(self, t_prev: float, tau: float, state: PlantState) -> None:
        """Predict from the last sample at ``t_prev`` under the held torque ``tau``
        [torque], then correct with the measured ``state`` (the first call only sets
        the state). The interval must be the sample time."""
        y = np.array([state.u_x, state.omega, state.x, state.y, state.theta])
        if self.x is None:
            self.x = EKF_STATE.pack(plant=y, theta=self._theta0)
            return
        dt = float(state.t) - float(t_prev)
        if not abs(dt - self.sample_time) <= 1e-9 * max(1.0, self.sample_time):
            raise InvalidParameterError("state.t", state.t, f"t_prev + {self.sample_time:.6g}")
        x_pred, Fx = self._f(float(t_prev), self.x, float(tau), self._fixed)
        x_pred, Fx = np.asarray(x_pred).ravel(), np.asarray(Fx)
        P = Fx @ self.P @ Fx.T + self._Q
        plant = EKF_STATE.slice("plant")  # H = [I 0]: the plant block is measured
        S = P[plant, plant] + self._R
        K = np.linalg.solve(S, P[plant, :]).T  # P H' S^-1
        self.x = x_pred + K @ (y - EKF_STATE.unpack(x_pred).plant)
        IKH = np.eye(EKF_STATE.size)
        IKH[:, plant] -= K
        self.P = IKH @ P @ IKH.T + K @ self._R @ K.T  # Joseph form: stays symmetric PSD
        if not (np.all(np.isfinite(self.x)) and np.all(np.isfinite(self.P))):
            # a diverged filter must not reach the controller as a model of NaN
            raise ConvergenceError(
                f"the sleigh EKF diverged at t = {float(state.t):.6g}",
                status="non-finite estimate",
                hint="the plant may be far from a sleigh (e.g. a foil) or its measurements "
                "noisier than measurement_std: raise measurement_std or param_walk, or run "
                "the MPC without the estimator",
            )
        self.updates += 1


class EstimatedMPC:
    """An MPC (:class:`MPCController` or :class:`RealTimeMPC`) predicting with the
    estimate of a :class:`SleighEKF`: offset-free under a constant mismatch of the sleigh.

    Parameters
    ----------
    controller
        The MPC; its sample time and forcing frequency must be the filter's.
    estimator
        The filter.
    warmup_periods
        Periods of estimation before the estimate replaces the nominal model, >= 0.
    adapt_feedforward
        Also move the feedforward amplitude (the torque cost's reference) to the
        speed-tracking amplitude of the estimated sleigh, once per period
        (:func:`~swimopt.periodic.tracking.amplitude_for_speed`, 0.2-0.4 s a call under
        load, so off by default): the cost trades the speed error against the torque's
        deviation from the feedforward, which leaves a small speed offset with the nominal
        amplitude (measured for b and c 20% high on the Fig. 3 turn with the binding
        limit: -0.46%, -0.29% with the adapted one; the limit clips the feedforward, so
        the trade stays).
    filter_state
        Hand the controller the filter's state estimate instead of the measurement (for
        noisy measurements). Measured on the Fig. 3 turn (``tau_max = 1.1 A``, 20 periods
        after the turn) with the marker pipeline's 1 mm noise at 60 fps
        (tests/controllers/test_rti_marker_noise.py, 6 seeds): the real-time MPC on the
        raw measurement ends -1.91 .. +0.93 deg off the target, on the filtered state
        -0.074 .. +0.041 deg.
    """

    def __init__(
        self,
        controller: MPCController | RealTimeMPC,
        estimator: SleighEKF,
        *,
        warmup_periods: int = 2,
        adapt_feedforward: bool = False,
        filter_state: bool = False,
    ) -> None:
        if not isinstance(controller, MPCController | RealTimeMPC):
            raise InvalidParameterError(
                "controller", type(controller).__name__, "an MPCController or a RealTimeMPC"
            )
        require("estimator", estimator, SleighEKF)
        if not math.isclose(controller.sample_time, estimator.sample_time, rel_tol=1e-12):
            raise InvalidParameterError(
                "estimator.samples_per_period",
                estimator.samples_per_period,
                f"the controller's ({controller.samples_per_period}, same Omega)",
            )
        self.controller, self.estimator = controller, estimator
        self.warmup_periods = check_int("warmup_periods", warmup_periods, low=0)
        if not isinstance(adapt_feedforward, bool):
            raise InvalidParameterError("adapt_feedforward", adapt_feedforward, "True or False")
        self.adapt_feedforward = adapt_feedforward
        if not isinstance(filter_state, bool):
            raise InvalidParameterError("filter_state", filter_state, "True or False")
        self.filter_state = filter_state
        self.reset()

    @property
    def Omega(self) -> float:
        return self.controller.Omega

    @property
    def sample_time(self) -> float:
        return self.controller.sample_time

    def reset(self) -> None:
        self.controller.reset()
        self.estimator.reset()
        self._set_model(self.estimator.nominal, self.controller.A)
        self._last: tuple[float, float] | None = None
        self.history: list[np.ndarray] = []  # the estimate (m, b, c, alpha) at each sample

    def _set_model(self, params: SleighParams, feedforward: float | None) -> None:
        c = self.controller
        if isinstance(c, RealTimeMPC):
            c.set_model(params, feedforward=feedforward)
        else:
            # MPCController keeps its model vector as an NLP parameter of every solve
            c._p_model = parameter_vector(params, c.slip, c.Omega)
            if feedforward is not None:
                c._A_ff = feedforward

    def _feedforward(self, params: SleighParams) -> float | None:
        """The speed-tracking amplitude of ``params`` (``None``: keep the current one)."""
        c = self.controller
        try:
            lc = amplitude_for_speed(params, c.v_ref, slip=c.slip, Omega=c.Omega)
        except SwimoptError:
            return None  # e.g. the estimate cannot reach v_ref: keep the last amplitude
        return None if lc.torque is None else float(lc.torque.A)

    def command(self, state: PlantState) -> TorqueCommand:
        est = self.estimator
        if self._last is None:
            est.update(float(state.t), 0.0, state)
        else:
            est.update(self._last[0], self._last[1], state)
        N = self.controller.samples_per_period
        if est.updates >= self.warmup_periods * N:
            params = est.params
            adapt = self.adapt_feedforward and (est.updates - self.warmup_periods * N) % N == 0
            self._set_model(params, self._feedforward(params) if adapt else None)
        if self.filter_state and est.x is not None:
            state = PlantState.from_vector(float(state.t), EKF_STATE.unpack(est.x).plant)
        cmd = self.controller.command(state)
        if cmd.amplitude != 0.0:
            raise InvalidParameterError("command.amplitude", cmd.amplitude, "0 (held torque)")
        self._last = (float(state.t), float(cmd.offset))
        self.history.append(est.theta)
        return cmd
