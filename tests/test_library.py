"""The library: expansion, flag-graph closure, mirroring, parallel/Dask build, crash safety."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
from conftest import PROBLEMS

from wpsynth.check.verify import verify
from wpsynth.cli import main
from wpsynth.library.build import build_library, expand_library
from wpsynth.library.database import open_database
from wpsynth.motion.flags import PostureFlag
from wpsynth.motion.mirror import mirror_flag, mirror_primitive
from wpsynth.motion.primitive import PrimitiveKind
from wpsynth.synthesis.layouts import primitive_flags

TINY = """robot = "{robot}"
step_lengths = [0.2]
kinds = {kinds}
track_width = 0.16
clearance = 0.03
zmp_margin = 0.01
[phases.pre_swing]      # 8 samples: with 6 the toe corners slid 0.39 mm between them
duration = 0.3          # (check.contact's contact_slide holds 0.1 mm)
degree = 6
samples = 8
[phases.swing]
duration = 0.6
degree = 6
samples = 10
[phases.post_swing]     # 8 samples: with 6 a local optimum of the stop left the support polygon
duration = 0.3          # between samples (the verifier's -21 mm), depending on 1e-15 changes
degree = 6
samples = 8
[phases.zmp_shift]
duration = 1.6
degree = 7
samples = 10
[phases.stand_shift]
duration = 1.0
degree = 7
samples = 8
"""


def _tiny(tmp_path, kinds):
    folder = tmp_path / "robot"
    folder.mkdir(exist_ok=True)
    robot = (PROBLEMS / "tulip" / "robot.toml").as_posix()
    (folder / "library.toml").write_text(TINY.format(robot=robot, kinds=kinds))
    return folder


def test_default_library_is_closed():
    specs = expand_library(PROBLEMS / "tulip" / "library.toml")
    edges = []
    for s in specs:
        # a cycle is stored as its moving step and ZMP shift (joined at the touch-down)
        parts = (
            [s.with_changes(kind=PrimitiveKind.STEP), s.with_changes(kind=PrimitiveKind.ZMP_SHIFT)]
            if s.kind is PrimitiveKind.CYCLE
            else [s]
        )
        for part in parts:
            f0, f1 = (str(f) for f in primitive_flags(part))
            edges.append((part.name, f0, f1))
            edges.append(("mirror of " + part.name, str(mirror_flag(f0)), str(mirror_flag(f1))))
    kinds = {s.kind.value for s in specs}
    assert kinds == {"step", "zmp_shift", "transition", "start", "stop", "cycle"}
    assert {s.moving for s in specs} == {False, True}  # both families
    lengths = sorted(
        {round(s.step_length, 3) for s in specs if s.tread is None and not s.slope and not s.crease}
    )
    # < 0: backwards; 0.56: the steps over a box, joined to the 0.30 m gait by transitions
    assert lengths == [-0.15, -0.1, 0.1, 0.15, 0.2, 0.25, 0.3, 0.56]
    # the creases: onto each slope from the 0.30 m gait and off it back to it, 0.44 m across
    across = {(s.step_length, s.to_step_length) for s in specs if s.crease is not None}
    assert across == {(0.3, 0.44), (0.2, 0.44), (0.44, 0.44), (0.44, 0.2), (0.44, 0.3)}
    overs = sorted(s.step_over[0] for s in specs if s.step_over is not None)
    assert overs == pytest.approx([-0.12, 0.16])  # the second foot over, the first
    # stairs: two treads per stair step, entered from and left to the 0.30 m gait
    stairs = {(round(s.step_length, 3), round(s.to_step_length, 3)) for s in specs if s.tread}
    assert stairs == {(0.3, 0.5), (0.5, 0.5), (0.5, 0.3)}
    # slopes: the static family on each, from and to standing on it (its own stand flag)
    slopes = sorted({s.slope for s in specs if s.slope})
    assert slopes == [-10.0, -5.0, 5.0, 10.0]
    stands = {str(PostureFlag(0.16, slope=a)) for a in [0.0, *slopes]}
    # forward reachability from stand, backward reachability to stand (on its own slope: the
    # flags of two slopes never meet)
    fwd, bwd = set(stands), set(stands)
    for _ in range(len(edges)):
        fwd |= {b for _, a, b in edges if a in fwd}
        bwd |= {a for _, a, b in edges if b in bwd}
    for name, a, b in edges:
        assert a in fwd, f"{name} cannot be reached from standing"
        assert b in bwd, f"{name} cannot return to standing"


def test_mirroring_verifies_and_is_an_involution(tulip, tulip_step):
    prim, _ = tulip_step
    m = mirror_primitive(prim, tulip)
    assert m.stance is prim.stance.other and m.mirrored_from == prim.name
    assert m.name == prim.name.replace("left", "right")
    rep = verify(m, tulip, m.sample(tulip, 0.005))
    assert rep.passed, rep.failures()
    mm = mirror_primitive(m, tulip)
    for a, b in zip(prim.joints.coefficients, mm.joints.coefficients, strict=True):
        assert np.array_equal(a, b)
    for a, b in zip(prim.other_forces, mm.other_forces, strict=True):
        assert (a is None and b is None) or np.array_equal(a, b)
    for a, b in zip(prim.contacts, mm.contacts, strict=True):
        assert np.array_equal(a.other_points, b.other_points)
    assert (mm.start_flag, mm.end_flag) == (prim.start_flag, prim.end_flag)


@pytest.fixture(scope="module")
def built_db(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("lib")
    folder = _tiny(tmp, '["step", "zmp_shift"]')
    out = tmp / "lib.h5"
    rows = build_library(folder, out, workers=2)
    return folder, out, rows


@pytest.mark.slow
def test_build_writes_verified_entries_and_resumes(built_db, capsys):
    folder, out, rows = built_db
    assert {r.status for r in rows} == {"verified"}, rows
    with open_database(out) as db:
        names = set(db.names())
        assert names == {
            "step_left_L0.200",
            "step_right_L0.200",
            "zmp_shift_to_left_L0.200",
            "zmp_shift_to_right_L0.200",
        }
        assert db.entry("step_right_L0.200").mirrored_from == "step_left_L0.200"
        # compatible pairs join exactly
        for a in names:
            for b in names:
                if db.entry(a).end_flag != db.entry(b).start_flag:
                    continue
                sa, sb = db.samples(a), db.samples(b)
                err = np.abs(sa["joint_position"][-1] - sb["joint_position"][0]).max()
                assert err < 1e-9, f"{a} -> {b}: {err=}"
    before = out.stat().st_mtime_ns
    rows2 = build_library(folder, out, workers=2)
    assert {r.status for r in rows2} == {"stored"}
    assert out.stat().st_mtime_ns == before
    assert main(["ls", str(out)]) == 0
    assert "zmp_shift_to_left_L0.200" in capsys.readouterr().out
    assert main(["next", str(out), "step_left_L0.200"]) == 0
    assert "zmp_shift_to_left_L0.200" in capsys.readouterr().out


@pytest.mark.slow
def test_killed_build_leaves_a_readable_database_and_resumes(built_db, tmp_path):
    folder, ref, _ = built_db
    out = tmp_path / "crash.h5"
    cmd = [
        sys.executable,
        "-m",
        "wpsynth",
        "build",
        str(folder),
        "-o",
        str(out),
        "--workers",
        "1",
        "--fresh",
    ]  # fmt: skip  (solve, do not take built_db's solutions from the cache)
    proc = subprocess.Popen(
        cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
    )
    t0 = time.time()
    while time.time() - t0 < 240:
        if out.exists():
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert out.exists(), "the build wrote nothing before it was killed"
    with open_database(out) as db:  # readable, only complete entries
        for name in db.names():
            assert len(db.samples(name)["t"]) > 10
    # the only file the kill may leave beside the database is the killed writer's own temporary
    # file (atomic_replace's <name>.tmp-<pid>: SIGKILL runs no clean-up), never a second database
    left = {p.name for p in tmp_path.iterdir()} - {out.name}
    assert left <= {f"{out.name}.tmp-{proc.pid}"}, left
    build_library(folder, out, workers=2)
    with open_database(out) as db, open_database(ref) as dref:
        assert set(db.names()) == set(dref.names())
    # the resumed build's writes all completed: none of its temporary files is left
    assert not [p for p in tmp_path.iterdir() if ".tmp-" in p.name and p.name not in left]


@pytest.mark.slow
def test_second_build_takes_verified_solutions_from_the_cache(built_db, tmp_path):
    """A build into a new file takes built_db's solutions from the cache of solved primitives
    (no Ipopt), verifies them again and stores the same entries; a corrupt or foreign cache
    file is solved again; ``reuse=False`` (``--fresh``) solves again."""
    from wpsynth.library.solved import _file, load_solved, solved_key, unusable_files
    from wpsynth.model.robot import load_robot
    from wpsynth.synthesis.spec import parse_spec

    folder, ref, _ = built_db
    logs: list[str] = []
    out = tmp_path / "again.h5"
    rows = build_library(folder, out, workers=2, log=logs.append)
    assert {r.status for r in rows} == {"verified"}, rows
    cached = [m for m in logs if "from the cache of solved primitives" in m]
    assert len(cached) == 2 and not [m for m in logs if "Solve_Succeeded" in m], logs
    with open_database(out) as db, open_database(ref) as dref:
        assert set(db.names()) == set(dref.names())
        for name in dref.names():
            a, b = db.primitive(name), dref.primitive(name)
            for ca, cb in zip(a.joints.coefficients, b.joints.coefficients, strict=True):
                assert np.array_equal(ca, cb)
            # verified again: the report is recomputed by the verifier, equal to the first
            assert db.entry(name).verified
            assert np.isclose(
                db.entry(name).mechanical_energy, dref.entry(name).mechanical_energy, rtol=1e-12
            )
    # the key: the mirror flag and the specification text change it
    with open_database(ref) as dref:
        text = dref.primitive("step_left_L0.200").spec_text
    spec = parse_spec(text, str(folder / "library.toml"))
    biped = load_robot(spec.robot_path)
    assert solved_key(spec, biped, True) != solved_key(spec, biped, False)
    other = parse_spec(text.replace("clearance = 0.03", "clearance = 0.031"), str(folder))
    assert solved_key(other, biped, True) != solved_key(spec, biped, True)
    # corrupt: solved again, and the cache file rewritten
    f = _file(spec, solved_key(spec, biped, True))
    assert load_solved(spec, biped, True) is not None
    assert f not in unusable_files()  # stored by this code: `wpsynth cache --prune` keeps it
    f.write_bytes(f.read_bytes()[:200])
    assert load_solved(spec, biped, True) is None
    logs.clear()
    rows = build_library(folder, tmp_path / "third.h5", workers=2, log=logs.append)
    assert {r.status for r in rows} == {"verified"}, rows
    assert [m for m in logs if "step_left_L0.200: Solve_Succeeded" in m], logs
    assert load_solved(spec, biped, True) is not None
    # foreign: a file of another key at this name is not loaded
    g = _file(other, solved_key(other, biped, True))
    g.parent.mkdir(parents=True, exist_ok=True)
    g.write_bytes(f.read_bytes())
    assert load_solved(other, biped, True) is None
    # --fresh
    logs.clear()
    build_library(folder, tmp_path / "fresh.h5", workers=2, reuse=False, log=logs.append)
    assert not [m for m in logs if "from the cache" in m], logs


@pytest.mark.slow
def test_dask_local_cluster(tmp_path):
    distributed = pytest.importorskip("distributed")
    folder = _tiny(tmp_path, '["zmp_shift"]')
    out = tmp_path / "dask.h5"
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        rows = build_library(folder, out, scheduler=cluster.scheduler_address)
    assert {r.status for r in rows} == {"verified"}, rows
    with h5py.File(out) as f:
        assert set(f["primitives"]) == {"zmp_shift_to_left_L0.200", "zmp_shift_to_right_L0.200"}


@pytest.mark.slow
def test_dask_worker_with_its_own_cache_joins_the_drivers_gait(tmp_path):
    """A Dask worker whose cache is not the driver's (a machine without a shared file system;
    the compiled functions shared, so nothing is compiled twice) builds a
    moving gait and every primitive that joins it: the cycle travels with the tasks as data,
    and the driver restores it into its own cache from the stored entries.
    Before, the driver looked for the worker's cycle in its own cache and skipped the start and
    both stops ("its gait's cycle failed").
    """
    import os

    distributed = pytest.importorskip("distributed")
    from test_cyclic import _library_toml

    folder = tmp_path / "lib"
    folder.mkdir()
    for f in ("robot.toml", "tulip.urdf"):
        shutil.copy(PROBLEMS / "tulip" / f, folder / f)
    toml = _library_toml()
    assert "step_lengths = [0.2, 0.3]" in toml  # the two gaits of test_cyclic's library
    toml = toml.replace("step_lengths = [0.2, 0.3]", "step_lengths = [0.2]")
    toml = toml[: toml.index("[moving.turning]")]  # one gait, no turns
    (folder / "library.toml").write_text(toml)
    # the worker's own cache; the compiled functions stay shared (WPSYNTH_COMPILED_CACHE)
    worker_cache = tmp_path / "worker-cache"
    driver_gaits = Path(os.environ["WPSYNTH_CACHE"]) / "gaits"
    out = tmp_path / "dask.h5"
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
        dashboard_address=None, env={"WPSYNTH_CACHE": str(worker_cache)},
    ) as cluster:  # fmt: skip
        rows = build_library(folder, out, scheduler=cluster.scheduler_address, log=lambda m: None)
    assert {r.status for r in rows} == {"verified"}, rows
    assert any((worker_cache / "gaits").glob("cycle_left_L0.200-*.npz"))  # solved there
    assert any(driver_gaits.glob("cycle_left_L0.200-*.npz"))  # restored from the database
    with open_database(out) as db:  # every moving join holds in the stored file, recomputed
        names = set(db.names())
        prims = [db.primitive(n) for n in names]
    assert {"walk_start_left_L0.200", "walk_stop_left_L0.200_from_touchdown"} <= names
    joins = 0
    for a in prims:
        for b in prims:
            if a.end_flag == b.start_flag and a.end_flag.startswith("walk["):
                for k in range(3):  # positions, velocities, accelerations
                    qa = a.joints.evaluate(np.array([a.duration]), k)[0]
                    qb = b.joints.evaluate(np.array([0.0]), k)[0]
                    assert np.abs(qa - qb).max() < 1e-9, (a.name, b.name, k)
                joins += 1
    assert joins >= 4


def test_corrupted_database_is_a_clear_error(tmp_path, capsys):
    bad = tmp_path / "bad.h5"
    bad.write_bytes(b"\x89HDF\r\n\x1a\n" + b"\0" * 100)
    assert main(["ls", str(bad)]) != 0
    err = capsys.readouterr().err
    assert str(bad) in err and len(err.strip().splitlines()) == 1


def test_explicit_specs_win_over_mirror_images():
    from wpsynth.library.build import folder_specs, specs_to_mirror

    talos = folder_specs(PROBLEMS / "talos")
    names = {s.name for s in talos}
    assert {"zmp_shift_to_left_L0.200", "zmp_shift_to_right_L0.200"} <= names
    m = specs_to_mirror(talos)
    assert "zmp_shift_to_left_L0.200" not in m and "zmp_shift_to_right_L0.200" not in m
    assert "step_left_L0.200" in m  # no explicit right step: mirrored
    tulip = folder_specs(PROBLEMS / "tulip")
    assert specs_to_mirror(tulip) == {s.name for s in tulip}


def test_continuation_order_chains_each_family_from_its_middle():
    from wpsynth.library.build import continuation_order, folder_specs

    order = continuation_order(folder_specs(PROBLEMS / "tulip"))
    # steps 0.10 ... 0.30: 0.20 cold, then outwards one length at a time
    assert order["step_left_L0.100"] == "step_left_L0.150"
    assert order["step_left_L0.150"] == "step_left_L0.200"
    assert order["step_left_L0.300"] == "step_left_L0.250"
    assert "step_left_L0.200" not in order
    # transitions up and down are families of their own
    assert order["transition_left_L0.250_to_L0.300"] == "transition_left_L0.200_to_L0.250"
    assert order["transition_left_L0.300_to_L0.250"] == "transition_left_L0.250_to_L0.200"
    # cycles and turn closings define moving joins: never continued; nor lone turning steps
    assert not [n for n in order if n.startswith("cycle_") or "yaw" in n or "_w0." in n]
    assert all(order[n].split("_L")[0] == n.split("_L")[0] for n in order)


@pytest.mark.slow
def test_build_with_continuation_stores_verified_continued_entries(tmp_path):
    folder = _tiny(tmp_path, '["zmp_shift"]')
    lib = folder / "library.toml"
    lib.write_text(lib.read_text().replace("step_lengths = [0.2]", "step_lengths = [0.18, 0.2]"))
    # a cold build first fills the cache of solved primitives: a continued family is solved
    # all the same (its members need their neighbour's raw result)
    assert {r.status for r in build_library(folder, tmp_path / "cold.h5", workers=2)} == {
        "verified"
    }
    out = tmp_path / "cont.h5"
    rows = build_library(folder, out, workers=2, continuation=True)
    assert {r.status for r in rows} == {"verified"}, rows
    with h5py.File(out) as f:
        starts = {n: f["primitives"][n].attrs["solver_start"] for n in f["primitives"]}
    assert starts["zmp_shift_to_left_L0.180"] == "default"
    assert starts["zmp_shift_to_left_L0.200"] == "continued from zmp_shift_to_left_L0.180"
    with open_database(out) as db:  # read back into the primitive's stats
        assert (
            db.primitive("zmp_shift_to_left_L0.200").stats["start"]
            == starts["zmp_shift_to_left_L0.200"]
        )


@pytest.mark.slow
def test_a_cache_that_cannot_be_written_costs_no_solution(built_db, monkeypatch, capsys):
    """A failed write of the cache of solved primitives (read-only, full) is one warning line;
    nothing half-written is left and the file stored before is untouched."""
    from wpsynth import files
    from wpsynth.library.solved import _file, load_solved, solved_key, store_solved
    from wpsynth.model.robot import load_robot
    from wpsynth.motion.mirror import mirror_name
    from wpsynth.synthesis.spec import parse_spec

    folder, ref, _ = built_db
    with open_database(ref) as db:
        prims = [db.primitive(n) for n in ("step_left_L0.200", mirror_name("step_left_L0.200"))]
    spec = parse_spec(prims[0].spec_text, str(folder / "library.toml"))
    biped = load_robot(spec.robot_path)
    f = _file(spec, solved_key(spec, biped, True))
    assert store_solved(spec, biped, True, prims)
    before = f.read_bytes()

    def full(src, dst):
        raise OSError(28, "No space left on device", str(dst))

    monkeypatch.setattr(files.os, "replace", full)
    assert not store_solved(spec, biped, True, prims)
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(f) in err and "No space left on device" in err
    assert f.read_bytes() == before and not list(f.parent.glob(f"{f.name}.tmp-*"))
    monkeypatch.undo()
    assert load_solved(spec, biped, True) is not None


@pytest.mark.parametrize(
    ("table", "edit", "field", "why"),
    [
        ("phases.swing", ("samples = ", "sample = "), "phases.swing.sample", "unknown field"),
        ("moving.phases.shift", ("samples = 13", ""), "moving.phases.shift.samples", "missing"),
        (
            "moving.start.phases.shift",
            ("samples = 17", "samples = 17.5"),
            "moving.start.phases.shift.samples",
            "expected an integer",
        ),
        ("moving.start.phases.shift", ("duration = ", "duration = '0.05' #"), None, "a number"),
    ],
)
def test_a_bad_phase_table_of_a_library_file_is_one_error_line(tmp_path, table, edit, field, why):
    """Every phase table of a library file is checked where it is read: a missing, unknown or
    mistyped field is a SpecError naming the file and the field (it was a KeyError)."""
    from wpsynth.errors import SpecError

    src = PROBLEMS / ("tulip/library.toml" if table.startswith("phases") else "talos/moving.toml")
    robot = (src.parent / "robot.toml").as_posix()
    text = src.read_text().replace('robot = "robot.toml"', f'robot = "{robot}"')
    head = f"[{table}]\n"
    i = text.index(head) + len(head)
    j = text.find("\n[", i)
    body = text[i:j] if j >= 0 else text[i:]
    assert edit[0] in body, (table, body)
    f = tmp_path / "library.toml"
    f.write_text(text[:i] + body.replace(edit[0], edit[1], 1) + (text[j:] if j >= 0 else ""))
    with pytest.raises(SpecError, match=why) as err:
        expand_library(f)
    assert str(f) in str(err.value) and (field or table) in str(err.value)
    assert "\n" not in str(err.value)
