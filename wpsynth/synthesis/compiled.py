"""Per-sample NLP functions of a robot, compiled to C once per robot and cached on disk.

Every nonlinear term of the walking-primitive NLP (report §4.2) lives at one time sample and
depends only on that sample's *local* decision variables

    z = [q (n), q' (n), q'' (n), stance edge weights (16), other-foot corner forces (3k), slack (n)]

and on numeric per-sample parameters ``p`` (the other foot's contact points, the support
polygon's halfspace normals, contact-penalty targets and weights, objective weights). So the
whole NLP is a linear map of the decision vector into per-sample vectors, a *map* of one small
function over the samples, and linear constraints. This module builds, for a robot, each
stance side and each number ``k`` of other-foot contact points (0: air, 2: an edge, 4: flat):

* ``eval``: ``(z, p) -> (g, l)``, the sample's constraint rows and objective contribution;
* ``jac``: ``(z, p) -> (dg/dz, dl/dz)``;
* ``hess``: ``(z, p, sigma, mu) -> triu(d^2 (sigma l + mu' g) / dz^2)``,

with CasADi's SX algorithmic differentiation (``cse`` on), generates C for them and compiles it
with ``gcc -Og`` into a shared library. A per-sample Hessian is ~10^5 instructions (Talos),
where the expanded whole-NLP Hessian was ~5 * 10^6 in the SX virtual machine; ``-O1`` code is
~10x faster than that virtual machine and ~4x faster than ``-O0`` code, at 3x its compile time.
``-Og`` runs as fast as ``-O1`` on these straight-line functions (Talos: the Hessian 138 / 170
against 119 / 186 us per call in two runs, the 0.20 m step's function evaluations 0.57-0.60 s
against 0.56 s) and compiles in 70 % of its time (Talos' Hessian 10 s against 13 s, its
Jacobian 3.6 s against 5.7 s), which takes Talos' six sets from 67 s to 50 s on 2 cores.

The cache lives in ``<cache_dir()>/compiled/<prefix>-<key>/`` (``$WPSYNTH_COMPILED_CACHE``
instead of ``<cache_dir()>/compiled`` if set): ``eval.so``, ``jac.so``, ``hess.so`` and
``manifest.json``. The key hashes everything the code depends on: the robot model (URDF
text, joints, locked joints, foot geometry, friction, mass, gravity), this module's and
:mod:`wpsynth.model.dynamics`' source, the CasADi version, the compiler's version and flags. A
library is compiled in a private temporary folder that is renamed into place atomically (a
concurrent compile of the same key loses the rename and uses the winner's; an advisory lock
makes a second compiler wait for the first). Before a library is loaded its SHA-256 is
compared with the manifest's, so a corrupt or foreign file is rebuilt, never ``dlopen``-ed.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass
from functools import cache, partial
from pathlib import Path

import casadi as ca
import numpy as np

from ..errors import CompileError
from ..files import is_temporary, sha256_file, sources_digest
from ..model.dynamics import SymbolicBiped
from ..model.robot import Biped, Side
from ..motion.primitive import pyramid_edges

#: 2: the collision rows ``coll`` (a separating line per sample); the base tilt rows ``tilt``
#: are a separate kind (a stair NLP's), so the flat functions are those of version 2
CODEGEN_VERSION = 2
COP_INSET = 0.004  # [m] stance-foot corner forces act this far inside the sole edges
N_HALFSPACES = 10  # support-polygon rows per sample (unused rows padded with 0 <= 1)
CC_FLAGS = ("-Og", "-fPIC", "-shared")
KINDS_OF_CONTACT = (0, 2, 4)  # other-foot contact points: air, an edge, flat


# ---------------------------------------------------------------------------------------------
# the per-sample layout
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SampleLayout:
    """Sizes and offsets of one sample's local vectors for ``n`` joints, ``k`` contact points.

    ``z``: ``q, v, a`` (n each), ``ls`` (16 pyramid-edge weights of the stance corners, in units
    of the robot's weight), ``fo`` (3k world forces [N] at the other foot's points), ``s`` (n
    power slacks), ``tau`` (n joint torques [N m], lifted: the torque limits are then simple
    bounds and each power row touches three variables, which keeps the KKT system sparse:
    19 instead of 27 ms per factorisation for the Talos step).

    ``p``: ``po`` (3k other points [m]), ``A`` (N_HALFSPACES x 2, column-major), ``target``
    and ``pen`` (12 each: contact-penalty targets of the other sole's corner coordinates and
    their weights), ``c_pow``, ``c_acc``, ``c_force`` (objective weights of this sample),
    ``n_coll`` (2: the unit normal of this sample's line separating the other sole from the
    stance sole, pointing away from the stance sole).

    ``g``: ``res`` (6), ``tau`` (n: inverse-dynamics torque minus the lifted one),
    ``pow_pos`` and ``pow_neg`` (n each), ``zmp`` (N_HALFSPACES), ``corners`` (12: world x,
    y, z of the other sole's four corners), ``rest_v`` and ``rest_a`` (6 each: the velocity and
    acceleration coordinates :data:`REST_ROWS` of the other sole's corners, which vanish
    together exactly when the other sole is at rest: where a moving join changes the stance foot),
    ``coll`` (4: ``n_coll . (x, y)`` of the other sole's corners, bounded below in the swing
    phase so that a line separates the soles: no foot collision, turned feet included),
    ``tilt`` (2, only in a layout with ``tilt``: the horizontal components of the base's z
    axis in the stance sole frame, bounded on stairs, :data:`~.spec_fields.STAIR_BASE_TILT`;
    the functions of flat NLPs are compiled without them, so their code and their numbers are
    those of before stairs), ``upper`` (4, with ``tilt`` too: world x of the other foot's
    corners lifted by ``h_top`` along the sole's normal, the part of the foot's solid that a
    terrain solid beside it reaches up to; a foot rolling on its toe edge tips it ahead of its
    toe, which the terrain rows keep off the riser in front of it,
    :func:`~.stairs.upper_bounds`).

    With ``tilt``, ``p`` has ``h_top`` (1) too: that height [m] over the sole plane; and
    ``gravity`` (3): the gravity vector in the stance sole frame [m/s^2], ``(0, 0, -g)`` on
    stairs and over a box, leaning along the sole on a slope
    (:func:`~wpsynth.model.terrain.slope_gravity`): in the stance sole frame a posture or a
    motion on one inclined plane is a flat one under that gravity; and ``plane`` (2): the
    normal ``(n_x, n_z)`` of a plane about the stance sole's lateral axis, whose rows ``plane``
    (4, in ``g``: ``n_x x + n_z z`` of the other sole's corners) keep them above it (the other
    plane at a crease, :func:`~.stairs.plane_bounds`).
    """

    n: int
    k: int
    tilt: bool = False  #: the base tilt rows (stair NLPs only: flat ones compile as before)

    def _offsets(self, sizes: dict[str, int]) -> dict[str, slice]:
        out, a = {}, 0
        for name, size in sizes.items():
            out[name] = slice(a, a + size)
            a += size
        return out

    @property
    def z(self) -> dict[str, slice]:
        """Slices of the local decision vector."""
        n, k = self.n, self.k
        return self._offsets({"q": n, "v": n, "a": n, "ls": 16, "fo": 3 * k, "s": n, "tau": n})

    @property
    def p(self) -> dict[str, slice]:
        """Slices of the per-sample parameter vector."""
        k = self.k
        sizes = {"po": 3 * k, "A": 2 * N_HALFSPACES, "target": 12, "pen": 12}
        sizes.update({"c_pow": 1, "c_acc": 1, "c_force": 1, "n_coll": 2})
        if self.tilt:
            sizes["h_top"] = 1
            sizes["gravity"] = 3
            sizes["plane"] = 2
        return self._offsets(sizes)

    @property
    def g(self) -> dict[str, slice]:
        """Slices of the per-sample constraint vector."""
        n = self.n
        sizes = {"res": 6, "tau": n, "pow_pos": n, "pow_neg": n, "zmp": N_HALFSPACES}
        sizes.update({"corners": 12, "rest_v": len(REST_ROWS), "rest_a": len(REST_ROWS)})
        sizes["coll"] = 4
        if self.tilt:
            sizes["tilt"] = 2
            sizes["upper"] = 4
            sizes["plane"] = 4
        return self._offsets(sizes)

    @property
    def nz(self) -> int:
        """Length of ``z``."""
        return 5 * self.n + 16 + 3 * self.k

    @property
    def np(self) -> int:
        """Length of ``p``."""
        return 3 * self.k + 2 * N_HALFSPACES + 24 + 3 + 2 + 6 * self.tilt

    @property
    def ng(self) -> int:
        """Length of ``g``."""
        return 6 + 3 * self.n + N_HALFSPACES + 12 + 2 * len(REST_ROWS) + 4 + 10 * self.tilt


def stance_corners(biped: Biped, stance: Side) -> np.ndarray:
    """World positions (4 x 3) of the inset stance-sole corners (stance sole at the origin)."""
    v = biped.foot.vertices(stance)
    d = v - v.mean(axis=0)
    inset = v - np.sign(d) * COP_INSET
    return np.column_stack([inset, np.zeros(4)])


def _wrench(points, forces, count: int):
    w = ca.SX.zeros(6)
    for i in range(count):
        f = forces[3 * i : 3 * i + 3]
        p = points[3 * i : 3 * i + 3]
        w[:3] += f
        w[3:] += ca.vertcat(
            p[1] * f[2] - p[2] * f[1], p[2] * f[0] - p[0] * f[2], p[0] * f[1] - p[1] * f[0]
        )
    return w


#: (corner, coordinates) whose velocity and acceleration vanish iff a rigid sole is at rest:
#: corner 0 in x, y, z, corner 3 in x, z, corner 1 in z (six independent rows)
REST_ROWS = ((0, 0), (0, 1), (0, 2), (3, 0), (3, 2), (1, 2))


def sample_expressions(
    sym: SymbolicBiped, stance: Side, k: int, tilt: bool = False
) -> dict[str, ca.SX]:
    """Symbolic ``z, p, g, l`` of one sample (see :class:`SampleLayout`).

    ``g``: base residual of the rooted inverse dynamics with the contact forces (6), its joint
    torques minus the lifted ones, ``s -+ tau * q'`` (the slack form of ``s >= |tau q'|``,
    report eq. 4.5), the support-polygon rows ``A zmp`` and the other sole's corner positions.
    ``l``: ``c_pow sum s + c_acc |q''|^2 + c_force (|f_stance|^2 + |f_other|^2)`` plus the contact
    penalty ``sum pen * (corners - target)^2``.
    """
    b = sym.biped
    n = b.n_joints
    lay = SampleLayout(n, k, tilt)
    z = ca.SX.sym("z", lay.nz)
    p = ca.SX.sym("p", lay.np)
    Z = {name: z[s] for name, s in lay.z.items()}
    P = {name: p[s] for name, s in lay.p.items()}
    weight = b.mass * b.gravity
    edges = ca.DM(np.kron(np.eye(4), pyramid_edges(b.friction)))
    f_stance = ca.mtimes(edges, Z["ls"]) * weight
    st = sym.rooted_state(stance, Z["q"], Z["v"], Z["a"], P["gravity"] if tilt else None)
    W_stance = _wrench(ca.DM(stance_corners(b, stance).ravel()), f_stance, 4)
    W_other = _wrench(P["po"], Z["fo"], k)
    res, tau = sym.rooted_inverse_dynamics(st, Z["q"], {stance: W_stance, stance.other: W_other})
    W = W_stance + W_other
    zmp = ca.vertcat(-W[4] / W[2], W[3] / W[2])
    A = ca.reshape(P["A"], N_HALFSPACES, 2)
    other_fid = b.sole_frame_ids[stance.other]
    corners, vels, accs = [], [], []
    for vtx in b.foot.vertices(stance.other):
        pos, vel, acc, R_other = sym.frame_kinematics(
            st, other_fid, np.array([vtx[0], vtx[1], 0.0])
        )
        corners.append(pos)
        vels.append(vel)
        accs.append(acc)
    corners4 = list(corners)
    corners = ca.vertcat(*corners)
    rest_v = ca.vertcat(*(vels[c][i] for c, i in REST_ROWS))
    rest_a = ca.vertcat(*(accs[c][i] for c, i in REST_ROWS))
    power = Z["tau"] * Z["v"]
    coll = ca.vertcat(*(P["n_coll"][0] * c[0] + P["n_coll"][1] * c[1] for c in corners4))
    g = ca.vertcat(
        res, tau - Z["tau"], Z["s"] - power, Z["s"] + power, ca.mtimes(A, zmp), corners,
        rest_v, rest_a, coll,
    )  # fmt: skip
    if tilt:  # the base's z axis, horizontally; the x of the foot's corners h_top up
        upper = [c[0] + P["h_top"] * R_other[0, 2] for c in corners4]
        plane = [P["plane"][0] * c[0] + P["plane"][1] * c[2] for c in corners4]
        g = ca.vertcat(g, st.R_base[0, 2], st.R_base[1, 2], *upper, *plane)
    lobj = (
        P["c_pow"] * ca.sum1(Z["s"])
        + P["c_acc"] * ca.sumsqr(Z["a"])
        + P["c_force"] * (ca.sumsqr(f_stance) + ca.sumsqr(Z["fo"]))
        + ca.dot(P["pen"], (corners - P["target"]) ** 2)
    )
    return {"z": z, "p": p, "g": g, "l": lobj}


def sample_functions_sx(
    sym: SymbolicBiped, stance: Side, k: int, tilt: bool = False
) -> dict[str, ca.Function]:
    """The SX reference functions ``eval``, ``jac`` and ``hess`` of one sample kind."""
    e = sample_expressions(sym, stance, k, tilt)
    z, p, g, lobj = e["z"], e["p"], e["g"], e["l"]
    sigma = ca.SX.sym("sigma")
    mu = ca.SX.sym("mu", g.numel())
    lag = sigma * lobj + ca.dot(mu, g)
    H, _ = ca.hessian(lag, z)
    prefix = _prefix(stance, k, tilt)
    opts = {"cse": True}
    return {
        "eval": ca.Function(f"{prefix}_eval", [z, p], [g, lobj], ["z", "p"], ["g", "l"], opts),
        "jac": ca.Function(
            f"{prefix}_jac",
            [z, p],
            [ca.jacobian(g, z), ca.gradient(lobj, z)],
            ["z", "p"],
            ["jac_g", "grad_l"],
            opts,
        ),
        "hess": ca.Function(
            f"{prefix}_hess",
            [z, p, sigma, mu],
            [ca.triu(H)],
            ["z", "p", "sigma", "mu"],
            ["hess_lag"],
            opts,
        ),
    }


def _prefix(stance: Side, k: int, tilt: bool = False) -> str:
    return f"wps_{stance.value}_k{k}" + ("_tilt" if tilt else "")


# ---------------------------------------------------------------------------------------------
# the disk cache
# ---------------------------------------------------------------------------------------------
def cache_root() -> Path:
    """``WPSYNTH_COMPILED_CACHE``, else ``<WPSYNTH_CACHE or ~/.cache/wpsynth>/compiled``."""
    from .postures import cache_dir

    own = os.environ.get("WPSYNTH_COMPILED_CACHE")
    return Path(own) if own else cache_dir() / "compiled"


@contextmanager
def _locked(folder: Path):
    """An exclusive advisory lock on ``folder`` (a second compiler waits, then finds the
    libraries built; the atomic rename keeps the cache safe where locks do not work).
    """
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / ".lock", "a") as fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX)
        except OSError:
            pass
        try:
            yield
        finally:
            try:
                fcntl.flock(fh, fcntl.LOCK_UN)
            except OSError:
                pass


@cache
def compiler_version() -> str:
    """First line of ``$CC --version`` (``gcc`` by default)."""
    cc = os.environ.get("CC", "gcc")
    try:
        out = subprocess.run([cc, "--version"], capture_output=True, text=True, check=True)
    except (OSError, subprocess.CalledProcessError) as exc:
        raise CompileError(f"no C compiler: {cc} --version failed ({exc})") from exc
    return out.stdout.splitlines()[0].strip()


@cache
def _source_digest() -> str:
    here = Path(__file__).resolve().parent
    return sources_digest((here / "compiled.py", here.parent / "model" / "dynamics.py"))


def robot_digest(biped: Biped) -> str:
    """Hash of everything of the robot that the per-sample functions depend on."""
    from .postures import robot_key

    h = hashlib.sha256(robot_key(biped).encode())
    h.update(np.array([biped.friction, biped.mass, biped.gravity], float).tobytes())
    h.update(repr(sorted(biped.sole_frame_ids.items())).encode())
    return h.hexdigest()


def _toolchain_key() -> dict[str, str]:
    """The part of every cache key that does not depend on the robot: the code that defines
    the functions, CasADi, the compiler and its flags.
    """
    return {
        "codegen_version": str(CODEGEN_VERSION),
        "source": _source_digest(),
        "casadi": ca.__version__,
        "compiler": compiler_version(),
        "flags": " ".join(CC_FLAGS),
    }


def cache_key(biped: Biped, stance: Side, k: int, tilt: bool = False) -> dict[str, str]:
    """Everything the compiled library of ``(biped, stance, k)`` (with the tilt rows) depends
    on.
    """
    key = {"robot": robot_digest(biped), "stance": stance.value, "k": str(k)}
    if tilt:
        # 2: the foot's top corners (``upper``), 3: at ``h_top``, 4: gravity, 5: ``plane``
        key["tilt"] = "5"
    return {**key, **_toolchain_key()}


def unusable_entries(root: Path | None = None) -> list[Path]:
    """Entries of the compiled cache that this code can never load: folders whose manifest is
    missing or unreadable, or whose key was made by other code, another CasADi, compiler or
    flags (:func:`_toolchain_key`). Entries of other robots are kept (a robot digest cannot be
    judged without the robot); temporary folders (:func:`~..files.is_temporary`) are not listed.
    """
    root = root or cache_root()
    if not root.is_dir():
        return []
    tool = _toolchain_key()
    out = []
    for folder in sorted(p for p in root.iterdir() if p.is_dir()):
        if is_temporary(folder):
            continue
        try:
            key = json.loads((folder / "manifest.json").read_text())["key"]
            if any(key.get(k) != v for k, v in tool.items()):
                out.append(folder)
        except (OSError, ValueError, KeyError, TypeError, AttributeError):
            out.append(folder)
    return out


def _key_digest(key: dict[str, str]) -> str:
    return hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:20]


FUNCTIONS = ("eval", "jac", "hess")


def _valid_entry(folder: Path, key: dict[str, str]) -> bool:
    """A cache folder holds complete libraries of exactly this key (checksums verified)."""
    try:
        manifest = json.loads((folder / "manifest.json").read_text())
        if manifest.get("key") != key:
            return False
        sums = manifest["sha256"]
        return bool(sums) and all(sums[f] == sha256_file(folder / f"{f}.so") for f in sums)
    except (OSError, ValueError, KeyError, TypeError):
        return False


def _gcc(folder: Path, name: str) -> None:
    cc = os.environ.get("CC", "gcc")
    src = folder / f"src_{name}.c"
    cmd = [cc, *CC_FLAGS, str(src), "-o", str(folder / f"{name}.so"), "-lm"]
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode != 0:
        raise CompileError(f"{' '.join(cmd)} failed: {out.stderr.strip()[-2000:]}")
    src.unlink()


def _install(tmp: Path, final: Path, key: dict[str, str], names: list[str]) -> None:
    """Write the manifest and rename ``tmp`` to ``final`` atomically (or keep a valid winner)."""
    sums = {f: sha256_file(tmp / f"{f}.so") for f in names}
    manifest = {"key": key, "sha256": sums}
    (tmp / "manifest.json").write_text(json.dumps(manifest, indent=1, sort_keys=True))
    if final.exists() and not _valid_entry(final, key):
        # corrupt or foreign: move it aside (a copy loaded by another process stays mapped)
        bad = final.with_name(f"{final.name}.bad-{os.getpid()}")
        try:
            os.rename(final, bad)
            shutil.rmtree(bad, ignore_errors=True)
        except OSError:
            pass
    try:
        os.rename(tmp, final)  # atomic; fails if a concurrent compile got there first
    except OSError:
        if not _valid_entry(final, key):
            raise


FunctionsFactory = Callable[[], dict[str, ca.Function]]


def compile_cached(
    entries: list[tuple[Path, dict[str, str], FunctionsFactory]], jobs: int | None = None
) -> float:
    """Compile every entry ``(folder, key, functions)`` whose folder is not a valid cache of
    ``key``; returns the wall time [s] (0 if nothing was missing).

    ``functions()`` gives the CasADi functions of an entry by file stem; each becomes
    ``<stem>.so`` exporting the function under its own name. The C code of each missing entry
    is generated in turn and handed at once to ``jobs`` concurrent compiler processes (default:
    one per core), its largest files first, so that generating the next entry overlaps with
    compiling this one; each folder is installed atomically once everything is compiled.
    """
    if all(_valid_entry(f, k) for f, k, _fac in entries):
        return 0.0
    t0 = time.perf_counter()
    with _locked(entries[0][0].parent):
        todo = [(f, k, fac) for f, k, fac in entries if not _valid_entry(f, k)]
        if todo:
            _compile_entries(todo, jobs)
    return time.perf_counter() - t0


def _compile_entries(
    todo: list[tuple[Path, dict[str, str], FunctionsFactory]], jobs: int | None
) -> None:
    tmps: list[tuple[Path, list[str]]] = []
    try:
        # the compiler runs in subprocesses, so threads suffice; each entry's files go to the
        # compilers as soon as they are generated (largest first), so that generating the next
        # entry's expressions (~2 s of Python each) overlaps with compiling this one's
        with ThreadPoolExecutor(max_workers=jobs or os.cpu_count() or 1) as ex:
            futures = []
            for final, _key, factory in todo:
                final.parent.mkdir(parents=True, exist_ok=True)
                tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}-", dir=final.parent))
                names = []
                for stem, fun in factory().items():
                    gen = ca.CodeGenerator(f"src_{stem}.c", {"with_header": False})
                    gen.add(fun)
                    gen.generate(str(tmp) + os.sep)
                    names.append(stem)
                tmps.append((tmp, names))
                by_size = sorted(names, key=lambda n: -(tmp / f"src_{n}.c").stat().st_size)
                futures += [ex.submit(_gcc, tmp, stem) for stem in by_size]
            for fut in futures:
                fut.result()
        for (tmp, names), (final, key, _f) in zip(tmps, todo, strict=True):
            _install(tmp, final, key, names)
    finally:
        for tmp, _names in tmps:
            shutil.rmtree(tmp, ignore_errors=True)


def load_cached(folder: Path, key: dict[str, str], names: dict[str, str]) -> dict[str, ca.Function]:
    """The functions ``{stem: exported name}`` of a valid cache folder (checksums verified)."""
    if not _valid_entry(folder, key):
        raise CompileError(f"{folder}: compiled library missing, corrupt or of another key")
    return {stem: ca.external(name, str(folder / f"{stem}.so")) for stem, name in names.items()}


@dataclass(frozen=True)
class SampleFunctions:
    """The compiled ``eval``, ``jac`` and ``hess`` of one (robot, stance, k)."""

    stance: Side
    k: int
    layout: SampleLayout
    eval: ca.Function
    jac: ca.Function
    hess: ca.Function


class CompiledRobot:
    """The compiled per-sample functions of one robot, compiled on first use and cached."""

    def __init__(
        self, biped: Biped, sym: SymbolicBiped | None = None, verbose: bool = True
    ) -> None:
        self.biped = biped
        self.sym = sym or SymbolicBiped(biped)
        self.verbose = verbose
        self._loaded: dict[tuple, SampleFunctions] = {}

    def folder(self, stance: Side, k: int, tilt: bool = False) -> tuple[Path, dict[str, str]]:
        """The cache folder of ``(stance, k)``'s compiled library and the key it is named by."""
        key = cache_key(self.biped, stance, k, tilt)
        return cache_root() / f"{_prefix(stance, k, tilt)}-{_key_digest(key)}", key

    def ensure(self, kinds: list[tuple], jobs: int | None = None) -> float:
        """Compile the missing libraries of ``kinds`` ``(stance, k)`` or ``(stance, k, tilt)``;
        returns the wall time [s].

        Says so on stderr when it compiles (once per robot and cache: tens of seconds).
        """
        entries = []
        for stance, k, *rest in dict.fromkeys(kinds):
            tilt = bool(rest and rest[0])
            folder, key = self.folder(stance, k, tilt)
            entries.append((folder, key, partial(sample_functions_sx, self.sym, stance, k, tilt)))
        missing = [f.name for f, key, _ in entries if not _valid_entry(f, key)]
        if missing and self.verbose:
            print(
                f"[wpsynth] compiling the per-sample NLP functions of {self.biped.name} "
                f"({', '.join(missing)}) into {cache_root()} - once per robot",
                file=sys.stderr,
                flush=True,
            )
        return compile_cached(entries, jobs)

    def functions(self, stance: Side, k: int, tilt: bool = False) -> SampleFunctions:
        """The loaded functions of ``(stance, k)`` (with the tilt rows: of a stair NLP),
        compiled first if the cache lacks them.
        """
        if (stance, k, tilt) in self._loaded:
            return self._loaded[(stance, k, tilt)]
        folder, key = self.folder(stance, k, tilt)
        self.ensure([(stance, k, tilt)])
        prefix = _prefix(stance, k, tilt)
        funs = load_cached(folder, key, {f: f"{prefix}_{f}" for f in FUNCTIONS})
        lay = SampleLayout(self.biped.n_joints, k, tilt)
        if funs["eval"].size_in(0) != (lay.nz, 1) or funs["eval"].size_in(1) != (lay.np, 1):
            raise CompileError(f"{folder}: signature {funs['eval']} does not match {lay}")
        out = SampleFunctions(stance, k, lay, funs["eval"], funs["jac"], funs["hess"])
        self._loaded[(stance, k, tilt)] = out
        return out
