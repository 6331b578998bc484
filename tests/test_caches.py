"""``wpsynth cache``: what the caches hold, and ``--prune`` deletes exactly what this code can
never use (entries of other code, unreadable ones, old left-overs of interrupted writes).
"""

from __future__ import annotations

import json
import os
import time

import numpy as np

from wpsynth.cli import main
from wpsynth.library import solved
from wpsynth.synthesis import compiled


def _entry(root, name, key=None, manifest=True):
    d = root / name
    d.mkdir(parents=True)
    (d / "eval.so").write_bytes(b"\0" * 1000)
    if manifest:
        (d / "manifest.json").write_text(json.dumps({"key": key, "sha256": {}}))
    return d


def test_prune_deletes_exactly_the_unusable_entries(tmp_path, monkeypatch, capsys):
    cache, comp = tmp_path / "cache", tmp_path / "compiled"
    monkeypatch.setenv("WPSYNTH_CACHE", str(cache))
    monkeypatch.setenv("WPSYNTH_COMPILED_CACHE", str(comp))
    tool = compiled._toolchain_key()  # noqa: SLF001 - the key of this code, as the cache sees it
    current = {"robot": "some robot not loaded here", "stance": "left", "k": "0", **tool}
    keep = [_entry(comp, "wps_left_k0-current", current)]
    drop = [
        _entry(comp, "wps_left_k0-old-code", {**current, "source": "another source"}),
        _entry(comp, "wps_left_k0-old-casadi", {**current, "casadi": "3.0.0"}),
        _entry(comp, "wps_left_k2-no-manifest", manifest=False),
    ]
    old = time.time() - 2 * 3600
    left_over = comp / ".wps_left_k4-abc123"
    left_over.mkdir()
    os.utime(left_over, (old, old))
    drop.append(left_over)
    keep.append(comp / ".wps_left_k4-young")  # a compile under way
    keep[-1].mkdir()

    sv = cache / "solved"
    sv.mkdir(parents=True)
    code = solved._code_digest()  # noqa: SLF001
    np.savez(sv / "step_left_L0.200-aaaa.npz", key="k", code=code, count=1)
    keep.append(sv / "step_left_L0.200-aaaa.npz")
    np.savez(sv / "step_left_L0.200-bbbb.npz", key="k", code="older code", count=1)
    np.savez(sv / "step_left_L0.200-cccc.npz", key="k", count=1)  # stored before `code`
    (sv / "step_left_L0.200-dddd.npz").write_bytes(b"truncated")
    drop += [sv / f"step_left_L0.200-{x}.npz" for x in ("bbbb", "cccc", "dddd")]
    for name in ("x.npz.tmp", "step_left_L0.200-ffff.npz.tmp-4242"):  # earlier and current names
        tmp = sv / name
        tmp.write_bytes(b"partial")
        os.utime(tmp, (old, old))
        drop.append(tmp)
    young = sv / "step_left_L0.200-ffff.npz.tmp-4343"  # a write under way
    young.write_bytes(b"partial")
    keep.append(young)

    gaits = cache / "gaits"
    gaits.mkdir()
    keep.append(gaits / "cycle_left_L0.200-eeee.npz")
    keep[-1].write_bytes(b"a cycle")

    assert main(["cache"]) == 0
    out = capsys.readouterr().out
    rows = {line.split()[0]: line.split()[1:5] for line in out.splitlines()[1:5]}
    assert rows["compiled"][:3:2] == ["4", "4"]  # 4 entries (no temporaries), 4 unusable
    assert rows["solved"][:3:2] == ["4", "5"]  # 3 stale files and 2 old temporaries
    assert rows["gaits"][:3:2] == ["1", "0"]
    assert all(p.exists() for p in keep + drop)  # listing deletes nothing

    assert main(["cache", "--prune"]) == 0
    out = capsys.readouterr().out
    assert f"pruned {len(drop)} unusable entries" in out
    assert all(p.exists() for p in keep)
    assert not any(p.exists() for p in drop)
    assert main(["cache", "--prune"]) == 0
    assert "pruned 0 unusable entries" in capsys.readouterr().out
