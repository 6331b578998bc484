"""The HDF5 storage layer: the wpsynth.primitives format (read with plain h5py) and its API."""

from __future__ import annotations

import dataclasses
import json
import re
import shutil
from pathlib import Path

import h5py
import numpy as np
import pinocchio as pin
import pytest

import wpsynth
from wpsynth import files
from wpsynth.errors import DatabaseError
from wpsynth.library import store
from wpsynth.library.database import FORMAT, PrimitiveEntry, open_database
from wpsynth.library.store import write_primitives
from wpsynth.model.robot import Side
from wpsynth.motion.primitive import sample_at

DOCS = Path(__file__).resolve().parents[1] / "docs" / "format.md"

SAMPLE_UNITS = {
    "t": "s",
    "base_position": "m",
    "base_quaternion": "1",
    "base_linear_velocity": "m/s",
    "base_angular_velocity": "rad/s",
    "base_linear_acceleration": "m/s^2",
    "base_angular_acceleration": "rad/s^2",
    "joint_position": "rad",
    "joint_velocity": "rad/s",
    "joint_acceleration": "rad/s^2",
    "joint_torque": "N m",
    "zmp": "m",
    "com": "m",
    "contact_wrench_left": "N, N, N, N m, N m, N m",
    "contact_wrench_right": "N, N, N, N m, N m, N m",
}
SAMPLE_COLUMNS = {
    "base_position": 3,
    "base_quaternion": 4,
    "base_linear_velocity": 3,
    "base_angular_velocity": 3,
    "base_linear_acceleration": 3,
    "base_angular_acceleration": 3,
    "zmp": 2,
    "com": 3,
    "contact_wrench_left": 6,
    "contact_wrench_right": 6,
}
JOINT_SAMPLES = ("joint_position", "joint_velocity", "joint_acceleration", "joint_torque")


@dataclasses.dataclass
class FakeReport:
    """Stand-in for wpsynth.check.verify.VerificationReport."""

    passed: bool = True
    min_zmp_margin: float = 0.0123
    mechanical_energy: float = 1.25
    positive_work: float = 0.75
    cost_of_transport: float | None = 0.42

    def to_dict(self) -> dict:
        return {
            "passed": self.passed,
            "min_zmp_margin": self.min_zmp_margin,
            "mechanical_energy": self.mechanical_energy,
            "positive_work": self.positive_work,
            "cost_of_transport": self.cost_of_transport,
            "failures": [] if self.passed else ["zmp outside the support polygon at t=0.5 s"],
            "margins": np.linspace(0.01, 0.02, 5),  # numpy values must serialise
            "worst_joint": np.int64(3),
        }


def _tmp_files(folder: Path) -> list[Path]:
    return sorted(folder.glob("*.tmp-*"))


def _snapshot(path: Path) -> tuple[bytes, int]:
    return path.read_bytes(), path.stat().st_mtime_ns


@pytest.fixture(scope="module")
def stored(tmp_path_factory, tulip, tulip_step):
    """A file with the small TULip step: (path, prim, samples, report)."""
    prim, _ = tulip_step
    samples = prim.sample(tulip, 0.005)
    report = FakeReport()
    path = tmp_path_factory.mktemp("db") / "tulip.h5"
    names = write_primitives(path, tulip, [(prim, samples, report)])
    assert names == [prim.name]
    assert _tmp_files(path.parent) == []
    return path, prim, samples, report


@pytest.fixture
def copy_of_stored(stored, tmp_path) -> Path:
    path = tmp_path / "copy.h5"
    shutil.copyfile(stored[0], path)
    return path


# -------------------------------------------------------------------------------------------------
# the format, read without wpsynth
# -------------------------------------------------------------------------------------------------
def _is_str(x) -> bool:
    return isinstance(x, str)


def _is_float_dataset(ds: h5py.Dataset, shape: tuple) -> bool:
    return ds.dtype == np.float64 and ds.shape == shape


