"""Shared fixtures: one Biped and one SymbolicBiped per shipped robot, built once per session.

``WPSYNTH_CACHE`` is pointed at a private temporary directory when this file is imported, before
any test (or any wpsynth call made at collection time) can reach ``~/.cache/wpsynth``; every
pytest-xdist worker imports it and gets its own directory. It is removed at interpreter exit.
"""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from wpsynth.model.dynamics import SymbolicBiped
from wpsynth.model.robot import Biped, Side, load_robot

_CACHE = Path(tempfile.mkdtemp(prefix="wpsynth-test-cache-"))
os.environ["WPSYNTH_CACHE"] = str(_CACHE)
atexit.register(shutil.rmtree, _CACHE, ignore_errors=True)
# The compiled per-sample functions are shared by the xdist workers of one run (the controller
# imports this file first and the workers inherit its environment), so each robot is compiled
# once per run; concurrent compiles of one key are what wpsynth.synthesis.compiled's lock is for.
if "WPSYNTH_COMPILED_CACHE" not in os.environ:
    _COMPILED = Path(tempfile.mkdtemp(prefix="wpsynth-test-compiled-"))
    os.environ["WPSYNTH_COMPILED_CACHE"] = str(_COMPILED)
    atexit.register(shutil.rmtree, _COMPILED, ignore_errors=True)

REPO = Path(__file__).resolve().parents[1]
PROBLEMS = REPO / "problems"
ROBOTS = ("tulip", "talos")
TULIP_TOML = PROBLEMS / "tulip" / "robot.toml"
TULIP_URDF = PROBLEMS / "tulip" / "tulip.urdf"


@pytest.fixture(scope="session")
def wpsynth_cache() -> Path:
    """The temporary cache directory (``WPSYNTH_CACHE``) of this test session."""
    assert os.environ["WPSYNTH_CACHE"] == str(_CACHE), "WPSYNTH_CACHE was changed by a test"
    return _CACHE


@pytest.fixture(scope="session")
def tulip() -> Biped:
    return load_robot(TULIP_TOML)


@pytest.fixture(scope="session")
def talos() -> Biped:
    return load_robot(PROBLEMS / "talos" / "robot.toml")


@pytest.fixture(scope="session", params=ROBOTS)
def biped(request: pytest.FixtureRequest) -> Biped:
    return request.getfixturevalue(request.param)


@pytest.fixture(scope="session")
def sym_tulip(tulip: Biped) -> SymbolicBiped:
    return SymbolicBiped(tulip)


@pytest.fixture(scope="session")
def sym_talos(talos: Biped) -> SymbolicBiped:
    return SymbolicBiped(talos)


@pytest.fixture(scope="session", params=ROBOTS)
def sym(request: pytest.FixtureRequest) -> SymbolicBiped:
    """A SymbolicBiped per shipped robot (``sym.biped`` is the session's Biped)."""
    return request.getfixturevalue(f"sym_{request.param}")


# ---------------------------------------------------------------------------------------------
# helpers shared by several test files
# ---------------------------------------------------------------------------------------------
def tulip_toml_text() -> str:
    """The shipped TULip robot file with its URDF referenced by absolute path."""
    text = TULIP_TOML.read_text()
    assert 'urdf = "tulip.urdf"' in text, "the TULip robot file changed; update the tests"
    return text.replace('urdf = "tulip.urdf"', f'urdf = "{TULIP_URDF.as_posix()}"')


def base_on_sole(biped: Biped, q_joints: np.ndarray, side: Side, oMs_target=None) -> np.ndarray:
    """Pinocchio configuration with the ``side`` sole frame at ``oMs_target`` (default identity).

    Computed with pinocchio only: FK at the identity base gives base->sole, then
    oMb = oMs_target * (base->sole)^-1.
    """
    model = biped.model
    data = model.createData()
    q0 = np.concatenate([np.zeros(3), [0.0, 0.0, 0.0, 1.0], q_joints])
    pin.framesForwardKinematics(model, data, q0)
    bMs = data.oMf[model.getFrameId(biped.sole_frame_names[side])]
    target = pin.SE3.Identity() if oMs_target is None else oMs_target
    oMb = target * bMs.inverse()
    quat = pin.Quaternion(oMb.rotation).coeffs()
    return np.concatenate([oMb.translation, quat, q_joints])


# ---------------------------------------------------------------------------------------------
# solved primitives (small problems, a few seconds each, once per session and worker)
# ---------------------------------------------------------------------------------------------
@pytest.fixture(scope="session")
def tulip_synth(tulip: Biped):
    from wpsynth.synthesis.synthesizer import PrimitiveSynthesizer

    return PrimitiveSynthesizer(tulip)


@pytest.fixture(scope="session")
def talos_synth(talos: Biped):
    from wpsynth.synthesis.synthesizer import PrimitiveSynthesizer

    return PrimitiveSynthesizer(talos)


@pytest.fixture(scope="session")
def tulip_step(tulip_synth):
    """(primitive, solve result) of a small 0.20 m left step of TULip."""
    from problems import small_step_spec

    return tulip_synth.solve(small_step_spec("tulip"))


@pytest.fixture(scope="session")
def talos_step(talos_synth):
    """(primitive, solve result) of a small 0.20 m left step of Talos."""
    from problems import small_step_spec

    return talos_synth.solve(small_step_spec("talos"))


@pytest.fixture(scope="session")
def walk_db(tmp_path_factory) -> Path:
    """A small real TULip library (start, ZMP shifts, steps, stop at 0.20 m, left and right),
    built once per session (per xdist worker: mark its users ``xdist_group("walk")``)."""
    from test_library import _tiny

    from wpsynth.library.build import build_library

    tmp = tmp_path_factory.mktemp("walk")
    folder = _tiny(tmp, '["start", "zmp_shift", "step", "stop"]')
    out = tmp / "walk.h5"
    rows = build_library(folder, out, workers=2)
    assert {r.status for r in rows} == {"verified"}, rows
    return out
