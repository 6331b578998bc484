"""The build's retry of a gait (issue 25): a cycle that fails from every start of its first
attempt is sent once more, with ``retry``, after every other gait has finished, and nothing of
its first attempt is written; its dependents wait for it and are skipped only if it fails
again. Driven with an in-process pool and a worker that records its calls (no solves)."""

from __future__ import annotations

import shutil
from concurrent.futures import Future

import numpy as np
import pytest
from test_cyclic import _library_toml

import wpsynth.library.build as build
from wpsynth.motion.primitive import PrimitiveKind
from wpsynth.synthesis.compiled import CompiledRobot

PROBLEMS = build.Path(__file__).resolve().parents[1] / "problems"


class _InlinePool:
    def __init__(self, workers, scheduler):
        pass

    def submit(self, fn, *args):
        fut = Future()
        fut.set_result(fn(*args))
        return fut

    def first_completed(self, futures):
        return next(iter(futures))

    def close(self):
        pass


def _moving_library(tmp_path):
    """A folder with TULip's robot and test_cyclic's small moving library (two gaits)."""
    folder = tmp_path / "lib"
    folder.mkdir()
    for f in ("robot.toml", "tulip.urdf"):
        shutil.copy(PROBLEMS / "tulip" / f, folder / f)
    (folder / "library.toml").write_text(_library_toml())
    return folder


def test_a_failed_gait_is_solved_again_after_the_others(tmp_path, monkeypatch):
    folder = _moving_library(tmp_path)
    calls = []

    def worker(spec, mirror, neighbour, reuse, retry, gaits=(), start_from=None):
        calls.append((spec.name, retry))
        st = {"status": "Infeasible_Problem_Detected", "iterations": 7, "wall": 0.0}
        return [build.EntryRecord(None, st, name=spec.name)]

    monkeypatch.setattr(build, "WorkerPool", _InlinePool)
    monkeypatch.setattr(build, "synthesise_in_worker", worker)
    monkeypatch.setattr(CompiledRobot, "ensure", lambda self, kinds: 0.0)
    rows = build.build_library(folder, tmp_path / "out.h5", workers=1, log=lambda m: None)
    cycles = [n for n, _ in calls if n.startswith("cycle_")]
    # both gaits tried once, then each again with retry, after the other's first attempt
    assert [c for c, r in calls if not r] == cycles[:2]
    assert sorted(c for c, r in calls if r) == sorted(cycles[:2])
    assert len(calls) == 4, calls
    first_retry = next(i for i, (_, r) in enumerate(calls) if r)
    assert first_retry == 2  # no retry before every gait had its first attempt
    by_name = {r.name: r.status for r in rows}
    assert all(by_name[c].startswith("FAILED") for c in cycles[:2])
    skipped = [n for n, s in by_name.items() if s.startswith("SKIPPED")]
    specs = build.folder_specs(folder)
    assert len(skipped) == sum(s.kind is not PrimitiveKind.CYCLE for s in specs)


