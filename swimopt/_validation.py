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
from pathlib import Path

import numpy as np

from .errors import AccuracyError, AccuracyWarning, InvalidParameterError

__all__ = [
    "ACCURACY_MODES",
    "MAX_EVALUATION_POINTS",
    "MAX_TIME",
    "MIN_TOLERANCE",
    "check_accuracy",
    "check_array",
    "check_bool",
    "check_choice",
    "check_complex_array",
    "check_file_name",
    "check_int",
    "check_magnitude",
    "check_nonnegative",
    "check_positive",
    "check_real",
    "check_sequence",
    "check_size",
    "check_times",
    "check_tolerance",
    "enforce_accuracy",
    "make_folder",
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
    if type(value) is float:  # the common case, without the ABC checks (several per sample)
        x = value
    elif isinstance(value, bool) or not isinstance(value, Real | np.floating | np.integer):
        raise InvalidParameterError(name, value, "a real number")
    else:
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


#: the smallest integrator tolerance (rtol or atol) accepted: below it the steps a
#: tolerance asks for are under the rounding of the state (1e-300 made CVODES step for a
#: minute before it failed, NaN made DOP853 loop without end)
MIN_TOLERANCE = 1e-16

#: the largest time (or phase) ``|t|`` an evaluation takes: beyond it the phase
#: ``Omega t`` has lost its digits (its ulp at 1e12 is 1.2e-4 rad) and near 1e308 the
#: harmonics' phases overflowed to NaN. Raise it (``swimopt._validation.MAX_TIME = ...``).
MAX_TIME = 1e12

#: the most time points an evaluation (``u_x(t)``, ``state(t)``, ``ode_residual(n)``)
#: takes at once: 1e7 points are 80 MB a column; raise it
#: (``swimopt._validation.MAX_EVALUATION_POINTS = ...``) for more
MAX_EVALUATION_POINTS = 10_000_000


def check_array(
    name: str,
    value: object,
    *,
    ndim: int | None = None,
    min_length: int = 0,
    max_size: int | None = None,
) -> np.ndarray:
    """Return ``value`` as a finite real float array, or raise.

    Complex values are refused (``np.asarray(z, float)`` would drop the imaginary part
    with only a warning), as are text, ``None`` and ragged nestings; ``max_size`` bounds
    the number of entries.
    """
    if value is None or isinstance(value, str | bytes):
        raise InvalidParameterError(name, value, "an array of real numbers")
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError, OverflowError):
        raise InvalidParameterError(name, _shown(value), "an array of real numbers") from None
    if np.iscomplexobj(raw):
        raise InvalidParameterError(
            name, "a complex array", "real numbers (the imaginary part would be lost)"
        )
    if raw.dtype.kind == "O":  # e.g. a list of Python ints beyond int64, or of objects
        try:
            raw = raw.astype(float)
        except (TypeError, ValueError, OverflowError):
            raise InvalidParameterError(name, _shown(value), "an array of real numbers") from None
    if raw.dtype.kind not in "biuf":
        raise InvalidParameterError(name, _shown(value), "an array of real numbers")
    arr = raw.astype(float)
    if max_size is not None and arr.size > max_size:
        raise InvalidParameterError(
            name, f"array of {arr.size} entries", f"at most {max_size} entries"
        )
    if ndim is not None and arr.ndim != ndim:
        raise InvalidParameterError(name, f"array of shape {arr.shape}", f"{ndim}-dimensional")
    if arr.size < min_length or (arr.ndim >= 1 and arr.shape[0] < min_length):
        raise InvalidParameterError(
            name, f"array of shape {arr.shape}", f"at least {min_length} entries long"
        )
    if not np.all(np.isfinite(arr)):
        raise InvalidParameterError(name, "array with NaN or inf", "finite everywhere")
    return arr


def check_complex_array(name: str, value: object) -> np.ndarray:
    """Return ``value`` as a complex array (real numbers accepted) with finite or NaN
    entries (NaN marks a missing value), or raise; text, ``None`` and objects are refused."""
    if value is None or isinstance(value, str | bytes):
        raise InvalidParameterError(name, value, "an array of (complex) numbers")
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError):
        raise InvalidParameterError(name, _shown(value), "an array of numbers") from None
    if raw.dtype.kind not in "biufc":
        raise InvalidParameterError(name, _shown(value), "an array of (complex) numbers")
    arr = raw.astype(complex)
    if np.any(np.isinf(arr)):
        raise InvalidParameterError(name, "array with inf", "finite or NaN entries")
    return arr


