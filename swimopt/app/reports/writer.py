"""Running problems into folders, and the reproduction report."""

from __future__ import annotations

import hashlib
import inspect
import json
import os
import time
from pathlib import Path

from ..problems import Problem
from ..runners import Comparison, RunOutput, runner_for

__all__ = ["RESULT_FILE", "run_problem", "write_reproduce_report"]

RESULT_FILE = "result.json"


def _file_hash(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


def run_problem(
    problem: Problem,
    out_dir: Path,
    *,
    quick: bool = False,
    progress: bool = True,
    resume: bool = False,
) -> RunOutput:
    """Run a problem into ``out_dir`` and record its result in ``result.json``.

    With ``resume``, a folder whose ``result.json`` was written for the same problem
    file content and the same ``quick`` setting is reused instead of run again, so an
    interrupted ``reproduce`` loses at most the problem it was running; a runner whose
    ``run`` accepts ``resume`` is also asked to continue from its own checkpoints.
    """
    out_dir = Path(out_dir)
    record = out_dir / RESULT_FILE
    key = {"problem_sha": _file_hash(problem.path), "quick": quick}
    if resume and record.is_file():
        try:
            saved = json.loads(record.read_text())
        except json.JSONDecodeError:
            saved = {}
        if saved.get("key") == key:
            return RunOutput(
                summary=saved["summary"],
                figures={k: Path(v) for k, v in saved["figures"].items()},
                comparisons=[Comparison(**c) for c in saved["comparisons"]],
                markdown=saved.get("markdown", ""),
            )
    wall = time.perf_counter()
    run = runner_for(problem.kind).run
    extra = {"resume": resume} if "resume" in inspect.signature(run).parameters else {}
    # a runner that takes ``resume`` continues its own checkpoints inside out_dir
    output = run(problem, out_dir, quick=quick, progress=progress, **extra)
    wall = time.perf_counter() - wall
    output.summary.setdefault("run_wall_time_s", wall)
    payload = {
        "key": key,
        "name": problem.name,
        "summary": output.summary,
        "figures": {k: str(v) for k, v in output.figures.items()},
        "comparisons": [c.__dict__ for c in output.comparisons],
        "markdown": output.markdown,
    }
    tmp = record.with_suffix(".tmp")
    tmp.write_text(json.dumps(payload, indent=2, default=float))
    os.replace(tmp, record)  # atomic: a killed run never leaves half a record
    (out_dir / "report.md").write_text(_problem_section(problem, output, out_dir, level=1))
    return output


def _fmt(v: float) -> str:
    return f"{v:.6g}"


def _problem_section(problem: Problem, output: RunOutput, base: Path, *, level: int) -> str:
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
    results: list[tuple[Problem, RunOutput]], out_dir: Path, *, wall_time_s: float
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
        lines.append(_problem_section(problem, out, out_dir, level=2))
    path = out_dir / "report.md"
    path.write_text("\n".join(lines))
    return path
