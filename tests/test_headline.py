"""The README's headline table (issue 24: written by ``make bench``): rows replaced by what
was measured, the others kept, the build row read from the record ``wpsynth build`` writes."""

from __future__ import annotations

import json

from wpsynth.library.headline import END, START, build_row, update_readme, write_build_record


def test_update_replaces_measured_rows_and_keeps_the_others(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text(
        f"# x\n\n{START}\n| what | result | measured |\n| --- | --- | --- |\n"
        "| a | 1 s | 2026-12-01, x86_64, 2 cores |\n| b | 2 s | 2026-12-02, x86_64, 2 cores |\n"
        f"{END}\n\ntail\n"
    )
    assert update_readme(readme, [("b", "3 s", "today"), ("c", "4 s", "today")]) == 2
    text = readme.read_text()
    assert "| a | 1 s | 2026-12-01, x86_64, 2 cores |" in text  # not measured: kept
    assert "| b | 3 s | today |" in text and "2 s" not in text  # replaced in place
    assert text.index("| b |") < text.index("| c |")  # new rows appended
    assert text.startswith("# x") and text.endswith("tail\n")


def test_the_build_record_gives_the_build_row(tmp_path):
    db = tmp_path / "tulip.h5"
    rec = {"wall": 600.0, "entries": 186, "verified": 186, "workers": 2,
           "cache_was_empty": True, "solved": 91}  # fmt: skip
    path = write_build_record(db, rec)
    assert path.name == "tulip.h5.build.json" and json.loads(path.read_text())["wall"] == 600.0
    assert not list(tmp_path.glob("*.tmp"))
    what, result, measured = build_row(db)
    assert what == "`make database` (tulip.h5), empty cache"
    assert result.startswith("600 s (10.0 min), 186 of 186 entries verified")
    assert measured.endswith("cores")
    write_build_record(db, {**rec, "cache_was_empty": False})
    assert "caches as found" in build_row(db)[0]
    assert build_row(tmp_path / "other.h5") is None
