"""Hypothesis profiles and the outcome tally of the property-based tests (issue 11).

``default``: few examples per test (a fast run in the normal suite); ``ci`` (select
with ``HYPOTHESIS_PROFILE=ci``): 200 examples per test, over 5,000 generated cases in
total. Every generated case ends as one outcome, tallied and printed at the end of
the session: ``named_error`` (a SwimoptError, or TypeError for a wrong arity),
``named_warning`` (an AccuracyWarning turned into an error), ``valid`` (a result that
passed its own accuracy check), ``out_of_budget`` (a valid call too costly for the
test's time budget, not run). Anything else fails the test. With
``HYPOTHESIS_TALLY=path`` the tally is also written there as JSON (``.ci/run`` does).
"""

from __future__ import annotations

import json
import os
from collections import Counter

from hypothesis import HealthCheck, settings

_COMMON = {
    "deadline": 10_000,  # ms per generated case: the time bound of every entry point
    "suppress_health_check": [HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
    "derandomize": False,
}
settings.register_profile("default", max_examples=15, **_COMMON)
settings.register_profile("ci", max_examples=200, **_COMMON)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))


def pytest_terminal_summary(terminalreporter):
    from ._outcomes import TALLY

    if not TALLY:
        return
    total = Counter()
    terminalreporter.section("hypothesis outcomes (issue 11)")
    for name in sorted(TALLY):
        c = TALLY[name]
        total.update(c)
        terminalreporter.write_line(f"{name}: {dict(sorted(c.items()))}")
    profile = os.environ.get("HYPOTHESIS_PROFILE", "default")
    terminalreporter.write_line(
        f"TOTAL {sum(total.values())} cases: {dict(sorted(total.items()))} (profile {profile})"
    )
    if path := os.environ.get("HYPOTHESIS_TALLY"):
        record = {
            "profile": profile,
            "total": sum(total.values()),
            "by_outcome": dict(sorted(total.items())),
            "by_test": {name: dict(sorted(TALLY[name].items())) for name in sorted(TALLY)},
        }
        with open(path, "w", encoding="utf-8") as fh:
            json.dump(record, fh, indent=2)
