"""The README's Python example runs as a doctest (issue 24): robot, spec, solve, verify, store
and plan through the public API; ``database/tulip.h5`` is the small real library of the
``walk_db`` fixture, ``step.h5`` a temporary file."""

from __future__ import annotations

import doctest
import os
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("walk")]


def _example() -> str:
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```pycon\n(.*?)```", text, flags=re.S)
    assert len(blocks) == 1, "the README has one Python example"
    return blocks[0]


def test_readme_example_runs(walk_db, tmp_path, monkeypatch):
    example = _example()
    assert "near = spec.with_changes(step_length=0.15)" in example
    example = example.replace('"database/tulip.h5"', repr(str(walk_db)))
    example = example.replace('"step.h5"', repr(str(tmp_path / "step.h5")))
    monkeypatch.chdir(ROOT)
    monkeypatch.setenv("OMP_NUM_THREADS", os.environ.get("OMP_NUM_THREADS", "1"))
    test = doctest.DocTestParser().get_doctest(example, {}, "README.md", "README.md", 0)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0 and result.attempted >= 10, result