def test_a_failed_entry_is_solved_again_from_its_nearest_verified_length(tmp_path, monkeypatch):
    """A static step whose own starts fail waits until its family (the steps of other lengths)
    has finished and is sent once more, starting from the verified step of the nearest length;
    an entry whose family has nothing verified fails without a second send."""
    from types import SimpleNamespace

    from test_library import TINY

    import wpsynth.library.store as store

    folder = tmp_path / "lib"
    folder.mkdir()
    robot = (PROBLEMS / "tulip" / "robot.toml").as_posix()
    text = TINY.format(robot=robot, kinds='["step", "zmp_shift"]')
    (folder / "library.toml").write_text(
        text.replace("step_lengths = [0.2]", "step_lengths = [0.1, 0.2, 0.3]")
    )
    calls = []
    report = SimpleNamespace(
        passed=True, to_dict=dict, mechanical_energy=1.0, min_zmp_margin=0.01, failures=list
    )

    def worker(spec, mirror, neighbour, reuse, retry, gaits=(), start_from=None):
        calls.append((spec.name, getattr(start_from, "name", None)))
        st = {"status": "Solve_Succeeded", "iterations": 7, "wall": 0.0}
        # the 0.30 m step fails from its own starts; the ZMP shifts at every length
        fails = spec.name == "step_left_L0.300" and start_from is None
        fails |= spec.name.startswith("zmp_shift")
        if fails:
            st = {**st, "status": "Maximum_Iterations_Exceeded"}
            return [build.EntryRecord(None, st, name=spec.name)]
        prim = SimpleNamespace(name=spec.name)
        return [build.EntryRecord(prim, st, None, report, True)]

    monkeypatch.setattr(build, "WorkerPool", _InlinePool)
    monkeypatch.setattr(build, "synthesise_in_worker", worker)
    monkeypatch.setattr(CompiledRobot, "ensure", lambda self, kinds: 0.0)
    monkeypatch.setattr(store, "write_primitives", lambda *a, **k: None)
    rows = build.build_library(
        folder, tmp_path / "out.h5", workers=1, mirror=False, log=lambda m: None
    )
    status = {r.name: r.status for r in rows}
    again = [(n, s) for n, s in calls if s is not None]
    assert again == [("step_left_L0.300", "step_left_L0.200")], calls
    assert status["step_left_L0.300"] == "verified"
    shifts = [n for n in status if n.startswith("zmp_shift")]
    assert shifts and all(status[n].startswith("FAILED") for n in shifts)
    assert sum(n == "zmp_shift_to_left_L0.100" for n, _ in calls) == 1  # not sent again
    assert len(rows) == len(status)  # one row per entry, the first attempts not counted


def test_a_restart_whose_family_waits_on_a_failed_gait_is_not_skipped(tmp_path, monkeypatch):
    """The 0.30 m gait fails, so its stops are never sent; the 0.20 m stop from touch-down,
    whose own starts fail, waits for its family (both stops) and is sent once more when
    nothing else can run, not SKIPPED as if its own gait had failed (iCub's 0.21 m stop waited
    for the 0.25 m one). Nothing of its family verified: it fails with its own evidence."""
    import wpsynth.library.store as store
    import wpsynth.synthesis.cycle as cycle

    folder = _moving_library(tmp_path)
    calls = []
    stop = "walk_stop_left_L0.200_from_touchdown"

    def worker(spec, mirror, neighbour, reuse, retry, gaits=(), start_from=None):
        calls.append(spec.name)
        st = {"status": "Maximum_Iterations_Exceeded", "iterations": 7, "wall": 0.0}
        if spec.name == "cycle_left_L0.300" or spec.name == stop:
            return [build.EntryRecord(None, st, name=spec.name)]
        rep = SimpleNamespace(passed=True, to_dict=dict, mechanical_energy=1.0,
                              min_zmp_margin=0.01, failures=list)  # fmt: skip
        ok = {**st, "status": "Solve_Succeeded"}
        return [build.EntryRecord(SimpleNamespace(name=spec.name), ok, None, rep, True)]

    from types import SimpleNamespace

    monkeypatch.setattr(build, "WorkerPool", _InlinePool)
    monkeypatch.setattr(build, "synthesise_in_worker", worker)
    monkeypatch.setattr(CompiledRobot, "ensure", lambda self, kinds: 0.0)
    monkeypatch.setattr(store, "write_primitives", lambda *a, **k: None)
    monkeypatch.setattr(cycle, "is_cycle_cached", lambda c: abs(c.step_length - 0.2) < 1e-9)
    monkeypatch.setattr(build, "restore_cycle", lambda *a: None)  # nothing was written
    monkeypatch.setattr(build, "restore_turn_closing", lambda *a: None)
    rows = build.build_library(
        folder, tmp_path / "out.h5", workers=1, mirror=False, log=lambda m: None
    )
    status = {r.name: r.status for r in rows}
    assert status[stop].startswith("FAILED") and "Maximum_Iterations" in status[stop], status
    assert status["walk_stop_left_L0.300_from_touchdown"].startswith("SKIPPED")
    assert calls.count(stop) == 1  # nothing of its family verified: not sent a second time


