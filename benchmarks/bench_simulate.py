"""Benchmark: single trajectories, swimopt.simulate (compiled fixed-step RK8, the default)
against scipy's solve_ivp(DOP853) with an inline right-hand side, at matched accuracy of the
mean speed (18) over the last period.

Open loop: 1,000 forcing periods of Fig. 3's sleigh with slip (0.03, 0.03). Two accuracy
targets, mean-speed errors of 1e-9 and 1e-11 against a reference (DOP853 at rtol 1e-13,
confirmed by CVODES at rtol 1e-12). For each target DOP853 gets the loosest rtol (atol =
rtol/100) reaching it, by bisection in log10(rtol) on the achieved error, and only the last
period as output (257 points: the cheapest output a user could ask for); swimopt runs its
default call (64 outputs per period, rtol 1e-10), whose error is printed. CVODES
(``method="cvodes"``, the former default) is timed alongside.

Feedback: ``--fb-periods`` periods under the integral heading law (19)-(20), 32 samples per
period, against a scipy loop over the samples (one DOP853 solve per sample, the same discrete
law written here), at the loosest ladder rtol whose final state matches swimopt's error
against a tight loop (rtol 1e-13).

Generic feedback (issue 22): controllers ``simulate`` cannot compile, run sample by sample
(``--generic-periods`` periods): a user-written integral law (a plain Python class) and
``TorqueLimit`` around ``IntegralHeading`` (4 sub-samples per sample), each against a scipy
loop calling the same controller and one DOP853 solve of the inline RHS per sample, at the
loosest ladder rtol matching swimopt's final-state error against the loop at rtol 1e-13.
The controller's commands alone (no integration) are timed alongside: the ratio against
the scipy loop cannot exceed the loop's time over theirs.

Timing: ``--repeats`` interleaved rounds (each contender once per round), medians of wall
time; the load average (2 shared cores) is printed with the ratios.

Measured 2026-12-23 (2 shared cores, ``--repeats 5``): error <= 1e-9: swimopt 33.7 ms (error
2.1e-13), DOP853 rtol 1.1e-8 2.14 s, 63.7x (load 2.1); <= 1e-11: 37.2 ms against DOP853 rtol
1e-10 3.59 s, 96.3x (load 2.6); CVODES 9-10x slower than the compiled RK8; feedback: 4.6 ms
against a scipy loop at rtol 1e-12 876 ms, 191.5x (load 2.8). Generic feedback
(``--only generic --repeats 5``, load 5.9-6.1): the user-written law 21.8 ms against 691 ms,
31.7x (its commands alone 10.7 ms); TorqueLimit 166 ms against 1.31 s, 7.9x (its commands
alone 95 ms, 57 % of the run: the controller's own Python capped the ratio at 14x).
After TorqueLimit's fast path (floats and ``math.cos`` in its peak search, commands without
per-sample checks, the integral law's window on floats; the same trajectory), measured
2026-12-23 with ``--only generic --repeats 5``: TorqueLimit 287 ms against 4.89 s, 17.0x
(load 8.3; its commands alone 161 ms, with the benchmark's checked ``PlantState``); again
261 ms against 4.33 s, 16.6x (load 12.7); the user-written law 34.1x and 38.3x in the same
runs. Before the fast path, in this session: 7.4x (543 ms against 4.01 s, load 6.2,
``--repeats 3``). The baseline loop calls the same controller, so it gained too.

Run: python benchmarks/bench_simulate.py [--periods P] [--repeats R] [--fb-periods F]
[--generic-periods G] [--only open|feedback|generic]
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time
from collections import deque

import numpy as np
from scipy.integrate import solve_ivp

from swimopt.controllers import IntegralHeading
from swimopt.controllers.saturation import TorqueLimit
from swimopt.sleigh import CosineTorque, SleighParams, Slip, simulate
from swimopt.torque import PlantState, TorqueCommand

P = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
TORQUE = CosineTorque(A=1.0, Omega=1.0)
SLIP = Slip(A_y=0.03, B_y=0.03)
T = TORQUE.period
K_I, HEADING, SPP = 0.5, 0.3, 32


def inline_rhs(offset: float = 0.0):
    """Eqs. (7)-(12) on Python floats, written here (what a scipy user would write)."""
    m, b, c, alpha = P.m, P.b, P.c, P.alpha
    Ay, By, A, Om = SLIP.A_y, SLIP.B_y, TORQUE.A, TORQUE.Omega
    cos, sin = math.cos, math.sin

    def f(t, s):
        u, w, th = s[0], s[1], s[4]
        st, ct = sin(Om * t), cos(Om * t)
        u_y, du_y = Ay * st + By * ct, Om * (Ay * ct - By * st)
        tr = u_y + b * w
        return [
            b * w * w + w * u_y - c / m * u,
            (A * ct + offset - m * b * w * u - m * b * du_y) / alpha,
            u * cos(th) - tr * sin(th),
            u * sin(th) + tr * cos(th),
            w,
        ]

    return f


def mean_speed_last_period(t, X, Y, theta):
    """(18) over the last period from samples on [t_end - T, t_end]."""
    heading = np.trapezoid(theta, t) / T
    return (X[-1] - X[0]) / T * math.cos(heading) + (Y[-1] - Y[0]) / T * math.sin(heading)


def scipy_open(rtol: float, periods: int) -> float:
    t_end = periods * T
    sol = solve_ivp(
        inline_rhs(),
        (0, t_end),
        np.zeros(5),
        method="DOP853",
        rtol=rtol,
        atol=rtol * 1e-2,
        t_eval=np.linspace(t_end - T, t_end, 257),
    )
    return mean_speed_last_period(sol.t, sol.y[2], sol.y[3], sol.y[4])


def swimopt_open(periods: int, method: str = "rk8", rtol: float = 1e-10) -> float:
    return simulate(P, TORQUE, periods * T, slip=SLIP, method=method, rtol=rtol).mean_speed()


def scipy_feedback(rtol: float, periods: int) -> np.ndarray:
    """A loop over the controller's samples: the discrete law (19), one DOP853 per sample."""
    step = T / SPP
    errors: deque = deque(maxlen=SPP + 1)
    s = np.zeros(5)
    for k in range(periods * SPP):
        errors.append(s[4] - HEADING)
        integral = step * (sum(errors) - 0.5 * (errors[0] + errors[-1])) if len(errors) > 1 else 0
        sol = solve_ivp(
            inline_rhs(-K_I * integral),
            (k * step, (k + 1) * step),
            s,
            method="DOP853",
            rtol=rtol,
            atol=rtol * 1e-2,
        )
        s = sol.y[:, -1]
    return s


