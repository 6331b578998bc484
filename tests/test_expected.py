"""Expected results (wpsynth.library.expected): records read straight from the HDF5 file with
h5py, and a diff that reports exactly the changes beyond its tolerances."""

from __future__ import annotations

import json

import h5py
import pytest

from wpsynth.errors import SpecError
from wpsynth.library.expected import (
    ENERGY_RTOL,
    diff_records,
    entry_records,
    read_expected,
    write_expected,
)


@pytest.mark.xdist_group("walk")
def test_records_are_the_stored_attributes(walk_db, tmp_path):
    records = entry_records(walk_db)
    with h5py.File(walk_db, "r") as f:
        names = sorted(f["primitives"])
        assert sorted(records) == names
        for name in names:
            a = f["primitives"][name].attrs
            r = records[name]
            assert r["iterations"] == int(a["iterations"])
            assert r["energy"] == float(a["mechanical_energy"])
            assert r["verified"] == bool(a["verified"])
    out = tmp_path / "expected" / "tulip.json"
    assert write_expected(walk_db, out, "tulip") == len(names)
    doc = json.loads(out.read_text())
    assert doc["robot"] == "tulip" and doc["format"] == "wpsynth.expected"
    assert read_expected(out) == json.loads(json.dumps(records))
    assert diff_records(read_expected(out), records) == []


def _rec(**kw):
    base = {
        "kind": "step",
        "status": "Solve_Succeeded",
        "iterations": 100,
        "energy": 2.0,
        "verified": True,
    }
    return {**base, **kw}


def test_diff_reports_what_moved_and_nothing_else():
    expected = {"a": _rec(), "b": _rec(), "c": _rec()}
    actual = {
        "a": _rec(energy=2.0 * (1 + ENERGY_RTOL / 10)),  # within the tolerance
        "b": _rec(energy=2.02, iterations=101),  # +1 %, one iteration more
        "d": _rec(),
    }
    lines = diff_records(expected, actual)
    assert lines == [
        "b: iterations 100 -> 101",
        "b: energy 2 J -> 2.02 J (+1.000 %)",
        "c: missing",
        "d: new entry",
    ]
    assert diff_records(expected, actual, names=["a"]) == []
    assert diff_records({"a": _rec()}, {"a": _rec(verified=False)}) == ["a: verified True -> False"]
    assert diff_records({"a": _rec()}, {"a": _rec(iterations=101)}, iteration_slack=1) == []


def test_bad_expected_file_is_one_error_naming_it(tmp_path):
    p = tmp_path / "x.json"
    with pytest.raises(SpecError, match="x.json.*run make bench"):
        read_expected(p)
    p.write_text("{not json")
    with pytest.raises(SpecError, match="x.json.*not JSON"):
        read_expected(p)
    p.write_text('{"format": "other"}')
    with pytest.raises(SpecError, match="x.json.*format"):
        read_expected(p)
