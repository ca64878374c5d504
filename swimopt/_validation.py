"""Small input checks shared by all public entry points.

Each returns the value converted to the expected type, or raises
:class:`~swimopt.errors.InvalidParameterError` naming the parameter, the value and
the allowed range. ``bool`` is rejected where a number is expected: ``True`` is an
``int`` in Python, but nobody means a mass of ``True``.
"""

from __future__ import annotations

import math
import re
import warnings
from numbers import Integral, Real

import numpy as np

from .errors import AccuracyError, AccuracyWarning, InvalidParameterError

__all__ = [
    "ACCURACY_MODES",
    "check_accuracy",
    "check_array",
    "check_bool",
    "check_choice",
    "check_file_name",
    "check_int",
    "check_nonnegative",
    "check_positive",
    "check_real",
    "enforce_accuracy",
    "read_text",
]

#: the values of every ``accuracy=`` keyword: what to do with a result whose own
#: accuracy estimate exceeds its tolerance
ACCURACY_MODES = ("raise", "warn", "ignore")


def check_real(
    name: str,
    value: object,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
) -> float:
    """Return ``value`` as a finite float within the given bounds, or raise."""
    if isinstance(value, bool) or not isinstance(value, Real | np.floating | np.integer):
        raise InvalidParameterError(name, value, "a real number")
    x = float(value)
    if not math.isfinite(x):
        raise InvalidParameterError(name, value, "finite")
    if low is not None and (x < low or (low_open and x == low)):
        raise InvalidParameterError(name, value, _range_text(low, high, low_open, high_open))
    if high is not None and (x > high or (high_open and x == high)):
        raise InvalidParameterError(name, value, _range_text(low, high, low_open, high_open))
    return x


def check_positive(name: str, value: object) -> float:
    """Return ``value`` as a finite float ``> 0``, or raise."""
    return check_real(name, value, low=0.0, low_open=True)


def check_nonnegative(name: str, value: object) -> float:
    """Return ``value`` as a finite float ``>= 0``, or raise."""
    return check_real(name, value, low=0.0)


def check_int(name: str, value: object, *, low: int | None = None, high: int | None = None) -> int:
    """Return ``value`` as an int within ``[low, high]``, or raise."""
    if isinstance(value, bool) or not isinstance(value, Integral):
        raise InvalidParameterError(name, value, "an integer")
    n = int(value)
    if (low is not None and n < low) or (high is not None and n > high):
        raise InvalidParameterError(name, value, _range_text(low, high, False, False))
    return n


def check_array(
    name: str, value: object, *, ndim: int | None = None, min_length: int = 0
) -> np.ndarray:
    """Return ``value`` as a finite float array, or raise."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameterError(name, value, "an array of real numbers") from None
    if ndim is not None and arr.ndim != ndim:
        raise InvalidParameterError(name, f"array of shape {arr.shape}", f"{ndim}-dimensional")
    if arr.size < min_length or (arr.ndim >= 1 and arr.shape[0] < min_length):
        raise InvalidParameterError(
            name, f"array of shape {arr.shape}", f"at least {min_length} entries long"
        )
    if not np.all(np.isfinite(arr)):
        raise InvalidParameterError(name, "array with NaN or inf", "finite everywhere")
    return arr


def check_bool(name: str, value: object) -> bool:
    """Return ``value`` if it is a ``bool`` (or ``numpy.bool_``), else raise.

    Strings (``"false"`` is truthy), ``None`` and numbers are rejected: an option
    that silently reads ``"no"`` as ``True`` is a wrong answer waiting to happen.
    """
    if not isinstance(value, bool | np.bool_):
        raise InvalidParameterError(name, value, "True or False")
    return bool(value)


def check_choice(name: str, value: object, choices: tuple[str, ...]) -> str:
    """Return ``value`` if it is one of the strings ``choices``, else raise."""
    if not isinstance(value, str) or value not in choices:
        raise InvalidParameterError(name, value, "one of " + ", ".join(repr(c) for c in choices))
    return value


def check_accuracy(
    accuracy: object, max_residual: object, *, name: str = "max_residual"
) -> tuple[str, float]:
    """Validate an ``accuracy=`` mode and its tolerance (> 0), the keyword ``name``."""
    mode = check_choice("accuracy", accuracy, ACCURACY_MODES)
    return mode, check_positive(name, max_residual)


def enforce_accuracy(
    what: str,
    estimate: float,
    tolerance: float,
    mode: str,
    *,
    hint: str = "",
    warning: type[AccuracyWarning] = AccuracyWarning,
) -> None:
    """Apply an accuracy contract: raise :class:`AccuracyError`, warn ``warning`` (an
    :class:`AccuracyWarning` or a subclass naming the event), or do nothing, when
    ``estimate`` exceeds ``tolerance`` (a non-finite estimate always counts as exceeding
    it)."""
    if mode == "ignore" or (math.isfinite(estimate) and estimate <= tolerance):
        return
    if mode == "raise":
        raise AccuracyError(what, estimate=estimate, tolerance=tolerance, hint=hint)
    text = f"{what}: accuracy estimate {estimate:.3g} above tolerance {tolerance:.3g}"
    warnings.warn(text + (f". Hint: {hint}" if hint else ""), warning, stacklevel=3)


def read_text(name: str, path) -> str:
    """The UTF-8 text of the file ``path``, or :class:`InvalidParameterError` naming
    ``name``, the file and the line of the first undecodable byte (never a
    ``UnicodeDecodeError`` traceback)."""
    data = path.read_bytes()
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise InvalidParameterError(
            name,
            str(path),
            f"a UTF-8 text file (byte 0x{data[exc.start]:02x} on line {line} is not UTF-8)",
        ) from None
    if "\x00" in text:
        line = text[: text.index("\x00")].count("\n") + 1
        raise InvalidParameterError(name, str(path), f"a text file (NUL byte on line {line})")
    return text


def _range_text(low, high, low_open, high_open) -> str:
    if low is not None and high is not None:
        return f"in {'(' if low_open else '['}{low}, {high}{')' if high_open else ']'}"
    if low is not None:
        return f"{'>' if low_open else '>='} {low}"
    if high is not None:
        return f"{'<' if high_open else '<='} {high}"
    return "valid"


_FILE_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.+-]{0,99}")


def check_file_name(name: str, value: object) -> str:
    """Return ``value`` if it is a plain file name, one path component that stays in its
    folder: letters, digits, ``_ . + -``, at most 100 characters, not starting with a dot
    (so no ``..``, no separators, no absolute path); else raise."""
    if not isinstance(value, str) or not _FILE_NAME.fullmatch(value):
        shown = value if not isinstance(value, str) or len(value) <= 60 else value[:60] + "..."
        raise InvalidParameterError(
            name, shown, "a plain file name: letters, digits, _ . + -, no path, <= 100 chars"
        )
    return value
