"""What a runner returns: the run's summary, figures, report text and reproduction rows."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["Comparison", "RunOutput"]


@dataclass(frozen=True)
class Comparison:
    """One row of the reproduction table: a printed value against swimopt's.

    Attributes
    ----------
    quantity
        What is compared (with its figure or equation).
    paper
        The printed value.
    swimopt
        swimopt's value.
    note
        How swimopt's value was obtained.
    """

    quantity: str
    paper: float
    swimopt: float
    note: str = ""

    @property
    def rel_error(self) -> float:
        """``|swimopt - paper| / |paper|`` (``inf`` for a zero printed value)."""
        if self.paper == 0:
            return math.inf if self.swimopt != 0 else 0.0
        return abs(self.swimopt - self.paper) / abs(self.paper)


@dataclass(frozen=True)
class RunOutput:
    """The result of running a problem (immutable: :func:`~swimopt.app.run.run_problem`
    returns a new one with the run's record added).

    Attributes
    ----------
    summary
        JSON-ready scalars (written to ``summary.json``).
    figures
        Figure name -> PNG path (inside the run's folder).
    comparisons
        Rows for the reproduction table.
    markdown
        A report section.
    files
        The files of the run's folder, relative to it (filled in by
        :func:`~swimopt.app.run.run_problem`; listed in ``result.json``).
    """

    summary: dict
    figures: dict[str, Path] = field(default_factory=dict)
    comparisons: list[Comparison] = field(default_factory=list)
    markdown: str = ""
    files: tuple[str, ...] = ()
