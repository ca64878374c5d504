"""The sweep store's audit trail after a kill between a point's file and its line in
``commits.log`` (found by the slow kill-and-resume test, which the kill's timing made fail
now and then): the next start writes the missing lines from the point files, so the log
holds every committed point exactly once."""

from __future__ import annotations

import numpy as np

from swimopt.app.sweeping.store import _commit, _repair_commit_log


def _record(index: int, status: str = "ok") -> dict:
    return {
        "index": index,
        "status": status,
        "error": "",
        "attempt": f"a{index}",
        "worker": f"w{index % 2}",
        "pid": 1,
        "started": 0.0,
        "wall_time_s": 0.1,
        "cpu_time_s": 0.1,
        "values": {"u_c": ((), np.array(0.1 * index))},
    }


def _log(out) -> list[list[str]]:
    text = (out / "commits.log").read_text()
    assert text.endswith("\n")
    return [ln.split() for ln in text.split("\n")[:-1]]


def test_a_point_without_its_line_gets_it_from_its_file(tmp_path):
    (tmp_path / "points").mkdir()
    for i, status in ((0, "ok"), (1, "failed"), (2, "ok")):
        assert _commit(tmp_path, _record(i, status))
    lines = (tmp_path / "commits.log").read_text().split("\n")
    # the kill: point 1's line lost, point 2's cut in the middle of its writing
    (tmp_path / "commits.log").write_text(lines[0] + "\n" + lines[2][:5])
    _repair_commit_log(tmp_path, {0, 1, 2})
    rows = _log(tmp_path)
    assert sorted(int(r[0]) for r in rows) == [0, 1, 2]  # each once
    by_index = {int(r[0]): r for r in rows}
    assert by_index[1][1:4] == ["failed", "a1", "w1"]  # from the file's attributes
    assert by_index[2][1:4] == ["ok", "a2", "w0"]
    assert all(len(r) == 5 for r in rows)


def test_a_whole_log_is_left_alone(tmp_path):
    (tmp_path / "points").mkdir()
    for i in range(3):
        _commit(tmp_path, _record(i))
    before = (tmp_path / "commits.log").read_text()
    mtime = (tmp_path / "commits.log").stat().st_mtime_ns
    _repair_commit_log(tmp_path, {0, 1, 2})
    assert (tmp_path / "commits.log").read_text() == before
    assert (tmp_path / "commits.log").stat().st_mtime_ns == mtime  # not rewritten