def test_root_and_robot_with_plain_h5py(stored, tulip):
    path, *_ = stored
    n = tulip.n_joints
    with h5py.File(path, "r") as f:
        assert f.attrs["format"] == "wpsynth.primitives" == FORMAT
        assert f.attrs["format_version"] == 3
        assert np.issubdtype(np.asarray(f.attrs["format_version"]).dtype, np.integer)
        assert f.attrs["wpsynth_version"] == wpsynth.__version__
        r = f["robot"]
        assert r.attrs["name"] == tulip.name == "tulip"
        urdf = r["urdf"]
        assert urdf.shape == () and h5py.check_string_dtype(urdf.dtype).encoding == "utf-8"
        assert urdf.asstr()[()] == tulip.urdf_text
        assert r["joint_names"].shape == (n,)
        assert h5py.check_string_dtype(r["joint_names"].dtype) is not None
        assert list(r["joint_names"].asstr()[()]) == tulip.joint_names
        assert r["locked_joint_names"].shape == (0,)
        assert h5py.check_string_dtype(r["locked_joint_names"].dtype) is not None
        assert _is_float_dataset(r["locked_joint_positions"], (0,))
        assert r.attrs["left_sole_frame"] == tulip.sole_frame_names[Side.LEFT]
        assert r.attrs["right_sole_frame"] == tulip.sole_frame_names[Side.RIGHT]
        for side in Side:
            ds = r[f"{side.value}_foot_polygon"]
            assert _is_float_dataset(ds, (4, 2))
            np.testing.assert_array_equal(ds[()], tulip.foot.vertices(side))
            assert ds.attrs["units"] == "m"
            # counter-clockwise: positive signed area
            x, y = ds[()].T
            assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) > 0
        assert r.attrs["friction"] == pytest.approx(tulip.friction)
        assert r.attrs["mass"] == pytest.approx(tulip.mass)
        assert list(f["primitives"].keys()) == [stored[1].name]