def inline_rhs_cmd(A: float, Om: float, offset: float):
    """Eqs. (7)-(12) under a held command ``A cos(Om t) + offset`` (the slip at ``Om``)."""
    m, b, c, alpha = P.m, P.b, P.c, P.alpha
    Ay, By = SLIP.A_y, SLIP.B_y
    cos, sin = math.cos, math.sin

    def f(t, s):
        u, w, th = s[0], s[1], s[4]
        st, ct = sin(Om * t), cos(Om * t)
        u_y, du_y = Ay * st + By * ct, Om * (Ay * ct - By * st)
        tr = u_y + b * w
        return [
            b * w * w + w * u_y - c / m * u,
            (A * ct + offset - m * b * w * u - m * b * du_y) / alpha,
            u * cos(th) - tr * sin(th),
            u * sin(th) + tr * cos(th),
            w,
        ]

    return f


class UserIntegralLaw:
    """The discrete law (19)-(20) as a user writes a controller (the Controller protocol of
    swimopt.torque, plain Python): simulate cannot compile it."""

    def __init__(self) -> None:
        self.Omega, self.sample_time = TORQUE.Omega, T / SPP
        self._errors: deque = deque(maxlen=SPP + 1)

    def reset(self) -> None:
        self._errors.clear()

    def command(self, state: PlantState) -> TorqueCommand:
        e = self._errors
        e.append(state.theta - HEADING)
        integral = self.sample_time * (sum(e) - 0.5 * (e[0] + e[-1])) if len(e) > 1 else 0.0
        return TorqueCommand(TORQUE.A, TORQUE.Omega, -K_I * integral)