def test_solve_from_tries_its_starts_then_refines_the_failed_phase(monkeypatch):
    """The policy, with the solves stubbed: a start that does not solve, one that solves but
    fails a torque check inside the swing, then the refinement: the swing alone gets 1.5 x its
    samples (rounded up), started from the failed solution's joints; the walls add up."""
    from types import SimpleNamespace

    import wpsynth.library.solving as solving
    from problems import small_step_spec
    from wpsynth.check.report import CheckResult

    spec = small_step_spec("tulip")
    T = [spec.phases[n].duration for n in ("pre_swing", "swing", "post_swing")]
    times = np.concatenate([[0.0], np.cumsum(T)])
    calls = []

    def report(passed: bool, where: float):
        c = CheckResult("joint_torque", 1.04, 1.005, passed, "x limit", where)
        return SimpleNamespace(passed=passed, checks={"joint_torque": c}, failures=list)

    def fake(s, **start):
        calls.append((s, start))
        prim = SimpleNamespace(name=s.name, phase_times=times, stats={"start": str(start)})
        st = {"status": "Solve_Succeeded", "iterations": 1, "wall": 1.0, "found": True}
        if len(calls) == 1:  # the default guess: not solved
            return solving.EntryRecord(prim, {**st, "found": False})
        mid_swing = 0.5 * (times[1] + times[2])
        return solving.EntryRecord(prim, st, None, report(len(calls) == 3, mid_swing), True)

    monkeypatch.setattr(solving, "solved_and_verified", fake)
    rec = solving.solve_from(spec, [{}, {"task_space": True}])
    assert rec.ok and len(calls) == 3
    finer, start = calls[2]
    assert start["guess"].name == spec.name  # the failed solution's joints
    samples = {n: p.samples for n, p in spec.phases.items()}
    assert {n: p.samples for n, p in finer.phases.items()} == {
        **samples,
        "swing": int(np.ceil(1.5 * samples["swing"])),
    }
    assert rec.stats["wall"] == 3.0
    # the start it won over is evidence: its start and its status
    assert rec.stats["tried"] == [f"{ {} }: Solve_Succeeded"]
    assert rec.prim.stats["start"] == str({"task_space": True})  # the start it refined
    assert (
        rec.prim.stats["refined"]
        == f"swing: {samples['swing']} -> {finer.phases['swing'].samples} samples"
    )


def test_solve_from_refines_the_start_that_joins_not_an_image_that_does_not(monkeypatch):
    """A mirror image that does not join its flags (``first``) and a re-solve that joins but
    fails a torque check inside the swing: the re-solve is the one refined, and passes."""
    from types import SimpleNamespace

    import wpsynth.library.solving as solving
    from problems import small_step_spec
    from wpsynth.check.report import CheckResult

    spec = small_step_spec("tulip")
    T = [spec.phases[n].duration for n in ("pre_swing", "swing", "post_swing")]
    times = np.concatenate([[0.0], np.cumsum(T)])
    mid_swing = 0.5 * (times[1] + times[2])
    st = {"status": "Solve_Succeeded", "iterations": 1, "wall": 1.0, "found": True}

    def report(passed: bool):
        c = CheckResult("joint_torque", 1.04, 1.005, passed, "x limit", mid_swing)
        return SimpleNamespace(passed=passed, checks={"joint_torque": c}, failures=list)

    def prim(label):
        return SimpleNamespace(name=spec.name, phase_times=times, stats={"start": label})

    image = solving.EntryRecord(prim("image"), st, None, report(True), joins=False)
    calls = []

    def fake(s, **start):
        calls.append(start)
        if len(calls) == 1:  # the re-solve from the image: joins, fails a torque in the swing
            return solving.EntryRecord(prim("own joints"), st, None, report(False), True)
        assert start["guess"].stats["start"] == "own joints"  # the refinement starts from it
        return solving.EntryRecord(prim("refined"), st, None, report(True), True)

    monkeypatch.setattr(solving, "solved_and_verified", fake)
    rec = solving.solve_from(spec, [{"guess": image.prim}], first=image)
    assert rec.ok and len(calls) == 2