def test_primitive_group_with_plain_h5py(stored, tulip):
    path, prim, samples, report = stored
    n = tulip.n_joints
    with h5py.File(path, "r") as f:
        g = f["primitives"][prim.name]
        a = g.attrs
        for k in (
            "kind",
            "start_flag",
            "end_flag",
            "stance",
            "solver_status",
            "spec",
            "spec_hash",
            "verification",
        ):
            assert _is_str(a[k]), k
        assert a["kind"] == "step"
        assert a["start_flag"] == prim.start_flag and a["end_flag"] == prim.end_flag
        assert a["stance"] == "right" == prim.stance.value
        assert a["duration"] == pytest.approx(prim.duration)
        assert list(a["phase_names"]) == ["pre_swing", "swing", "post_swing"]
        np.testing.assert_array_equal(a["phase_times"], prim.phase_times)
        for k in (
            "mechanical_energy",
            "positive_work",
            "cost_of_transport",
            "solve_time",
            "build_time",
            "min_zmp_margin",
            "duration",
        ):
            assert isinstance(a[k], np.floating), k
        assert np.issubdtype(np.asarray(a["iterations"]).dtype, np.integer)
        assert a["iterations"] == prim.stats["iterations"] > 0
        assert a["solver_status"] == prim.stats["status"]
        assert a["solve_time"] == pytest.approx(prim.stats["solve_time"])
        assert a["build_time"] == pytest.approx(prim.stats["build_time"])
        assert a["min_zmp_margin"] == pytest.approx(report.min_zmp_margin)
        assert a["cost_of_transport"] == pytest.approx(report.cost_of_transport)
        assert a["spec"] == prim.spec_text and 'kind = "step"' in a["spec"]
        assert a["spec_hash"] == prim.spec_hash and len(a["spec_hash"]) == 64
        assert isinstance(a["verified"], np.bool_) and bool(a["verified"])
        ver = json.loads(a["verification"])
        assert ver["passed"] is True and ver["margins"] == pytest.approx(
            [0.01, 0.0125, 0.015, 0.0175, 0.02]
        )
        assert "mirrored_from" not in a

        tr = g["trajectory"]
        assert tr.attrs["basis"] == "bernstein"
        for k, (C, c, F) in enumerate(
            zip(prim.joints.coefficients, prim.contacts, prim.other_forces, strict=True)
        ):
            ds = tr[f"joints_phase{k}"]
            assert _is_float_dataset(ds, (C.shape[0], n)) and ds.attrs["units"] == "rad"
            np.testing.assert_array_equal(ds[()], C)
            m = len(c.other_vertices)
            if F is None:
                assert f"other_forces_phase{k}" not in tr
            else:
                ds = tr[f"other_forces_phase{k}"]
                assert _is_float_dataset(ds, (F.shape[0], 3 * m)) and ds.attrs["units"] == "N"
                np.testing.assert_array_equal(ds[()], F)
            ds = tr[f"contact_points_phase{k}"]
            assert _is_float_dataset(ds, (m, 3)) and ds.attrs["units"] == "m"
            np.testing.assert_array_equal(ds[()], c.other_points.reshape(-1, 3))
            assert tuple(tr.attrs[f"contact_vertices_phase{k}"]) == c.other_vertices
        assert "other_forces_phase1" not in tr  # the swing phase has no other contact

        s = g["samples"]
        assert set(s) == set(SAMPLE_UNITS)
        N = samples["t"].size
        t = s["t"][()]
        assert _is_float_dataset(s["t"], (N,))
        assert t[0] == 0.0 and t[-1] == pytest.approx(prim.duration, abs=1e-12)
        assert np.diff(t).max() <= 0.005 + 1e-12 and np.ptp(np.diff(t)) < 1e-12
        for k, units in SAMPLE_UNITS.items():
            assert s[k].attrs["units"] == units, k
            cols = n if k in JOINT_SAMPLES else SAMPLE_COLUMNS.get(k)
            shape = (N,) if k == "t" else (N, cols)
            assert _is_float_dataset(s[k], shape), (k, s[k].shape, s[k].dtype)
            np.testing.assert_array_equal(s[k][()], samples[k])
        q = s["base_quaternion"][()]
        np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)


def test_mechanical_energy_is_a_trapezoid_of_the_stored_samples(stored):
    path, prim, *_ = stored
    with h5py.File(path, "r") as f:
        g = f["primitives"][prim.name]
        t = g["samples/t"][()]
        p = np.abs(g["samples/joint_torque"][()] * g["samples/joint_velocity"][()]).sum(axis=1)
        e = sum((t[i + 1] - t[i]) * (p[i] + p[i + 1]) / 2 for i in range(t.size - 1))
        pw = np.maximum(g["samples/joint_torque"][()] * g["samples/joint_velocity"][()], 0)
        pw = pw.sum(axis=1)
        w = sum((t[i + 1] - t[i]) * (pw[i] + pw[i + 1]) / 2 for i in range(t.size - 1))
        assert g.attrs["mechanical_energy"] == pytest.approx(e, rel=1e-12)
        assert g.attrs["positive_work"] == pytest.approx(w, rel=1e-12)
        assert 0 < w <= e
        # computed at write time, not copied from the report
        assert g.attrs["mechanical_energy"] != pytest.approx(FakeReport().mechanical_energy)


def test_stored_urdf_rebuilds_the_model_with_the_same_limits(stored, tulip):
    path, *_ = stored
    with h5py.File(path, "r") as f:
        urdf = f["robot/urdf"].asstr()[()]
        joints = list(f["robot/joint_names"].asstr()[()])
    assert tulip.locked_joint_names == []  # TULip: no reduction needed
    model = pin.buildModelFromXML(urdf, pin.JointModelFreeFlyer())
    assert list(model.names)[2:] == joints == tulip.joint_names
    for attr in ("lowerPositionLimit", "upperPositionLimit", "velocityLimit", "effortLimit"):
        np.testing.assert_array_equal(getattr(model, attr), getattr(tulip.model, attr), attr)
    for side in Side:
        assert model.existFrame(tulip.sole_frame_names[side])
    assert pin.computeTotalMass(model) == pytest.approx(tulip.mass)


