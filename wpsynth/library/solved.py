"""The cache of solved primitives: a second build of the same specifications does not solve them
again.

``wpsynth build`` stores, after a specification's primitives pass the dense verifier and join
their flags, what its worker produced (the solved primitive and, where it is mirrored, the
mirror image or the re-solved right-foot twin) in
``<cache_dir()>/solved/<name>-<key[:32]>.npz`` (``$WPSYNTH_CACHE``, default
``~/.cache/wpsynth``). A later build of a specification with the same key, into any database
file, takes them from there instead of running Ipopt, and **samples and verifies them again**
before they are written: a cached primitive is never stored unverified, and one that fails (a
verifier that became stricter, say) is solved again.

The key hashes everything the solve depends on: the specification's hash (its canonical data,
the robot file it names and that file's URDF, :data:`~..synthesis.spec.FORMULATION_VERSION`),
whether the mirror image is included, the robot model
(:func:`~..synthesis.compiled.robot_digest`: URDF text, joints, locked joints, feet, friction,
mass), the source of every module a solve runs (``wpsynth/model``, ``wpsynth/motion``,
``wpsynth/synthesis``, and ``wpsynth/library/solving.py`` and ``worker.py``, which decide the
starts and refinements a failed solve is tried again with), and the versions of wpsynth,
CasADi (which ships Ipopt and MUMPS) and NumPy. Any change of the code or the robot therefore
solves again; a file whose stored key differs, or that cannot be read, is ignored and
overwritten (written to a temporary name, then renamed atomically, so two workers that store the
same key both leave a complete file). Deleting the folder is always safe; ``wpsynth build
--fresh`` does not read it (it solves everything and refreshes the cache). Every file records
the code digest it was stored by, so that ``wpsynth cache --prune`` (:mod:`.caches`) can delete
those no build of this code will read.

Continued solves (``wpsynth build --continue``) depend on their neighbour and are neither read
from nor written to this cache; cycles and turn closings have their own cache
(:mod:`..synthesis.cycle`), which their moving flags are read from.
"""

from __future__ import annotations

import hashlib
import sys
import zipfile
from functools import cache
from pathlib import Path

import numpy as np

from ..errors import DatabaseError
from ..files import atomic_replace, one_line, sources_digest
from ..model.robot import Biped
from ..motion.mirror import mirror_name
from ..motion.primitive import Primitive, primitive_arrays, primitive_from_arrays
from ..synthesis.postures import cache_dir
from ..synthesis.spec import PrimitiveSpec


@cache
def _code_digest() -> str:
    """Hash of the source of the modules a solve runs, and of the library versions."""
    import casadi

    from .._version import __version__

    root = Path(__file__).resolve().parent.parent
    paths = [
        p for sub in ("model", "motion", "synthesis") for p in sorted((root / sub).glob("*.py"))
    ]
    # the policy: which starts and refinements a failed solve is tried again with
    paths += [root / "library" / "solving.py", root / "library" / "worker.py"]
    versions = (f"wpsynth {__version__}", f"casadi {casadi.__version__}", f"numpy {np.__version__}")
    return sources_digest(paths, *versions)


def solved_key(spec: PrimitiveSpec, biped: Biped, mirror: bool) -> str:
    """The cache key of ``spec``'s solved primitives (module docstring)."""
    from ..synthesis.compiled import robot_digest

    h = hashlib.sha256(spec.spec_hash.encode())
    h.update(f"mirror {bool(mirror)}".encode())
    h.update(robot_digest(biped).encode())
    h.update(_code_digest().encode())
    return h.hexdigest()


def _file(spec: PrimitiveSpec, key: str) -> Path:
    return cache_dir() / "solved" / f"{spec.name}-{key[:32]}.npz"


def load_solved(spec: PrimitiveSpec, biped: Biped, mirror: bool) -> list[Primitive] | None:
    """The cached primitives of ``spec`` (in the order they were stored), or None when there
    are none with its key or the file is unreadable (it is then solved again and overwritten).
    The caller verifies them before it uses them.
    """
    key = solved_key(spec, biped, mirror)
    f = _file(spec, key)
    if not f.is_file():
        return None
    try:
        with np.load(f, allow_pickle=False) as z:
            if str(z["key"]) != key:
                return None
            names = [spec.name, mirror_name(spec.name)][: int(z["count"])]
            return [
                primitive_from_arrays(z, nm, spec.kind, spec.to_toml(), spec.spec_hash, f"p{i}_")
                for i, nm in enumerate(names)
            ]
    except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile):
        return None


def store_solved(spec: PrimitiveSpec, biped: Biped, mirror: bool, prims: list[Primitive]) -> bool:
    """Cache ``spec``'s verified primitives (atomic: a temporary file renamed into place).

    Best effort: a cache that cannot be written (read-only, full) must not cost a build its
    verified solution, so a failed write prints one warning line naming the file and returns
    False (nothing half-written is left; a previous file of the key stays as it was).
    """
    key = solved_key(spec, biped, mirror)
    f = _file(spec, key)
    arrays: dict[str, np.ndarray] = {}
    for i, prim in enumerate(prims):
        arrays.update(primitive_arrays(prim, prefix=f"p{i}_"))
    try:
        f.parent.mkdir(parents=True, exist_ok=True)
        with atomic_replace(f) as tmp, open(tmp, "wb") as fh:
            np.savez(fh, key=key, code=_code_digest(), count=len(prims), **arrays)
    except (OSError, DatabaseError) as exc:
        msg = exc if isinstance(exc, DatabaseError) else f"{f}: writing failed: {one_line(exc)}"
        print(f"warning: {msg} (the cache of solved primitives is not updated)", file=sys.stderr)
        return False
    return True


def unusable_files() -> list[Path]:
    """Files of this cache that this code can never load: those stored by other code or other
    library versions (their ``code`` differs from :func:`_code_digest`, or they have none: they
    were stored before it was recorded) and unreadable ones. A file of the current code stays,
    whatever its robot or specification (they cannot be judged from here); temporary files
    (``*.tmp``) are not listed.
    """
    folder = cache_dir() / "solved"
    if not folder.is_dir():
        return []
    code = _code_digest()
    out = []
    for f in sorted(folder.glob("*.npz")):
        try:
            with np.load(f, allow_pickle=False) as z:
                if str(z["code"]) != code:
                    out.append(f)
        except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile):
            out.append(f)
    return out
