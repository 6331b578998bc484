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