def test_docs_example_runs_and_documents_every_name(stored):
    path, prim, *_ = stored
    text = DOCS.read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks, "docs/format.md needs a python example"
    code = blocks[0]
    assert len(code.strip().splitlines()) <= 12
    assert "wpsynth" not in code.replace("wpsynth.primitives", "")
    assert '"database/tulip.h5"' in code
    ns: dict = {}
    exec(code.replace('"database/tulip.h5"', repr(str(path))), ns)
    t, q = ns["t"], ns["q"]
    np.testing.assert_allclose(q, prim.joints.evaluate(t), rtol=0, atol=1e-12)
    for name in [
        *SAMPLE_UNITS,
        "joints_phase",
        "other_forces_phase",
        "contact_points_phase",
        "contact_vertices_phase",
        "mirrored_from",
        "spec_hash",
        "verification",
        "left_foot_polygon",
        "locked_joint_positions",
        "format_version",
    ]:
        assert f"`{name}" in text, name


@pytest.mark.skipif(shutil.which("h5dump") is None, reason="h5dump (hdf5-tools) not installed")
def test_h5dump_reads_the_file(stored):
    import subprocess

    path, prim, *_ = stored
    out = subprocess.run(["h5dump", "-A", str(path)], capture_output=True, text=True, check=True)
    assert '"wpsynth.primitives"' in out.stdout and f'GROUP "{prim.name}"' in out.stdout
    out = subprocess.run(
        ["h5dump", "-d", "/robot/urdf", str(path)], capture_output=True, text=True, check=True
    )
    assert "<robot" in out.stdout


# -------------------------------------------------------------------------------------------------
# the API
# -------------------------------------------------------------------------------------------------
def test_open_database_round_trip(stored, tulip):
    path, prim, samples, report = stored
    with open_database(path) as db:
        assert db.names() == [prim.name] and prim.name in db and len(db) == 1
        assert db.robot_urdf == tulip.urdf_text
        assert db.joint_names == tulip.joint_names
        assert db.robot_name == "tulip" and db.friction == tulip.friction
        assert db.sole_frame_names == tulip.sole_frame_names
        assert db.spec_hashes() == {prim.name: prim.spec_hash}
        e = db.entry(prim.name)
        assert isinstance(e, PrimitiveEntry)
        with pytest.raises(dataclasses.FrozenInstanceError):
            e.name = "other"  # type: ignore[misc]
        assert (e.name, e.kind, e.start_flag, e.end_flag) == (
            prim.name,
            "step",
            prim.start_flag,
            prim.end_flag,
        )
        assert e.stance is Side.RIGHT and e.mirrored_from is None and e.verified is True
        assert e.duration == pytest.approx(prim.duration)
        assert e.min_zmp_margin == pytest.approx(report.min_zmp_margin)
        assert e.solver_status == prim.stats["status"]
        assert e.iterations == prim.stats["iterations"] and isinstance(e.iterations, int)
        assert e.spec_hash == prim.spec_hash
        power = np.abs(samples["joint_torque"] * samples["joint_velocity"]).sum(axis=1)
        t = samples["t"]
        trapezoid = float(np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(t)))
        assert e.mechanical_energy == pytest.approx(trapezoid, rel=1e-12)
        assert e.phase_names == tuple(prim.phase_names)

        got = db.samples(prim.name)
        assert set(got) == set(samples)
        for k, v in samples.items():
            np.testing.assert_array_equal(got[k], v, k)

        rebuilt = db.primitive(prim.name)
        assert db.verification(prim.name)["passed"] is True
    assert rebuilt.name == prim.name and rebuilt.stance is prim.stance
    assert rebuilt.spec_text == prim.spec_text and rebuilt.spec_hash == prim.spec_hash
    assert rebuilt.phase_names == prim.phase_names
    rng = np.random.default_rng(1)
    t = np.sort(rng.uniform(0.0, prim.duration, 50))
    for r in range(3):
        np.testing.assert_allclose(
            rebuilt.joints.evaluate(t, r), prim.joints.evaluate(t, r), rtol=0, atol=1e-12
        )
    for c0, c1 in zip(prim.contacts, rebuilt.contacts, strict=True):
        assert (c1.name, c1.other_vertices) == (c0.name, c0.other_vertices)
        np.testing.assert_array_equal(c1.other_points, c0.other_points)
    _, f0 = prim.other_force_at(t)
    _, f1 = rebuilt.other_force_at(t)
    for a, b in zip(f0, f1, strict=True):
        np.testing.assert_allclose(b, a, rtol=0, atol=1e-9)
    again = sample_at(rebuilt, tulip, samples["t"])
    for k, v in samples.items():
        np.testing.assert_allclose(again[k], v, rtol=0, atol=1e-9, err_msg=k)


