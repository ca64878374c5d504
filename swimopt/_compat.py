"""Deprecated dict-style reads of results that were dicts until this round.

``FreeSwimRun.period_averages``, ``simulate_gait`` and ``turn_metrics`` returned dicts; they
return frozen dataclasses now. :class:`DictReads` lets ``result["field"]`` still read the
field for one round, with a :class:`DeprecationWarning` that names the attribute to read
instead; a key that is not a field raises :class:`KeyError`, as the dict did.
"""

from __future__ import annotations

import dataclasses
import warnings
from typing import Any

__all__ = ["DictReads"]


class DictReads:
    """Mixin of a dataclass: ``obj["name"]`` reads ``obj.name``, deprecated (one round)."""

    __slots__ = ()

    def __getitem__(self, key: str) -> Any:
        names = {f.name for f in dataclasses.fields(self)}  # type: ignore[arg-type]
        if key not in names:
            raise KeyError(key)
        warnings.warn(
            f'{type(self).__name__}["{key}"] is deprecated (it was a dict): read the '
            f"attribute .{key}",
            DeprecationWarning,
            stacklevel=2,
        )
        return getattr(self, key)
