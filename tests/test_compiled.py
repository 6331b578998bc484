"""Compiled per-sample functions: equal to the SX reference, and a cache that cannot lie."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from problems import small_step_spec
from wpsynth.model.robot import Side, load_robot
from wpsynth.synthesis import compiled
from wpsynth.synthesis.compiled import (
    CompiledRobot,
    SampleLayout,
    cache_key,
    compile_cached,
    load_cached,
    robot_digest,
    sample_functions_sx,
)
from wpsynth.synthesis.layouts import sample_kinds

REL_TOL = 1e-10


def _random_inputs(lay: SampleLayout, rng: np.random.Generator, fun: ca.Function) -> list:
    """Random local variables and parameters with a positive vertical ground force."""
    z = rng.uniform(-0.5, 0.5, lay.nz)
    z[lay.z["ls"]] = rng.uniform(0.01, 0.1, 16)  # stance edge weights >= 0: W_z > 0
    z[lay.z["fo"]] = rng.uniform(-20, 20, 3 * lay.k)
    z[lay.z["fo"]][2::3] = rng.uniform(10, 50, lay.k)
    p = rng.uniform(-1, 1, lay.np)
    p[lay.p["po"]] = rng.uniform(-0.3, 0.3, 3 * lay.k)
    args = [z, p]
    if fun.n_in() == 4:
        args += [rng.uniform(0.1, 2.0), rng.standard_normal(lay.ng)]
    return args


def _outputs(f: ca.Function, args: list) -> tuple:
    out = f(*args)
    return out if isinstance(out, tuple) else (out,)


@pytest.mark.parametrize("robot", ["tulip", pytest.param("talos", marks=pytest.mark.slow)])
def test_compiled_functions_equal_the_sx_reference(robot, request):
    """eval, jac and hess of the compiled libraries against CasADi SX on random inputs."""
    synth = request.getfixturevalue(f"{robot}_synth")
    rng = np.random.default_rng(7)
    for stance, k in dict.fromkeys(sample_kinds(small_step_spec(robot))):
        ref = sample_functions_sx(synth.sym, stance, k)
        got = synth.compiled.functions(stance, k)
        for name in ("eval", "jac", "hess"):
            f_ref, f_got = ref[name], getattr(got, name)
            for _ in range(5):
                args = _random_inputs(got.layout, rng, f_ref)
                for a, b in zip(_outputs(f_got, args), _outputs(f_ref, args), strict=True):
                    a, b = ca.DM(a).full(), ca.DM(b).full()
                    err = np.abs(a - b).max() / (1.0 + np.abs(b).max())
                    assert err < REL_TOL, f"{robot=} {stance=} {k=} {name=} {err=}"


@pytest.mark.slow
def test_assembled_derivatives_equal_automatic_differentiation(tulip_synth):
    """The NLP's jac_g, hess_lag and grad_f, assembled from per-sample blocks, against CasADi
    AD of the same NLP built on the SX reference functions."""
    import dataclasses

    from wpsynth.synthesis.synthesizer import PrimitiveSynthesizer

    spec = small_step_spec("tulip")
    built = tulip_synth.build(spec)
    F = built.ipopt_functions

    ref_synth = PrimitiveSynthesizer(tulip_synth.biped, tulip_synth.postures)

    def sx_functions(stance, k, tilt=False):
        f = tulip_synth.compiled.functions(stance, k, tilt)
        s = sample_functions_sx(tulip_synth.sym, stance, k, tilt)
        return dataclasses.replace(f, eval=s["eval"], jac=s["jac"], hess=s["hess"])

    ref_synth.compiled.functions = sx_functions
    ref = ref_synth.build(spec).problem
    x, p = ref["x"], ref["p"]
    lf, lg = ca.MX.sym("lf"), ca.MX.sym("lg", built.ng)
    lag = lf * ref["f"] + ca.dot(lg, ref["g"])
    ad = ca.Function(
        "ad",
        [x, p, lf, lg],
        [
            ref["g"],
            ca.jacobian(ref["g"], x),
            ca.gradient(ref["f"], x),
            ca.triu(ca.hessian(lag, x)[0]),
        ],
    )
    Q0, Q3 = tulip_synth.boundary(spec)
    pv, _, _ = tulip_synth.parameters(spec, built, tulip_synth.contacts(spec, Q0, Q3))
    rng = np.random.default_rng(3)
    x0 = tulip_synth.initial_guess(spec, built, Q0, Q3)
    for _ in range(2):
        xv = x0 + 0.05 * rng.standard_normal(built.nx)
        lfv, lgv = rng.uniform(0.5, 2), rng.standard_normal(built.ng)
        g_ref, J_ref, grad_ref, H_ref = (ca.DM(v) for v in ad(xv, pv, lfv, lgv))
        g, J = F["jac_g"](xv, pv)
        _, grad = F["grad_f"](xv, pv)
        H = F["hess_lag"](xv, pv, lfv, lgv)
        for name, a, b in (
            ("g", g, g_ref),
            ("jac_g", J, J_ref),
            ("grad_f", grad, grad_ref),
            ("hess_lag", H, H_ref),
        ):
            a, b = ca.DM(a).full(), ca.DM(b).full()
            err = np.abs(a - b).max() / (1.0 + np.abs(b).max())
            assert err < REL_TOL, f"{name=} {err=}"


def test_cache_key_follows_the_robot_file(tmp_path):
    """Editing the robot (here the URDF mass of a link) gives another key and folder."""
    from conftest import TULIP_TOML, TULIP_URDF, tulip_toml_text

    base = load_robot(TULIP_TOML)
    urdf = TULIP_URDF.read_text()
    i = urdf.index('<mass value="')
    j = urdf.index('"', i + len('<mass value="'))
    mass = float(urdf[i + len('<mass value="') : j])
    (tmp_path / "tulip.urdf").write_text(urdf[: i + 13] + f"{mass + 0.5}" + urdf[j:])
    toml = tulip_toml_text().replace(TULIP_URDF.as_posix(), (tmp_path / "tulip.urdf").as_posix())
    (tmp_path / "robot.toml").write_text(toml)
    edited = load_robot(tmp_path / "robot.toml")
    assert robot_digest(base) != robot_digest(edited)
    assert cache_key(base, Side.LEFT, 2) != cache_key(edited, Side.LEFT, 2)
    a, _ = CompiledRobot(base).folder(Side.LEFT, 2)
    b, _ = CompiledRobot(edited).folder(Side.LEFT, 2)
    assert a != b
    # and the key of the unchanged robot is stable across loads
    assert cache_key(base, Side.LEFT, 2) == cache_key(load_robot(TULIP_TOML), Side.LEFT, 2)


def _tiny_functions() -> dict[str, ca.Function]:
    x = ca.SX.sym("x", 3)
    y = x
    for _ in range(40):  # big enough that two compiles overlap in time
        y = ca.sin(y) * x[0] + ca.cos(y) * x[1]
    return {"f": ca.Function("wps_test_tiny", [x], [y])}


def _tiny_reference(x) -> np.ndarray:
    x = np.asarray(x, float)
    y = x.copy()
    for _ in range(40):
        y = np.sin(y) * x[0] + np.cos(y) * x[1]
    return y


def test_corrupt_or_foreign_cache_is_rebuilt(tmp_path):
    folder, key = tmp_path / "entry", {"test": "tiny"}
    assert compile_cached([(folder, key, _tiny_functions)]) > 0
    assert compile_cached([(folder, key, _tiny_functions)]) == 0.0  # cached now
    so = folder / "f.so"
    # corrupt the library: detected by its checksum, never loaded, rebuilt
    data = bytearray(so.read_bytes())
    data[len(data) // 2] ^= 0xFF
    so.write_bytes(bytes(data))
    with pytest.raises(compiled.CompileError, match="corrupt"):
        load_cached(folder, key, {"f": "wps_test_tiny"})
    assert compile_cached([(folder, key, _tiny_functions)]) > 0
    f = load_cached(folder, key, {"f": "wps_test_tiny"})["f"]
    assert np.allclose(np.asarray(f([0.3, 0.2, 0.1])).ravel(), _tiny_reference([0.3, 0.2, 0.1]))
    # a foreign manifest (another key): rebuilt too
    manifest = json.loads((folder / "manifest.json").read_text())
    manifest["key"] = {"test": "other"}
    (folder / "manifest.json").write_text(json.dumps(manifest))
    assert compile_cached([(folder, key, _tiny_functions)]) > 0
    assert json.loads((folder / "manifest.json").read_text())["key"] == key
    # a truncated manifest as well
    (folder / "manifest.json").write_text("{")
    assert compile_cached([(folder, key, _tiny_functions)]) > 0


@pytest.mark.slow
def test_two_processes_compiling_at_once_both_succeed(tmp_path):
    script = textwrap.dedent(
        f"""
        import sys
        sys.path.insert(0, {str(Path(__file__).parent)!r})
        from pathlib import Path
        from test_compiled import _tiny_functions
        from wpsynth.synthesis.compiled import compile_cached, load_cached
        folder, key = Path(sys.argv[1]), {{"test": "tiny"}}
        compile_cached([(folder, key, _tiny_functions)])
        f = load_cached(folder, key, {{"f": "wps_test_tiny"}})["f"]
        print(float(f([0.3, 0.2, 0.1])[0]))
        """
    )
    folder = tmp_path / "cache" / "entry"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", script, str(folder)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
        )
        for _ in range(2)
    ]
    outs = [p.communicate(timeout=300) for p in procs]
    for p, (out, err) in zip(procs, outs, strict=True):
        assert p.returncode == 0, err
        assert abs(float(out.split()[-1]) - _tiny_reference([0.3, 0.2, 0.1])[0]) < 1e-12
    assert compiled._valid_entry(folder, {"test": "tiny"})
    leftovers = [q.name for q in folder.parent.iterdir() if q.name not in ("entry", ".lock")]
    assert not leftovers, leftovers
