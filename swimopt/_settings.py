"""How a method's settings object meets its library call (issue 20: one frozen, validated
settings dataclass per method).

Every method of swimopt (a gait, a turn, an MPC, a harmonic balance, ...) has one settings
dataclass, frozen and validated once in its constructor, whose fields are the keys of the
method's table in a problem file. Its library call takes the physical inputs and the settings
object; the fields may also be given as keywords (the *shorthand*), so that

>>> optimize_gait(params, Omega=1.0, settings=GaitSettings(tau_max=2.0))  # doctest: +SKIP
>>> optimize_gait(params, Omega=1.0, tau_max=2.0)  # the same call          # doctest: +SKIP

are one call. :func:`resolve_settings` is that rule, in one place.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any, TypeVar

from .errors import InvalidParameterError

__all__ = ["resolve_settings", "settings_fields"]

S = TypeVar("S")


def settings_fields(cls: type) -> tuple[str, ...]:
    """The field names of the settings dataclass ``cls`` (the keys of its table)."""
    return tuple(f.name for f in dataclasses.fields(cls))


def resolve_settings(
    cls: type[S],
    settings: S | None,
    shorthand: Mapping[str, Any],
    *,
    caller: str,
) -> S:
    """The settings a call runs with: ``settings`` (or ``cls``'s defaults) with the
    ``shorthand`` keywords replacing their fields.

    Parameters
    ----------
    cls
        The method's settings dataclass.
    settings
        The object the caller passed, or None.
    shorthand
        Field name -> value, given as keywords of the call.
    caller
        The public function's name, for the messages.

    Returns
    -------
    S
        A validated instance of ``cls`` (its constructor validates; ``dataclasses.replace``
        runs it again on the replaced fields).

    Raises
    ------
    TypeError
        For a keyword that is not a field of ``cls`` (as Python does for an unknown keyword),
        naming the allowed ones.
    InvalidParameterError
        If ``settings`` is not a ``cls``, or for a bad value (raised by ``cls``).
    """
    allowed = settings_fields(cls)
    unknown = sorted(set(shorthand) - set(allowed))
    if unknown:
        raise TypeError(
            f"{caller}() got an unexpected keyword argument {unknown[0]!r} "
            f"(the fields of {cls.__name__}: {', '.join(allowed)})"
        )
    if settings is None:
        return cls(**shorthand)
    if not isinstance(settings, cls):
        raise InvalidParameterError(
            "settings", type(settings).__name__, f"a {cls.__name__} (or None)"
        )
    return dataclasses.replace(settings, **shorthand) if shorthand else settings  # type: ignore[type-var]