def generic_controllers() -> dict:
    """The generic (not compiled) controllers the feedback benchmark runs."""
    return {
        "a user-written integral law (Python class)": UserIntegralLaw,
        "TorqueLimit(IntegralHeading, tau_max=1.1), 4 subdivisions": lambda: TorqueLimit(
            IntegralHeading(TORQUE, K_I=K_I, schedule=HEADING, samples_per_period=SPP), 1.1
        ),
    }


def scipy_loop(ctrl, rtol: float, periods: int) -> np.ndarray:
    """A careful user's loop over the samples: the controller's command, then one DOP853
    solve of the inline RHS over the sample."""
    ctrl.reset()
    step = ctrl.sample_time
    s = np.zeros(5)
    for k in range(round(periods * T / step)):
        cmd = ctrl.command(PlantState.from_vector(k * step, s))
        sol = solve_ivp(
            inline_rhs_cmd(cmd.amplitude, cmd.Omega, cmd.offset),
            (k * step, (k + 1) * step),
            s,
            method="DOP853",
            rtol=rtol,
            atol=rtol * 1e-2,
        )
        s = sol.y[:, -1]
    return s


def commands_alone(ctrl, periods: int) -> None:
    """The controller's own cost: its commands along a fixed state, no integration (the
    floor of any simulation loop that calls it)."""
    ctrl.reset()
    step = ctrl.sample_time
    s = np.array([0.2, 0.1, 0.0, 0.0, 0.05])
    for k in range(round(periods * T / step)):
        ctrl.command(PlantState.from_vector(k * step, s))


def swimopt_loop(ctrl, periods: int) -> np.ndarray:
    tr = simulate(P, ctrl, periods * T, slip=SLIP)
    return np.array([tr.u_x[-1], tr.omega[-1], tr.x[-1], tr.y[-1], tr.theta[-1]])


def feedback_generic(periods: int, repeats: int) -> None:
    for name, make in generic_controllers().items():
        ctrl = make()
        reference = scipy_loop(ctrl, 1e-13, periods)
        scale = np.maximum(np.abs(reference), 1.0)
        err = float(np.max(np.abs(swimopt_loop(ctrl, periods) - reference) / scale))
        print(f"feedback, {name}, {periods} periods: swimopt final-state error {err:.1e}")
        for rtol in (1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12):
            e = float(np.max(np.abs(scipy_loop(ctrl, rtol, periods) - reference) / scale))
            if e <= max(err, 1e-12):
                break
        print(f"scipy loop loosest rtol {rtol:g} (error {e:.1e})")
        ours = f"swimopt.simulate (rk8), {name}"
        med = interleaved(
            {
                ours: lambda c=ctrl: swimopt_loop(c, periods),
                f"scipy loop over samples, DOP853 rtol {rtol:g}": lambda c=ctrl, r=rtol: scipy_loop(
                    c, r, periods
                ),
                "the controller's commands alone (no integration)": lambda c=ctrl: commands_alone(
                    c, periods
                ),
            },
            repeats,
        )
        report(med, ours, f"feedback, {name}")


def swimopt_feedback(periods: int) -> np.ndarray:
    law = IntegralHeading(TORQUE, K_I=K_I, schedule=HEADING, samples_per_period=SPP)
    tr = simulate(P, law, periods * T, slip=SLIP)
    return np.array([tr.u_x[-1], tr.omega[-1], tr.x[-1], tr.y[-1], tr.theta[-1]])


