"""wpsynth build's progress: the bar and ETA on a terminal, the plain lines elsewhere; and
wpsynth ls (aligned table, --json) on the session's small library."""

from __future__ import annotations

import io
import json

import pytest

from wpsynth.cli import main
from wpsynth.library.build import BuildProgress, clock, progress_bar
from wpsynth.library.database import open_database


def test_clock_and_bar():
    assert [clock(x) for x in (0, 59.4, 61, 3600 + 62)] == ["0:00", "0:59", "1:01", "1:01:02"]
    assert progress_bar(0, 4, 3.0, width=8) == (
        "[build] [........] 0/4   0%  elapsed 0:03  ETA --:--"
    )
    # 1 of 4 in 30 s: 3 left at 30 s each
    assert progress_bar(1, 4, 30.0, width=8) == (
        "[build] [##......] 1/4  25%  elapsed 0:30  ETA 1:30"
    )
    assert progress_bar(4, 4, 100.0, width=8).endswith("4/4 100%  elapsed 1:40  ETA 0:00")


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_terminal_gets_one_updating_line_logs_get_plain_lines():
    tty = _Tty()
    p = BuildProgress(2, stream=tty)
    p.message("[build] 2 specifications")
    p.entry(1, "[build 1/2] a: ok", "a")
    p.entry(2, "[build 2/2] b: FAILED", "b", ok=False)
    p.close()
    out = tty.getvalue()
    assert out.startswith("[build] 2 specifications\n")
    assert "\r\x1b[K[build] [" in out and "1/2" in out and "2/2" in out and "ETA" in out
    assert "[build 1/2] a: ok" not in out  # a success only moves the bar
    assert "[build 2/2] b: FAILED\n" in out  # a failure stays above it
    assert out.endswith("\n") and out.count("\n") == 3
    # not a terminal: exactly the plain lines
    plain = io.StringIO()
    p = BuildProgress(2, stream=plain)
    p.message("[build] 2 specifications")
    p.entry(1, "[build 1/2] a: ok", "a")
    p.close()
    assert plain.getvalue() == "[build] 2 specifications\n[build 1/2] a: ok\n"
    # an explicit log function is always plain
    lines: list[str] = []
    p = BuildProgress(1, log=lines.append, stream=_Tty())
    p.entry(1, "[build 1/1] a: ok", "a")
    assert lines == ["[build 1/1] a: ok"]


@pytest.mark.slow
@pytest.mark.xdist_group("walk")
def test_ls_table_and_json(walk_db, capsys):
    assert main(["ls", str(walk_db), "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    with open_database(walk_db) as db:
        assert rec["robot"] == db.robot_name
        assert [p["name"] for p in rec["primitives"]] == db.names()
        for p in rec["primitives"]:
            e = db.entry(p["name"])
            assert p["kind"] == e.kind and p["stance"] == e.stance.value
            assert p["duration"] == e.duration
            assert p["mechanical_energy"] == e.mechanical_energy
            assert p["min_zmp_margin"] == e.min_zmp_margin
            assert p["solver_status"] == e.solver_status
            assert p["mirrored_from"] == e.mirrored_from
            assert (p["start_flag"], p["end_flag"]) == (e.start_flag, e.end_flag)
    assert rec["walks"] == []
    assert main(["ls", str(walk_db)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split()[:4] == ["name", "family", "kind", "stance"]
    assert len(lines) == 1 + len(rec["primitives"])
    # aligned: every row's kind column starts where the header's does
    col = lines[0].index("kind")
    assert all(
        line[col:].split()[0] == p["kind"]
        for line, p in zip(lines[1:], rec["primitives"], strict=True)
    )
