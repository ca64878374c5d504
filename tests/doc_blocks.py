"""The fenced code blocks of a Markdown file, for the tests that run them as written.

A block preceded (on the line before its fence, after one blank line at most) by an HTML
comment ``<!-- not run by the tests: REASON -->`` is listed as not run, with its reason: the
tests count those, so that a block cannot stop running unnoticed.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

FENCE = re.compile(r"^```(\w+)\n(.*?)^```\s*$", re.S | re.M)
NOT_RUN = re.compile(r"<!-- not run by the tests: (.+?) -->\s*\Z")


@dataclass(frozen=True)
class Block:
    language: str
    code: str
    line: int
    not_run: str | None


def blocks(path: Path) -> list[Block]:
    """Every fenced block of ``path`` (in order) with its language and its not-run reason."""
    text = path.read_text(encoding="utf-8")
    out = []
    for m in FENCE.finditer(text):
        before = text[: m.start()]
        reason = NOT_RUN.search(before)
        out.append(
            Block(m.group(1), m.group(2), before.count("\n") + 1, reason and reason.group(1))
        )
    return out


def run_python(path: Path, *, limit: int | None = None) -> dict:
    """Execute the python blocks of ``path`` that are to be run, in order, in one namespace
    (the first ``limit`` of them); return the namespace. Nothing is injected."""
    namespace: dict = {"__name__": "__doc_blocks__"}
    python = [b for b in blocks(path) if b.language == "python" and b.not_run is None]
    for b in python[:limit]:
        # dont_inherit: not this module's __future__ annotations (a block's dataclass
        # would get string annotations that name no importable module)
        exec(compile("\n" * (b.line) + b.code, str(path), "exec", dont_inherit=True), namespace)
    return namespace