@pytest.mark.parametrize("check, more_degree", [("joint_torque", 0), ("contact_slide", 2)])
def test_refinement_raises_the_degree_where_a_held_contact_moves(check, more_degree):
    """A failed torque between samples gets more samples; a held corner that slides between
    them gets more samples and two more degrees in its phase (only there)."""
    from types import SimpleNamespace

    import wpsynth.library.solving as solving
    from problems import small_step_spec
    from wpsynth.check.report import CheckResult

    spec = small_step_spec("tulip")
    T = [spec.phases[n].duration for n in ("pre_swing", "swing", "post_swing")]
    times = np.concatenate([[0.0], np.cumsum(T)])
    mid_post = 0.5 * (times[2] + times[3])
    c = CheckResult(check, 0.104, 0.1, False, "mm", mid_post)
    rec = solving.EntryRecord(
        SimpleNamespace(phase_times=times), {}, None, SimpleNamespace(checks={check: c}), True
    )
    finer = solving.refined_spec(spec, rec)
    for name, p in spec.phases.items():
        q = finer.phases[name]
        hit = name == "post_swing"
        assert q.samples == (int(np.ceil(1.5 * p.samples)) if hit else p.samples), name
        assert q.degree == p.degree + (more_degree if hit else 0), name


@pytest.mark.parametrize("kind, raised", [("mid-air", True), ("landing", False)])
def test_refinement_raises_the_swing_height_where_a_corner_dips_in_mid_air(kind, raised):
    """A swing corner that dips into the landing band between samples and leaves it again (the
    dense check's ``mid-air`` stretch) gets twice the swing height; a slow final approach
    (``landing``) only more samples and degree."""
    from types import SimpleNamespace

    import wpsynth.library.solving as solving
    from problems import small_step_spec
    from wpsynth.check.report import CheckResult

    spec = small_step_spec("tulip")
    T = [spec.phases[n].duration for n in ("pre_swing", "swing", "post_swing")]
    times = np.concatenate([[0.0], np.cumsum(T)])
    detail = f"left corner 2, {kind}, 0.851-0.861 s, lowest 0.95 mm"
    mid_swing = 0.5 * (times[1] + times[2])
    c = CheckResult("landing_travel", 4.7, 0.5, False, "mm", mid_swing, detail=detail)
    rec = solving.EntryRecord(
        SimpleNamespace(phase_times=times), {}, None,
        SimpleNamespace(checks={"landing_travel": c}), True,
    )  # fmt: skip
    finer = solving.refined_spec(spec, rec)
    assert finer.swing_height == pytest.approx(2 * spec.swing_height if raised else 1e-3)
    assert finer.phases["swing"].degree == spec.phases["swing"].degree + 2


def test_the_twin_of_a_refined_primitive_starts_at_its_discretisation():
    """A guess refined for a sliding contact (degree + 2, samples x 1.5, twice) starts its twin
    at the discretisation the refinement gave, not at the library's lower degree (iCub's right
    ZMP shifts raised ``ValueError`` from the refined left shift's mirror image); phases the
    guess did not refine keep the spec's, and an unrefined guess leaves the spec as it is."""
    from types import SimpleNamespace

    import wpsynth.library.solving as solving
    from problems import small_step_spec

    spec = small_step_spec("tulip")
    once = solving._with_phases(
        spec, {**spec.phases, "swing": solving._finer(spec.phases["swing"], True)}
    )
    twice = solving._with_phases(
        once, {**once.phases, "swing": solving._finer(once.phases["swing"], True)}
    )
    n = {k: spec.phases[k] for k in ("pre_swing", "swing", "post_swing")}
    degrees = [n["pre_swing"].degree, twice.phases["swing"].degree, n["post_swing"].degree]
    assert degrees[1] == n["swing"].degree + 4
    coefficients = [np.zeros((d + 1, 3)) for d in degrees]
    guess = SimpleNamespace(joints=SimpleNamespace(coefficients=coefficients))
    finer = solving.as_fine_as(spec, guess)
    assert finer == twice
    assert finer.phases["swing"].samples == int(np.ceil(np.ceil(1.5 * n["swing"].samples) * 1.5))
    assert finer.phases["pre_swing"] == n["pre_swing"]
    same = SimpleNamespace(
        joints=SimpleNamespace(coefficients=[np.zeros((p.degree + 1, 3)) for p in n.values()])
    )
    assert solving.as_fine_as(spec, same) is spec


