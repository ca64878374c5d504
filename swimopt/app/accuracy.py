"""How the app layer surfaces the accuracy contract: every
:class:`~swimopt.errors.AccuracyWarning` raised while a run computes is caught, kept in
the run's summary (``summary["accuracy_warnings"]``, also in ``result.json`` so that a
resumed run reports it again) and turned by the command line into exit code 3 with one
line per warning on stderr. Other warnings pass through unchanged."""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from contextlib import contextmanager

from ..errors import AccuracyWarning

__all__ = ["ACCURACY_KEY", "MAX_KEPT", "capture_accuracy_warnings"]

#: the summary key that lists a run's accuracy warnings
ACCURACY_KEY = "accuracy_warnings"
#: at most this many distinct warnings are kept (a sweep may warn at every point)
MAX_KEPT = 20


@contextmanager
def capture_accuracy_warnings() -> Iterator[list[str]]:
    """Collect the distinct messages of the :class:`AccuracyWarning` s raised inside
    the block (at most :data:`MAX_KEPT`, then a count of the rest); every other warning
    is shown as it would have been."""
    kept: list[str] = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", AccuracyWarning)
        try:
            yield kept
        finally:
            others = []
            extra = 0
            for w in caught:
                if not issubclass(w.category, AccuracyWarning):
                    others.append(w)
                    continue
                text = str(w.message)
                if text in kept:
                    continue
                if len(kept) < MAX_KEPT:
                    kept.append(text)
                else:
                    extra += 1
            if extra:
                kept.append(f"... and {extra} more accuracy warnings")
    for w in others:  # outside the block: shown by the caller's filters
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno, source=w.source)