def wall(fn) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def loosest_rtol(error_of, target: float, lo: float, hi: float, iters: int = 7) -> float:
    """Largest rtol in [10^lo, 10^hi] with ``error_of(rtol) <= target`` (bisection in log10)."""
    best = 10**lo
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        if error_of(10**mid) <= target:
            lo, best = mid, 10**mid
        else:
            hi = mid
    return best


def interleaved(contenders: dict, repeats: int) -> dict:
    times: dict[str, list[float]] = {k: [] for k in contenders}
    for _ in range(repeats):
        for name, fn in contenders.items():
            times[name].append(wall(fn))
    return {k: statistics.median(v) for k, v in times.items()}


def report(med: dict, ours: str, label: str) -> None:
    load = os.getloadavg()
    for name, s in med.items():
        print(f"  {name:<40s} {s * 1e3:10.1f} ms (median)")
    for name, s in med.items():
        if name != ours:
            print(f"RATIO {label}: {name} / {ours} = {s / med[ours]:.1f}x")
    print(f"  load average {load[0]:.1f} {load[1]:.1f} {load[2]:.1f} (2 cores)\n")


def open_loop(periods: int, repeats: int) -> None:
    swimopt_open(2)  # compile or load the compiled code once
    reference = scipy_open(1e-13, periods)
    check = swimopt_open(periods, "cvodes", 1e-12)
    ours = swimopt_open(periods)
    print(f"reference mean speed {reference:.14f} (CVODES rtol 1e-12: {check:.14f})")
    print(f"swimopt rk8 default: error {abs(ours - reference):.1e}")
    for target in (1e-9, 1e-11):
        rtol = loosest_rtol(lambda r: abs(scipy_open(r, periods) - reference), target, -13, -6)
        err = abs(scipy_open(rtol, periods) - reference)
        print(f"target {target:.0e}: DOP853 loosest rtol {rtol:.1e} (error {err:.1e})")
        cv_rtol = 1e-8 if target >= 1e-9 else 1e-10
        med = interleaved(
            {
                "swimopt.simulate (rk8, default)": lambda: swimopt_open(periods),
                f"scipy DOP853 inline RHS rtol {rtol:.1e}": lambda r=rtol: scipy_open(r, periods),
                f"swimopt CVODES rtol {cv_rtol:g}": lambda r=cv_rtol: swimopt_open(
                    periods, "cvodes", r
                ),
            },
            repeats,
        )
        report(med, "swimopt.simulate (rk8, default)", f"open loop, error <= {target:.0e}")


def feedback(periods: int, repeats: int) -> None:
    reference = scipy_feedback(1e-13, periods)
    ours = swimopt_feedback(periods)
    scale = np.maximum(np.abs(reference), 1.0)
    err = float(np.max(np.abs(ours - reference) / scale))
    print(f"feedback, {periods} periods x {SPP} samples: swimopt final-state error {err:.1e}")
    rtol = 1e-4
    for rtol in (1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12):
        e = float(np.max(np.abs(scipy_feedback(rtol, periods) - reference) / scale))
        if e <= max(err, 1e-12):
            break
    print(f"scipy loop loosest rtol {rtol:g} (error {e:.1e})")
    med = interleaved(
        {
            "swimopt.simulate (rk8, IntegralHeading)": lambda: swimopt_feedback(periods),
            f"scipy loop over samples, DOP853 rtol {rtol:g}": lambda: scipy_feedback(rtol, periods),
        },
        repeats,
    )
    report(med, "swimopt.simulate (rk8, IntegralHeading)", "feedback")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--periods", type=int, default=1000)
    ap.add_argument("--fb-periods", type=int, default=50)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--generic-periods", type=int, default=20)
    ap.add_argument("--only", choices=["open", "feedback", "generic"], default=None)
    a = ap.parse_args()
    if a.only in (None, "open"):
        open_loop(a.periods, a.repeats)
    if a.only in (None, "feedback"):
        feedback(a.fb_periods, a.repeats)
    if a.only in (None, "generic"):
        feedback_generic(a.generic_periods, a.repeats)