def check_sequence(name: str, value: object, *, max_length: int | None = None) -> list:
    """Return ``value`` as a list if it is a list, tuple or other non-text sequence (at
    most ``max_length`` long), else raise (``None`` gave a TypeError, a string was read
    as a sequence of characters)."""
    if isinstance(value, str | bytes | dict) or not hasattr(value, "__len__"):
        raise InvalidParameterError(name, _shown(value), "a list or tuple")
    try:
        items = list(value)  # type: ignore[call-overload]
    except TypeError:
        raise InvalidParameterError(name, _shown(value), "a list or tuple") from None
    if max_length is not None and len(items) > max_length:
        raise InvalidParameterError(
            name, f"{len(items)} items", f"a list of at most {max_length} items"
        )
    return items


def _shown(value: object) -> object:
    """``value`` for an error message: long texts and containers cut short."""
    text = repr(value)
    return value if len(text) <= 60 else text[:60] + "..."


def check_times(name: str, value: object) -> np.ndarray:
    """Times (or phases) to evaluate at: a finite real number or 1-d array with ``|t| <=
    MAX_TIME``, as a 1-d float array of at most :data:`MAX_EVALUATION_POINTS` entries, or
    raise (``t = nan`` gave a NaN or an IndexError before, ``t = 9e307`` a NaN)."""
    arr = np.atleast_1d(check_array(name, value, max_size=MAX_EVALUATION_POINTS))
    if arr.ndim != 1:
        raise InvalidParameterError(name, f"array of shape {arr.shape}", "a number or 1-d array")
    if arr.size and np.max(np.abs(arr)) > MAX_TIME:
        raise InvalidParameterError(
            name,
            float(np.max(np.abs(arr))),
            f"|t| <= {MAX_TIME:g} (raise swimopt._validation.MAX_TIME for more)",
        )
    return arr


def check_tolerance(name: str, value: object, *, high: float = 1e-3) -> float:
    """An integrator tolerance in ``[MIN_TOLERANCE, high]``, or raise (NaN and
    negative values included: ``rtol = nan`` made DOP853 loop without end)."""
    x = check_real(name, value)
    if not MIN_TOLERANCE <= x <= high:
        raise InvalidParameterError(
            name, value, f"in [{MIN_TOLERANCE:g}, {high:g}] (MIN_TOLERANCE: double precision)"
        )
    return x


def check_size(name: str, value: object, *, low: int, high: int, setting: str) -> int:
    """An int in ``[low, high]`` where ``high`` is the current value of the module
    constant ``setting`` (named in the error, so that a user can raise it), or raise."""
    n = check_int(name, value)
    if not low <= n <= high:
        raise InvalidParameterError(name, value, f"in [{low}, {high}] (raise {setting} for more)")
    return n


def check_magnitude(name: str, value: object, *, limit: float, setting: str) -> float:
    """A finite float with ``|value| <= limit``, ``limit`` the current value of the
    module constant ``setting`` (named in the error), or raise."""
    x = check_real(name, value)
    if abs(x) > limit:
        raise InvalidParameterError(
            name, value, f"in [-{limit:g}, {limit:g}] (raise {setting} for more)"
        )
    return x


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


def make_folder(name: str, directory: object) -> Path:
    """The folder ``directory`` (made with its parents if missing), or
    :class:`InvalidParameterError` naming ``name``: not a path, a file in the way
    (``/dev/null`` gave a FileExistsError) or a folder that cannot be made."""
    if not isinstance(directory, str | Path) or not str(directory):
        raise InvalidParameterError(name, directory, "a folder path (str or pathlib.Path)")
    d = Path(directory)
    try:
        d.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise InvalidParameterError(name, str(d), "a folder (a file is in the way)") from None
    except OSError as exc:
        raise InvalidParameterError(
            name, str(d), f"a folder that can be made ({exc.strerror})"
        ) from None
    return d