def test_a_worker_that_raises_fails_its_entry_only(tmp_path, monkeypatch):
    """A task whose worker raises (a programming error, a lost cache entry) is a failed entry
    with the error in its row; the build finishes the other entries."""
    from types import SimpleNamespace

    from test_library import TINY

    import wpsynth.library.store as store

    class _Pool(_InlinePool):
        def submit(self, fn, *args):
            fut = Future()
            try:
                fut.set_result(fn(*args))
            except Exception as exc:  # noqa: BLE001 - what a process pool's future holds
                fut.set_exception(exc)
            return fut

    folder = tmp_path / "lib"
    folder.mkdir()
    robot = (PROBLEMS / "tulip" / "robot.toml").as_posix()
    (folder / "library.toml").write_text(TINY.format(robot=robot, kinds='["step", "zmp_shift"]'))
    report = SimpleNamespace(
        passed=True, to_dict=dict, mechanical_energy=1.0, min_zmp_margin=0.01, failures=list
    )

    def worker(spec, mirror, neighbour, reuse, retry, gaits=(), start_from=None):
        if spec.name.startswith("zmp_shift"):
            raise LookupError("the cycle is not solved yet")
        st = {"status": "Solve_Succeeded", "iterations": 7, "wall": 0.0}
        return [build.EntryRecord(SimpleNamespace(name=spec.name), st, None, report, True)]

    monkeypatch.setattr(build, "WorkerPool", _Pool)
    monkeypatch.setattr(build, "synthesise_in_worker", worker)
    monkeypatch.setattr(CompiledRobot, "ensure", lambda self, kinds: 0.0)
    monkeypatch.setattr(store, "write_primitives", lambda *a, **k: None)
    logged = []
    rows = build.build_library(folder, tmp_path / "out.h5", workers=1, mirror=False,
                               log=logged.append)  # fmt: skip
    status = {r.name: r.status for r in rows}
    assert status["step_left_L0.200"] == "verified"
    shift = next(n for n in status if n.startswith("zmp_shift"))
    assert status[shift] == "FAILED (worker error: LookupError)"
    assert any("LookupError: the cycle is not solved yet" in m for m in logged)


def test_a_foot_that_failed_starts_from_its_twins_mirror_image(monkeypatch):
    """A robot that is not mirror-symmetric: the left ZMP shift fails from every start, the
    right one is solved on its own and passes; the left is solved once more from the right's
    mirror image (G1's 0.30 m shift), and a failure of that keeps the first record."""
    from types import SimpleNamespace

    import wpsynth.library.solved as solved
    import wpsynth.library.worker as worker
    import wpsynth.motion.mirror as mirror
    from problems import small_step_spec
    from wpsynth.library.solving import EntryRecord

    spec = small_step_spec("tulip").with_changes(kind=PrimitiveKind.ZMP_SHIFT)
    syn = SimpleNamespace(biped=SimpleNamespace(is_mirror_symmetric=False))
    st = {"status": "Solve_Succeeded", "iterations": 1, "wall": 1.0, "found": True}
    ok = SimpleNamespace(passed=True, checks={}, failures=list)

    def record(label, passed):
        prim = SimpleNamespace(name=label, stats={"start": label})
        stats = st if passed else {**st, "status": "Maximum_Iterations_Exceeded"}
        return EntryRecord(prim, dict(stats), None, ok if passed else None, True)

    calls = []
    for image_passes in (True, False):
        calls.clear()

        def solve_from(s, starts, first=None, image_passes=image_passes):
            calls.append((s.swing, [sorted(x) for x in starts]))
            if s.swing is spec.swing:  # the left: only from the image, if at all
                guess = starts[0].get("guess")
                return record("from image", image_passes and guess == "image of right")
            return record("right", True)

        monkeypatch.setattr(worker, "solve_from", solve_from)
        monkeypatch.setattr(worker, "synthesizer_for", lambda s: syn)
        monkeypatch.setattr(worker, "solve_verified", lambda s, nb: record("left", False))
        monkeypatch.setattr(worker, "_paired_opening", lambda s, syn: None)
        monkeypatch.setattr(mirror, "mirror_primitive", lambda p, b: f"image of {p.name}")
        monkeypatch.setattr(solved, "store_solved", lambda *a: None)
        left, right = worker.synthesise_in_worker(spec, mirror=True)
        assert right.ok and right.prim.name == "right"
        assert calls[-1] == (spec.swing, [["guess"]])  # the retry, after the right
        assert left.ok is image_passes
        assert left.stats["wall"] == 2.0
        if not image_passes:
            assert left.prim.name == "left" and "mirror image of" in left.stats["tried"][-1]