def test_closed_database_and_unknown_name(stored):
    path, prim, *_ = stored
    db = open_database(path)
    with pytest.raises(DatabaseError, match="no primitive 'nope'"):
        db.entry("nope")
    db.close()
    db.close()
    with pytest.raises(DatabaseError, match="closed"):
        db.names()


def test_unverified_report_is_refused_and_the_target_unchanged(stored, copy_of_stored, tulip):
    _, prim, samples, _ = stored
    other = dataclasses.replace(prim, name="step_bad")
    before = _snapshot(copy_of_stored)
    for rep in (FakeReport(passed=False), {"passed": False}, None):
        with pytest.raises(DatabaseError, match="'step_bad'"):
            write_primitives(copy_of_stored, tulip, [(other, samples, rep)])
        assert _snapshot(copy_of_stored) == before
        assert _tmp_files(copy_of_stored.parent) == []
    # one bad entry among good ones: nothing is written
    good = dataclasses.replace(prim, name="step_good")
    with pytest.raises(DatabaseError, match="'step_bad'"):
        write_primitives(
            copy_of_stored,
            tulip,
            [(good, samples, FakeReport()), (other, samples, FakeReport(passed=False))],
        )
    assert _snapshot(copy_of_stored) == before
    # a new target is not created
    new = copy_of_stored.parent / "new.h5"
    with pytest.raises(DatabaseError, match="'step_bad'"):
        write_primitives(new, tulip, [(other, samples, FakeReport(passed=False))])
    assert not new.exists() and _tmp_files(new.parent) == []


def _fail_on(monkeypatch, dataset: str) -> None:
    real = store.write_dataset  # the writer's (wpsynth.library.store)

    def failing(group, name, *args, **kwargs):
        if name == dataset:
            raise RuntimeError("disk on fire")
        return real(group, name, *args, **kwargs)

    monkeypatch.setattr(store, "write_dataset", failing)


def test_failure_mid_write_leaves_the_target_untouched(stored, copy_of_stored, tulip, monkeypatch):
    _, prim, samples, report = stored
    before = _snapshot(copy_of_stored)
    second = dataclasses.replace(prim, name="step_second")
    _fail_on(monkeypatch, "joint_torque")  # the samples group is half written
    with pytest.raises(RuntimeError, match="disk on fire"):
        write_primitives(copy_of_stored, tulip, [(second, samples, report)])
    assert _snapshot(copy_of_stored) == before
    assert _tmp_files(copy_of_stored.parent) == []
    new = copy_of_stored.parent / "new.h5"
    with pytest.raises(RuntimeError, match="disk on fire"):
        write_primitives(new, tulip, [(second, samples, report)])
    assert not new.exists() and _tmp_files(new.parent) == []
    monkeypatch.undo()
    with open_database(copy_of_stored) as db:
        assert db.names() == [prim.name]


