"""Classify one generated case: a named error, a named warning, or a valid result."""

from __future__ import annotations

import warnings
from collections import Counter

import swimopt.errors as E

TALLY: dict[str, Counter] = {}

#: returned by a generated call that would be valid but costs more than the test's time
#: budget (a full optimization, a Monte Carlo): tallied as ``out_of_budget``, not ``valid``
OUT_OF_BUDGET = object()

_ACC_WARNING = getattr(E, "AccuracyWarning", None)


def classify(name: str, call, check=None) -> str:
    """Run ``call()``; a SwimoptError (or TypeError: wrong arity/type at the signature)
    is ``named_error``, an AccuracyWarning ``named_warning``; a returned value must pass
    ``check(value)`` (its own accuracy check) to count as ``valid`` (``OUT_OF_BUDGET``
    counts as ``out_of_budget``); anything else propagates and fails the test."""
    with warnings.catch_warnings():
        if _ACC_WARNING is not None:
            warnings.simplefilter("error", _ACC_WARNING)
        try:
            value = call()
        except E.SwimoptError:
            outcome = "named_error"
        except TypeError:
            outcome = "named_error"
        except Exception as exc:
            if _ACC_WARNING is not None and isinstance(exc, _ACC_WARNING):
                outcome = "named_warning"
            else:
                raise
        else:
            if value is OUT_OF_BUDGET:
                TALLY.setdefault(name, Counter())["out_of_budget"] += 1
                return "out_of_budget"
            if check is not None:
                assert check(value), f"{name}: a returned result failed its accuracy check"
            outcome = "valid"
    TALLY.setdefault(name, Counter())[outcome] += 1
    return outcome
