"""The public API: every name of ``wpsynth.__all__`` resolves to the object its defining module
has, the list is sorted, and ``import wpsynth`` alone loads neither CasADi nor MuJoCo."""

from __future__ import annotations

import importlib
import subprocess
import sys

import wpsynth


def test_all_is_sorted_and_every_name_resolves():
    assert list(wpsynth.__all__) == sorted(wpsynth.__all__)
    for name in wpsynth.__all__:
        obj = getattr(wpsynth, name)
        where = getattr(obj, "__module__", None)
        if where and where.startswith("wpsynth."):
            assert getattr(importlib.import_module(where), name) is obj, name
    assert set(dir(wpsynth)) >= set(wpsynth.__all__)


def test_unknown_name_is_an_attribute_error():
    try:
        wpsynth.no_such_thing  # noqa: B018
    except AttributeError as exc:
        assert "no_such_thing" in str(exc)
    else:
        raise AssertionError("no AttributeError")


def test_import_is_light():
    code = "import sys, wpsynth; print('casadi' in sys.modules, 'mujoco' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]


def test_the_old_names_warn_and_return_the_new_objects():
    """Every name renamed for "one word per concept" (docs/design.md, *Names*) still resolves,
    with a DeprecationWarning that names its new spelling, to the very object of its new home."""
    import pytest

    import wpsynth.check.walk as check_walk
    import wpsynth.errors as errors
    import wpsynth.walk.walk as walk
    import wpsynth.walk.walk_file as walk_file

    old_to_new = {
        (wpsynth, "Gait"): walk.Walk,
        (wpsynth, "GaitError"): errors.WalkError,
        (wpsynth, "build_gait"): walk.build_walk,
        (wpsynth, "read_gait"): walk_file.read_walk,
        (errors, "GaitError"): errors.WalkError,
        (importlib.import_module("wpsynth.walk.gait"), "Gait"): walk.Walk,
        (importlib.import_module("wpsynth.walk.gait"), "to_world"): walk.to_world,
        (importlib.import_module("wpsynth.walk.gait_file"), "GaitFile"): walk_file.WalkFile,
        (importlib.import_module("wpsynth.check.gait"), "gait_checks"): check_walk.walk_checks,
    }
    for (module, name), new in old_to_new.items():
        with pytest.warns(DeprecationWarning, match=new.__name__):
            assert getattr(module, name) is new, (module.__name__, name)


def test_simulate_still_takes_gait_for_walk():
    from wpsynth.cli import build_parser

    args = build_parser().parse_args(["simulate", "x.h5", "--gait", "a", "--walk", "b"])
    assert args.gait == ["a"] and args.walk == ["b"]