def test_os_error_during_replace_is_a_database_error(stored, copy_of_stored, tulip, monkeypatch):
    _, prim, samples, report = stored
    before = _snapshot(copy_of_stored)

    def no_replace(src, dst):
        raise PermissionError(13, "Permission denied", str(dst))

    monkeypatch.setattr(files.os, "replace", no_replace)
    with pytest.raises(DatabaseError, match=re.escape(str(copy_of_stored))):
        write_primitives(
            copy_of_stored, tulip, [(dataclasses.replace(prim, name="x"), samples, report)]
        )
    assert _snapshot(copy_of_stored) == before
    assert _tmp_files(copy_of_stored.parent) == []


def test_adding_keeps_the_first_and_replace_overwrites(stored, copy_of_stored, tulip):
    _, prim, samples, report = stored
    # storage only: a renamed copy flagged as mirrored (not a real mirror image)
    mirrored = dataclasses.replace(prim, name="step_right_copy", mirrored_from=prim.name)
    write_primitives(copy_of_stored, tulip, [(mirrored, samples, report)])
    assert _tmp_files(copy_of_stored.parent) == []
    with open_database(copy_of_stored) as db:
        assert db.names() == sorted([prim.name, "step_right_copy"])
        assert db.entry("step_right_copy").mirrored_from == prim.name
        assert db.entry(prim.name).mirrored_from is None
        np.testing.assert_array_equal(
            db.samples(prim.name)["joint_torque"], samples["joint_torque"]
        )
        e_first = db.entry(prim.name)
    with h5py.File(copy_of_stored, "r") as f:
        assert f["primitives/step_right_copy"].attrs["mirrored_from"] == prim.name
    # a name clash needs replace=True
    before = _snapshot(copy_of_stored)
    with pytest.raises(DatabaseError, match="replace=True"):
        write_primitives(copy_of_stored, tulip, [(prim, samples, report)])
    assert _snapshot(copy_of_stored) == before
    write_primitives(
        copy_of_stored, tulip, [(prim, samples, FakeReport(min_zmp_margin=0.02))], replace=True
    )
    with open_database(copy_of_stored) as db:
        assert len(db) == 2
        e = db.entry(prim.name)
        assert e.min_zmp_margin == pytest.approx(0.02)
        assert dataclasses.replace(e, min_zmp_margin=e_first.min_zmp_margin) == e_first


def test_dict_report_and_missing_cost_of_transport(tmp_path, stored, tulip):
    _, prim, samples, _ = stored
    path = tmp_path / "d.h5"
    rep = {"passed": True, "min_zmp_margin": 0.011, "cost_of_transport": None}
    write_primitives(path, tulip, [(prim, samples, rep)])
    with open_database(path) as db:
        e = db.entry(prim.name)
        assert np.isnan(e.cost_of_transport) and e.min_zmp_margin == pytest.approx(0.011)
        assert db.verification(prim.name) == rep


def test_other_robot_and_bad_samples_are_refused(stored, copy_of_stored, tulip):
    _, prim, samples, report = stored
    entry = [(dataclasses.replace(prim, name="x"), samples, report)]
    with h5py.File(copy_of_stored, "a") as f:
        f["robot"].attrs["friction"] = 0.3
    before = _snapshot(copy_of_stored)
    with pytest.raises(DatabaseError, match="friction differs"):
        write_primitives(copy_of_stored, tulip, entry)
    assert _snapshot(copy_of_stored) == before
    coarse = {k: v[::2] for k, v in samples.items()}  # 10 ms
    with pytest.raises(DatabaseError, match="uniform grid"):
        write_primitives(copy_of_stored.parent / "c.h5", tulip, [(prim, coarse, report)])
    short = {k: v for k, v in samples.items() if k != "zmp"}
    with pytest.raises(DatabaseError, match="lack zmp"):
        write_primitives(copy_of_stored.parent / "c.h5", tulip, [(prim, short, report)])
    assert not (copy_of_stored.parent / "c.h5").exists()


