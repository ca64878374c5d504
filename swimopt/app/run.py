"""Running a problem into its folder: the runner of its kind, ``result.json`` (what a later
``--resume`` reuses) and the problem's ``report.md``."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import time
from pathlib import Path

from .accuracy import ACCURACY_KEY, capture_accuracy_warnings
from .io import write_json
from .kinds import runner_for
from .problems import Problem
from .reports.writer import REPORT_FILE, problem_section, write_report
from .results import Comparison, RunOutput

__all__ = ["RESULT_FILE", "run_problem"]

RESULT_FILE = "result.json"


def _comparison(c: dict) -> Comparison:
    """A comparison read back from ``result.json`` (null numbers were non-finite)."""
    nums = {k: math.nan if c.get(k) is None else c[k] for k in ("paper", "swimopt")}
    return Comparison(quantity=c["quantity"], note=c.get("note", ""), **nums)


def _file_hash(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


def _artifacts(out_dir: Path) -> list[str]:
    """The files of a finished run, relative to its folder: everything except the record
    itself, checkpoints (which a finished run no longer needs) and temporary files."""
    files = []
    for f in sorted(out_dir.rglob("*")):
        rel = f.relative_to(out_dir)
        if not f.is_file() or rel.name == RESULT_FILE or rel.name.endswith(".tmp"):
            continue
        if rel.parts[0].startswith("checkpoints") or ".partial" in rel.name:
            continue
        files.append(rel.as_posix())
    return files


def _saved_output(saved: dict) -> RunOutput:
    return RunOutput(
        summary=saved["summary"],
        figures={k: Path(v) for k, v in saved["figures"].items()},
        comparisons=[_comparison(c) for c in saved["comparisons"]],
        markdown=saved.get("markdown", ""),
        files=tuple(saved.get("artifacts", [])),
    )


def _reuse(problem: Problem, out_dir: Path, key: dict) -> RunOutput | None:
    """The finished run in ``out_dir`` if its record matches ``key`` and every artifact it
    lists is there (a missing ``report.md`` is rewritten from the record); else None."""
    record = out_dir / RESULT_FILE
    if not record.is_file():
        return None
    try:
        saved = json.loads(record.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError):
        return None
    if not isinstance(saved, dict) or saved.get("key") != key or "artifacts" not in saved:
        return None
    output = _saved_output(saved)
    missing = [a for a in output.files if not (out_dir / a).is_file()]
    if missing == [REPORT_FILE]:
        write_report(out_dir, problem_section(problem, output, out_dir, level=1))
    elif missing:
        return None  # data are gone: run again (runners with checkpoints continue them)
    return output


def _with_run_record(output: RunOutput, accuracy: list[str], wall: float) -> RunOutput:
    """The runner's output with the run's accuracy warnings (summary and report) and its wall
    time added: a new output, the runner's is left as it was."""
    summary = {**output.summary}
    markdown = output.markdown
    if accuracy:  # (a sweep's points report their own, from the workers: kept too)
        summary[ACCURACY_KEY] = list(summary.get(ACCURACY_KEY, [])) + accuracy
        markdown += "\n\n**Accuracy warnings** (results worse than their tolerance):\n\n"
        markdown += "\n".join(f"- {a}" for a in accuracy) + "\n"
    summary.setdefault("run_wall_time_s", wall)
    return dataclasses.replace(output, summary=summary, markdown=markdown)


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
    file content and the same ``quick`` setting, and which still has every file the record
    lists, is reused instead of run again (so an interrupted ``reproduce`` loses at most the
    problem it was running); a missing ``report.md`` is rewritten from the record, any other
    missing file makes the problem run again. The runner is also asked to continue from its
    own checkpoints (runners without checkpoints ignore ``resume``).

    The returned output's ``files`` lists the files written (relative to ``out_dir``).
    Every :class:`~swimopt.errors.AccuracyWarning` of the run is listed in its summary
    under ``"accuracy_warnings"`` (see :mod:`swimopt.app.accuracy`).
    """
    out_dir = Path(out_dir)
    key = {"problem_sha": _file_hash(problem.path), "quick": quick}
    if resume and (reused := _reuse(problem, out_dir, key)) is not None:
        return reused
    wall = time.perf_counter()
    runner = runner_for(problem.kind)
    # a runner with checkpoints continues them inside out_dir (``resume``); a result worse
    # than its tolerance is recorded in the summary, never only printed
    with capture_accuracy_warnings() as accuracy:
        output = runner.run(problem, out_dir, quick=quick, progress=progress, resume=resume)
    wall = time.perf_counter() - wall
    output = _with_run_record(output, accuracy, wall)
    write_report(out_dir, problem_section(problem, output, out_dir, level=1))
    output = dataclasses.replace(output, files=tuple(_artifacts(out_dir)))
    payload = {
        "key": key,
        "name": problem.name,
        "summary": output.summary,
        "figures": {k: str(v) for k, v in output.figures.items()},
        "comparisons": [c.__dict__ for c in output.comparisons],
        "markdown": output.markdown,
        "artifacts": list(output.files),
    }
    # written last and atomically: its presence means the run finished
    write_json(out_dir / RESULT_FILE, payload)
    return output