def test_a_turn_pair_tries_its_starts_in_order_and_keeps_the_first_that_verifies(monkeypatch):
    """``_with_its_opening``: the mirror images of the other foot's pair first (both given),
    then the closing's own solution with the opening's image, then with the gait's straight
    half; the first pair whose halves verify is kept, and when none does the closing alone is,
    its ``tried`` naming each pair and why it failed."""
    from types import SimpleNamespace

    import wpsynth.library.worker as worker
    from problems import small_step_spec
    from wpsynth.library.solving import EntryRecord

    closing = small_step_spec("tulip").with_changes(
        kind=PrimitiveKind.TRANSITION, moving=True, from_yaw=-8.0, to_step_length=0.2
    )
    alone = EntryRecord(
        SimpleNamespace(name="alone"),
        {"wall": 1.0},
        None,
        SimpleNamespace(passed=True, failures=list),
        True,
    )
    images = (SimpleNamespace(name="closing image"), SimpleNamespace(name="opening image"))
    straight = SimpleNamespace(name="straight half")
    monkeypatch.setattr(worker, "_straight_half", lambda opening, syn: straight)
    for keep in (0, 1, 2, None):
        calls = []

        def pair(c, o, syn, guesses, wall, keep=keep, calls=calls):
            calls.append(tuple(g.name for g in guesses))
            if len(calls) - 1 == keep:
                return EntryRecord(SimpleNamespace(name="pair"), {"wall": wall}), "", wall + 1
            return None, f"failed {len(calls)}", wall + 1

        monkeypatch.setattr(worker, "_pair_refined", pair)
        rec = worker._with_its_opening(closing, None, alone, images[1], images[0])
        order = [("closing image", "opening image"), ("alone", "opening image"),
                 ("alone", "straight half")]  # fmt: skip
        assert calls == order[: 3 if keep is None else keep + 1]
        if keep is None:
            assert rec is alone and rec.stats["wall"] == 4.0
            assert [t.split(": ")[0] for t in rec.stats["tried"]] == [
                "with its opening as one NLP from mirror images of the left pair",
                "with its opening as one NLP from opening image",
                "with its opening as one NLP from straight half",
            ]
        else:
            assert rec.prim.name == "pair" and len(rec.stats["tried"]) == 1 + keep


def test_a_solve_that_fails_on_its_held_contacts_gets_more_degree_there():
    """A failed solve (no report) whose largest violations name the other sole's flat rows: its
    FLAT phases get HELD_DEGREE more degree, no other phase; violations of other families, or
    a solve that solved, give None."""
    from types import SimpleNamespace

    import wpsynth.library.solving as solving
    from problems import small_shift_spec, small_step_spec

    shift, step = small_shift_spec("tulip"), small_step_spec("tulip")

    def failed(violated):
        return solving.EntryRecord(None, {"violated": violated}, None, None, True)

    text = ["lift_q", "flat3", "zmp"]
    for spec in (shift, step):
        finer = solving.held_contact_spec(spec, failed(text))
        if spec is step:  # no FLAT phase: pre-swing holds the toe, post-swing the heel
            assert finer is None
            continue
        (name,) = spec.phases
        assert finer.phases[name].degree == spec.phases[name].degree + solving.HELD_DEGREE
        assert finer.phases[name].samples == spec.phases[name].samples
    heel = solving.held_contact_spec(step, failed(["heel_band"]))
    assert [n for n in step.phases if heel.phases[n].degree != step.phases[n].degree] == [
        "post_swing"
    ]
    assert solving.held_contact_spec(step, failed(["zmp"])) is None
    solved = solving.EntryRecord(None, {"violated": text}, None, SimpleNamespace(), True)
    assert solving.held_contact_spec(step, solved) is None
