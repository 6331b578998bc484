"""The build's retry of a gait (issue 25): a cycle that fails from every start of its first
attempt is sent once more, with ``retry``, after every other gait has finished, and nothing of
its first attempt is written; its dependents wait for it and are skipped only if it fails
again. Driven with an in-process pool and a worker that records its calls (no solves)."""

from __future__ import annotations

import shutil
from concurrent.futures import Future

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


def test_a_failed_gait_is_solved_again_after_the_others(tmp_path, monkeypatch):
    folder = tmp_path / "lib"
    folder.mkdir()
    for f in ("robot.toml", "tulip.urdf"):
        shutil.copy(PROBLEMS / "tulip" / f, folder / f)
    (folder / "library.toml").write_text(_library_toml())
    calls = []

    def worker(spec, mirror, neighbour, reuse, retry, gaits=()):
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