# -------------------------------------------------------------------------------------------------
# bad files
# -------------------------------------------------------------------------------------------------
def _bad_file(kind: str, folder: Path, valid: Path) -> Path:
    p = folder / f"{kind}.h5"
    if kind == "missing":
        return p
    if kind == "text":
        p.write_text("this is not HDF5\n")
    elif kind == "truncated":
        data = valid.read_bytes()
        p.write_bytes(data[: len(data) // 2])
    elif kind in ("wrong_format", "wrong_version", "no_format", "no_robot"):
        shutil.copyfile(valid, p)
        with h5py.File(p, "a") as f:
            if kind == "wrong_format":
                f.attrs["format"] = "something.else"
            elif kind == "wrong_version":
                f.attrs["format_version"] = 4
            elif kind == "no_format":
                del f.attrs["format"]
            else:
                del f["robot"]
    return p


@pytest.mark.parametrize(
    ("kind", "why"),
    [
        ("missing", "no such file"),
        ("text", "not an HDF5 file"),
        ("truncated", "unreadable HDF5 file"),
        ("wrong_format", "format is 'something.else'"),
        ("wrong_version", "format_version 4 is not supported"),
        ("no_format", "no 'format' attribute"),
        ("no_robot", "no /robot group"),
    ],
)
def test_bad_files_give_a_one_line_database_error(kind, why, stored, tmp_path, tulip):
    p = _bad_file(kind, tmp_path, stored[0])
    with pytest.raises(DatabaseError) as info:
        open_database(p)
    msg = str(info.value)
    assert msg.startswith(f"{p}: ") and why in msg, msg
    assert "\n" not in msg
    if kind != "missing":
        # writing into it is refused too, and leaves it as it was
        before = p.read_bytes()
        _, prim, samples, report = stored
        with pytest.raises(DatabaseError, match=re.escape(str(p))):
            write_primitives(p, tulip, [(prim, samples, report)])
        assert p.read_bytes() == before


def test_diff_databases_finds_a_moved_entry(stored, copy_of_stored):
    """The comparison of two libraries (used to check that a refactor moves no optimum): a
    copy is the same; an edited energy or iteration count is found, with its size."""
    from wpsynth.library.diff import diff_databases, main

    path, prim, _, _ = stored
    same = diff_databases(path, copy_of_stored)
    assert len(same.common) == 1 and not same.moved() and not same.only_old
    assert main([str(path), str(copy_of_stored)]) == 0
    with h5py.File(copy_of_stored, "r+") as f:
        a = f["primitives"][prim.name].attrs
        energy = float(a["mechanical_energy"])
        a["mechanical_energy"] = energy * (1 + 1e-6)
    d = diff_databases(path, copy_of_stored)
    (e,) = d.moved()
    assert e.name == prim.name and e.energy_change() == pytest.approx(1e-6, rel=1e-6)
    assert not d.moved(energy_rtol=1e-5)
    with h5py.File(copy_of_stored, "r+") as f:
        a = f["primitives"][prim.name].attrs
        a["mechanical_energy"] = energy
        a["iterations"] = int(a["iterations"]) + 1
    assert [
        e.iterations[1] - e.iterations[0] for e in diff_databases(path, copy_of_stored).moved()
    ] == [1]
    assert main([str(path), str(copy_of_stored)]) == 1


@pytest.mark.parametrize("version", [1, 2])
def test_a_version_1_or_2_file_still_reads(stored, tmp_path, version):
    """Files written before backward walking (format_version 1) or before stairs (2) read as
    they did: version 2 only adds signed moving flags, version 3 flags with a height and the
    stair entries' terrain attributes."""
    p = tmp_path / "v1.h5"
    shutil.copyfile(stored[0], p)
    with h5py.File(p, "a") as f:
        f.attrs["format_version"] = version
    with open_database(p) as db:
        assert db.format_version == version
        names = db.names()
        assert names and all(db.entry(n).start_flag for n in names)
