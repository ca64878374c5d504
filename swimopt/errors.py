"""The exception hierarchy of swimopt.

Every error raised on purpose by swimopt derives from :class:`SwimoptError`, so a
study script can catch all of them at once, while each subclass also derives from
the matching built-in (``ValueError``, ``RuntimeError``) so generic handlers work.
"""

from __future__ import annotations

import os
from typing import Any

__all__ = [
    "AccuracyError",
    "AccuracyWarning",
    "ConvergenceError",
    "IdentificationError",
    "InfeasibleTargetError",
    "InvalidParameterError",
    "NotPeriodicWarning",
    "ProblemFileError",
    "SimulationError",
    "SwimoptError",
    "TargetShortfallWarning",
]


class SwimoptError(Exception):
    """Base class of all swimopt errors."""


class InvalidParameterError(SwimoptError, ValueError):
    """A parameter has a bad value or type.

    Parameters
    ----------
    name
        The parameter's name as the user wrote it (``"m"``, ``"slip.A_y"``).
    value
        The offending value.
    allowed
        A human-readable description of the allowed range (``"> 0"``, ``"finite"``).
    """

    def __init__(self, name: str, value: Any, allowed: str) -> None:
        self.name = name
        self.value = value
        self.allowed = allowed
        super().__init__(f"invalid {name}={value!r}: must be {allowed}")


class ConvergenceError(SwimoptError, RuntimeError):
    """A solver failed to converge.

    Parameters
    ----------
    message
        What was being solved.
    status
        The solver's own status string (for IPOPT, ``return_status``).
    hint
        What the user can try.
    stats
        The solver's statistics, if any.
    """

    def __init__(
        self, message: str, *, status: str, hint: str = "", stats: dict | None = None
    ) -> None:
        self.status = status
        self.hint = hint
        self.stats = stats or {}
        text = f"{message} (solver status: {status})"
        if hint:
            text += f". Hint: {hint}"
        super().__init__(text)


class InfeasibleTargetError(SwimoptError, ValueError):
    """A target the model cannot reach.

    Parameters
    ----------
    message
        What was asked.
    reachable
        The reachable range ``(low, high)`` of the targeted quantity.
    """

    def __init__(self, message: str, *, reachable: tuple[float, float]) -> None:
        self.reachable = reachable
        super().__init__(
            f"{message}; the reachable range is [{reachable[0]:.6g}, {reachable[1]:.6g}]"
        )


class ProblemFileError(SwimoptError, ValueError):
    """A problem file is malformed.

    Parameters
    ----------
    path
        The file.
    key
        The dotted key at fault (``"sleigh.m"``), or ``""`` for the whole file.
    message
        What is wrong.
    """

    def __init__(self, path: str | os.PathLike[str], key: str, message: str) -> None:
        self.path = str(path)
        self.key = key
        where = f"{self.path}: key '{key}'" if key else self.path
        super().__init__(f"{where}: {message}")


class SimulationError(SwimoptError, RuntimeError):
    """A time integration failed or produced a non-finite state.

    Parameters
    ----------
    message
        What happened.
    time
        The simulated time at which it happened.
    step
        The step index, where the integrator has steps.
    """

    def __init__(self, message: str, *, time: float | None = None, step: int | None = None):
        self.time = time
        self.step = step
        where = []
        if step is not None:
            where.append(f"step {step}")
        if time is not None:
            where.append(f"t={time:.6g}")
        super().__init__(message + (f" (at {', '.join(where)})" if where else ""))


class AccuracyError(SwimoptError, ArithmeticError):
    """A result's own accuracy estimate is worse than its stated tolerance.

    Raised (with ``accuracy="raise"``) instead of returning an answer that looks
    converged but is not a good approximation, e.g. a harmonic balance whose ansatz
    is far from solving the equations of motion (the solver converged, the ansatz
    is wrong).

    Parameters
    ----------
    message
        What was computed.
    estimate
        The accuracy estimate (what was measured).
    tolerance
        The tolerance it exceeds.
    hint
        What the user can try.
    """

    def __init__(self, message: str, *, estimate: float, tolerance: float, hint: str = "") -> None:
        self.estimate = estimate
        self.tolerance = tolerance
        self.hint = hint
        text = f"{message}: accuracy estimate {estimate:.3g} above tolerance {tolerance:.3g}"
        if hint:
            text += f". Hint: {hint}"
        super().__init__(text)


class AccuracyWarning(UserWarning):
    """A result's accuracy estimate is worse than its stated tolerance (``accuracy="warn"``)."""


class NotPeriodicWarning(AccuracyWarning):
    """A record fitted as a limit cycle has not reached it yet: the single-period fits
    still move (a transient), so the fitted harmonics are off the periodic state's by more
    than the tolerance (``stats["transient_error"]`` of
    :func:`~swimopt.identify.fit_limit_cycle`)."""


class TargetShortfallWarning(AccuracyWarning):
    """A closed loop settled away from its target (e.g. an MPC whose torque bound cannot
    reach the reference speed): the reached and target values are in the message and in
    the result's ``stats``."""


class IdentificationError(SwimoptError, RuntimeError):
    """An identification produced a degenerate or non-finite model.

    Parameters
    ----------
    message
        What went wrong.
    hint
        What the user can check.
    """

    def __init__(self, message: str, *, hint: str = "") -> None:
        self.hint = hint
        super().__init__(message + (f". Hint: {hint}" if hint else ""))
