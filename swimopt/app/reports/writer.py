"""The one report writer: ``report.md`` (and its ``summary.json``) of ``swimopt run``,
``swimopt reproduce``, the Floquet report and the identification report.

Every report goes through :func:`write_report`, which writes the Markdown and the summary
atomically and strictly (:mod:`swimopt.app.io`); the problem sections and the reproduction
table are built here too, so ``run`` and ``reproduce`` show a problem the same way.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Protocol

from ..io import write_json, write_text
from ..results import RunOutput

__all__ = [
    "REPORT_FILE",
    "SUMMARY_FILE",
    "problem_section",
    "write_report",
    "write_reproduce_report",
]


class _Problem(Protocol):
    """What a report needs of a problem (:class:`~swimopt.app.problems.Problem`)."""

    @property
    def name(self) -> str: ...

    @property
    def description(self) -> str: ...


REPORT_FILE = "report.md"
SUMMARY_FILE = "summary.json"


def write_report(
    out_dir: str | Path,
    markdown: str | Sequence[str],
    *,
    summary: dict | None = None,
    name: str = REPORT_FILE,
    summary_name: str = SUMMARY_FILE,
) -> Path:
    """Write a report: ``out_dir/name`` (Markdown; a sequence of lines is joined with
    newlines) and, if given, ``summary`` as strict JSON in ``out_dir/summary_name``.

    Returns
    -------
    Path
        The Markdown file.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    text = markdown if isinstance(markdown, str) else "\n".join(markdown)
    if summary is not None:
        write_json(out / summary_name, summary)
    return write_text(out / name, text)


def _fmt(v: float) -> str:
    return f"{v:.6g}"


def problem_section(problem: _Problem, output: RunOutput, base: Path, *, level: int) -> str:
    h = "#" * level
    lines = [f"{h} {problem.name}", "", problem.description, ""]
    if output.comparisons:
        lines += ["| quantity | paper | swimopt | relative error | how |", "|---|---|---|---|---|"]
        for c in output.comparisons:
            lines.append(
                f"| {c.quantity} | {_fmt(c.paper)} | {_fmt(c.swimopt)} | {c.rel_error:.2e} | "
                f"{c.note} |"
            )
        lines.append("")
    if output.markdown:
        lines += [output.markdown, ""]
    for name, path in output.figures.items():
        rel = os.path.relpath(Path(path), base)
        lines += [f"![{name}]({rel})", ""]
    return "\n".join(lines)


def write_reproduce_report(
    results: list[tuple[_Problem, RunOutput]], out_dir: Path, *, wall_time_s: float
) -> Path:
    """``report.md``: one table of paper value, swimopt value and relative error, then
    a section with the figures of each problem."""
    out_dir = Path(out_dir)
    lines = [
        "# swimopt reproduction report",
        "",
        "Every problem of `problems/` marked `reproduce = true`, run by `swimopt reproduce` "
        f"in {wall_time_s:.1f} s.",
        "",
        "| problem | quantity | paper | swimopt | relative error | how |",
        "|---|---|---|---|---|---|",
    ]
    for problem, out in results:
        for c in out.comparisons:
            lines.append(
                f"| {problem.name} | {c.quantity} | {_fmt(c.paper)} | {_fmt(c.swimopt)} | "
                f"{c.rel_error:.2e} | {c.note} |"
            )
    lines.append("")
    for problem, out in results:
        lines.append(problem_section(problem, out, out_dir, level=2))
    return write_report(out_dir, lines)
