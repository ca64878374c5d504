"""Small input checks shared by all public entry points.

Each returns the value converted to the expected type, or raises
:class:`~swimopt.errors.InvalidParameterError` naming the parameter, the value and
the allowed range. ``bool`` is rejected where a number is expected: ``True`` is an
``int`` in Python, but nobody means a mass of ``True``.
"""

from __future__ import annotations

import math
import re
from numbers import Integral, Real

import numpy as np

from .errors import InvalidParameterError

__all__ = [
    "check_array",
    "check_file_name",
    "check_int",
    "check_nonnegative",
    "check_positive",
    "check_real",
]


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
