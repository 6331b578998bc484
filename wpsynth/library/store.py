"""Writing verified primitives into a ``wpsynth.primitives`` file, atomically (see
:mod:`.database`): each entry's trajectory, samples, verification and attributes, and the
states of the moving flags they join.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from ..check.standard import STANDARD
from ..errors import DatabaseError, VerificationFailed
from ..files import atomic_replace
from ..model.robot import Biped
from ..motion.flags import advance as flag_advance
from ..motion.flags import is_moving
from ..motion.primitive import SAMPLE_DT, Primitive, mechanical_energy, positive_work
from .h5format import (
    BASIS,
    JOINTS,
    LIBVER,
    SAMPLE_FIELDS,
    STR,
    as_str,
    robot_mismatch,
    robot_record,
    write_dataset,
    write_robot,
    write_root,
)


def energy_of_samples(samples: Mapping[str, np.ndarray]) -> float:
    """:func:`~..motion.primitive.mechanical_energy` (the one definition) of stored samples
    [J].
    """
    return mechanical_energy(samples["t"], samples["joint_torque"], samples["joint_velocity"])


def positive_work_of_samples(samples: Mapping[str, np.ndarray]) -> float:
    """:func:`~..motion.primitive.positive_work` of stored samples [J]."""
    return positive_work(samples["t"], samples["joint_torque"], samples["joint_velocity"])


def _report_get(report: Any, key: str, default: Any = None) -> Any:
    if isinstance(report, Mapping):
        return report.get(key, default)
    return getattr(report, key, default)


def _report_dict(report: Any) -> dict[str, Any]:
    if isinstance(report, Mapping):
        return dict(report)
    to_dict = getattr(report, "to_dict", None)
    if callable(to_dict):
        return dict(to_dict())
    raise TypeError(f"a verification report needs to_dict() or must be a dict, got {report!r}")


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Enum):
        return obj.value
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, set | frozenset | tuple):
        return list(obj)
    raise TypeError(f"{type(obj).__name__} is not JSON serialisable")


def _float_or_nan(value: Any) -> float:
    try:
        return float(value) if value is not None else math.nan
    except (TypeError, ValueError):
        return math.nan


@dataclass
class _Prepared:
    """One entry checked and reduced to what is written."""

    prim: Primitive
    samples: dict[str, np.ndarray]
    attrs: dict[str, Any]


def _check_samples(name: str, prim: Primitive, n_joints: int, samples: Mapping) -> dict:
    missing = [k for k in SAMPLE_FIELDS if k not in samples]
    if missing:
        raise DatabaseError(f"primitive {name!r}: samples lack {', '.join(missing)}")
    extra = sorted(set(samples) - set(SAMPLE_FIELDS))
    if extra:
        raise DatabaseError(f"primitive {name!r}: unknown sample fields {', '.join(extra)}")
    out = {k: np.asarray(samples[k], dtype=float) for k in SAMPLE_FIELDS}
    t = out["t"]
    if t.ndim != 1 or t.size < 2:
        raise DatabaseError(f"primitive {name!r}: samples 't' must be 1-D with >= 2 times")
    dt = np.diff(t)
    if (
        abs(t[0]) > 1e-12
        or abs(t[-1] - prim.duration) > 1e-9
        or dt.max() > SAMPLE_DT + 1e-12
        or np.ptp(dt) > 1e-9
    ):
        raise DatabaseError(
            f"primitive {name!r}: samples must be on a uniform grid of step <= {SAMPLE_DT} s "
            f"from 0 to the duration {prim.duration} s (got {t[0]}..{t[-1]} s, step "
            f"{dt.min()}..{dt.max()} s)"
        )
    for k, (cols, _, _) in SAMPLE_FIELDS.items():
        if k == "t":
            continue
        want = (t.size, n_joints if cols == JOINTS else cols)
        if out[k].shape != want:
            raise DatabaseError(
                f"primitive {name!r}: samples {k!r} has shape {out[k].shape}, expected {want}"
            )
        if not np.all(np.isfinite(out[k])):
            raise DatabaseError(f"primitive {name!r}: samples {k!r} are not all finite")
    q = prim.joints.evaluate(t)
    if not np.allclose(q, out["joint_position"], rtol=0.0, atol=1e-9):
        raise DatabaseError(
            f"primitive {name!r}: samples 'joint_position' do not match the primitive's joints"
        )
    return out


def _prepare(biped: Biped, prim: Primitive, samples: Mapping, report: Any) -> _Prepared:
    name = prim.name
    if not isinstance(name, str) or not name or "/" in name or name in (".", ".."):
        raise DatabaseError(f"invalid primitive name {name!r} (non-empty, no '/')")
    passed = _report_get(report, "passed", False) if report is not None else False
    if not bool(passed):
        raise VerificationFailed(
            f"primitive {name!r} did not pass verification; verified primitives only are stored"
        )
    n = biped.n_joints
    if prim.joints.dim != n:
        raise DatabaseError(
            f"primitive {name!r} has {prim.joints.dim} joint columns, robot {biped.name!r} has {n}"
        )
    P = len(prim.joints.coefficients)
    if len(prim.contacts) != P or len(prim.other_forces) != P:
        raise DatabaseError(
            f"primitive {name!r}: {P} joint phases but {len(prim.contacts)} contacts and "
            f"{len(prim.other_forces)} force entries"
        )
    for k, (c, f) in enumerate(zip(prim.contacts, prim.other_forces, strict=True)):
        m = len(c.other_vertices)
        if np.asarray(c.other_points).reshape(-1, 3).shape[0] != m:
            raise DatabaseError(f"primitive {name!r} phase {k}: contact points/vertices mismatch")
        if f is not None and (np.ndim(f) != 2 or np.shape(f)[1] != 3 * m):
            raise DatabaseError(
                f"primitive {name!r} phase {k}: other forces of shape {np.shape(f)} for {m} corners"
            )
    s = _check_samples(name, prim, n, samples)
    stats = prim.stats or {}
    try:
        verification = json.dumps(_report_dict(report), default=_json_default, sort_keys=True)
    except (TypeError, ValueError) as exc:
        raise DatabaseError(f"primitive {name!r}: report is not JSON serialisable: {exc}") from exc
    from .._version import __version__

    attrs: dict[str, Any] = {
        "kind": prim.kind.value if isinstance(prim.kind, Enum) else str(prim.kind),
        "start_flag": str(prim.start_flag),
        "end_flag": str(prim.end_flag),
        "stance": prim.stance.value,
        "duration": float(prim.duration),
        "phase_names": np.array(prim.phase_names, dtype=STR),
        "phase_times": np.asarray(prim.phase_times, dtype=float),
        "mechanical_energy": energy_of_samples(s),
        "positive_work": positive_work_of_samples(s),
        "cost_of_transport": _float_or_nan(_report_get(report, "cost_of_transport")),
        "solver_status": str(stats.get("status", "unknown")),
        "iterations": int(stats.get("iterations", -1)),
        "solve_time": _float_or_nan(stats.get("solve_time")),
        "build_time": _float_or_nan(stats.get("build_time")),
        "min_zmp_margin": _float_or_nan(_report_get(report, "min_zmp_margin")),
        "spec": str(prim.spec_text),
        "spec_hash": str(prim.spec_hash),
        "verified": True,
        "verification": verification,
        "wpsynth_version": __version__,
    }
    # forward speed and cost of transport per the feet: d is the forward displacement of the
    # midpoint of the two soles (half the advance of the foot the primitive moves)
    d = 0.5 * flag_advance(prim.start_flag, prim.end_flag, prim.stance)
    attrs["feet_displacement"] = float(d)
    attrs["forward_speed"] = float(d / prim.duration)
    mg = biped.mass * biped.gravity
    attrs["feet_cost_of_transport"] = (
        float(attrs["mechanical_energy"] / (mg * d)) if d > 1e-6 else float("nan")
    )
    if prim.mirrored_from is not None:
        attrs["mirrored_from"] = str(prim.mirrored_from)
    if prim.terrain is not None:  # stairs, a box: the edges, heights (docs/format.md)
        attrs.update(prim.terrain.to_arrays())
    if stats.get("start"):
        attrs["solver_start"] = str(stats["start"])
    if stats.get("refined"):
        attrs["solver_refined"] = str(stats["refined"])
    if stats.get("objective_terms"):
        attrs["objective_terms"] = json.dumps(
            {str(k): float(v) for k, v in stats["objective_terms"].items()}, sort_keys=True
        )
    return _Prepared(prim, s, attrs)


def _write_trajectory(g: h5py.Group, prim: Primitive) -> None:
    g.attrs["basis"] = BASIS
    g.attrs["n_phases"] = np.int64(len(prim.joints.coefficients))
    T = prim.phase_times
    for k, (C, c, F) in enumerate(
        zip(prim.joints.coefficients, prim.contacts, prim.other_forces, strict=True)
    ):
        span = {"phase_name": c.name, "t_start": float(T[k]), "t_end": float(T[k + 1])}
        write_dataset(g, f"joints_phase{k}", C, "rad", **span)
        if F is not None:
            write_dataset(g, f"other_forces_phase{k}", F, "N", **span)
        write_dataset(
            g,
            f"contact_points_phase{k}",
            np.asarray(c.other_points, dtype=float).reshape(-1, 3),
            "m",
            phase_name=c.name,
        )
        g.attrs[f"contact_vertices_phase{k}"] = np.asarray(c.other_vertices, dtype=np.int64)


def _write_samples(g: h5py.Group, samples: dict[str, np.ndarray]) -> None:
    for k, (_, units, columns) in SAMPLE_FIELDS.items():
        write_dataset(g, k, samples[k], units, columns=columns)


def _write_entry(prims: h5py.Group, e: _Prepared) -> None:
    g = prims.create_group(e.prim.name)
    for k, v in e.attrs.items():
        g.attrs[k] = v
    _write_trajectory(g.create_group("trajectory"), e.prim)
    _write_samples(g.create_group("samples"), e.samples)


def write_primitives(
    path: str | Path,
    biped: Biped,
    entries: Iterable[tuple[Primitive, Mapping[str, np.ndarray], Any]],
    *,
    replace: bool = False,
) -> list[str]:
    """Write verified primitives into the ``wpsynth.primitives`` file ``path``, atomically.

    Parameters
    ----------
    path:
        The HDF5 file. Created if missing; otherwise the primitives are added to it (its
        ``/robot`` must describe the same robot as ``biped``).
    biped:
        The robot the primitives were synthesised for (stored in ``/robot`` of a new file).
    entries:
        ``(primitive, samples, report)`` triples: ``samples`` as returned by
        :meth:`Primitive.sample` (uniform grid of step <= 5 ms including both ends), ``report``
        the verification report (an object with ``passed``, ``to_dict()``, ``min_zmp_margin`` and
        optionally ``cost_of_transport``, or a dict with those keys).
    replace:
        Replace stored primitives of the same name; without it a name clash is an error.

    Returns
    -------
    The names written.

    Raises
    ------
    DatabaseError
        A report did not pass (nothing is written, the message names the primitive), invalid
        samples, a name clash, an existing file that is not a database of the same robot, or an
        I/O error. In every case the target file is left as it was and no temporary file remains.
    """
    path = Path(path)
    prepared = [_prepare(biped, prim, samples, report) for prim, samples, report in entries]
    names = [e.prim.name for e in prepared]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise DatabaseError(f"{path}: primitive names given twice: {', '.join(dup)}")
    exists = path.exists()
    if exists:
        from .database import open_database

        with open_database(path) as db:
            which = robot_mismatch(db.robot_record, robot_record(biped))
            if which is not None:
                raise DatabaseError(
                    f"{path}: stored for a different robot ({which} differs from robot "
                    f"{biped.name!r}); write to a new file"
                )
            clash = sorted(set(names) & set(db.names()))
        if clash and not replace:
            raise DatabaseError(
                f"{path}: already holds {', '.join(clash)} (pass replace=True to overwrite)"
            )
    with atomic_replace(path, copy_existing=exists) as tmp:
        with h5py.File(tmp, "a" if exists else "w", libver=LIBVER) as f:
            if exists:
                from .._version import __version__

                f.attrs["wpsynth_version"] = __version__
            else:
                write_root(f)
                write_robot(f, biped)
            prims = f.require_group("primitives")
            for e in prepared:
                if e.prim.name in prims:
                    del prims[e.prim.name]
                _write_entry(prims, e)
            _write_moving_flags(path, f, [e.prim for e in prepared])
            f.flush()
    return names


def _write_moving_flags(path: Path, f: h5py.File, prims: list[Primitive]) -> None:
    """``/flags/<moving flag>``: the joint state of every moving join, written by the first
    primitive naming it; every later one must start or end in it (``STANDARD.flag_state_max``).
    """
    flags = f.require_group("flags")
    for prim in prims:
        for flag, at_end in ((prim.start_flag, False), (prim.end_flag, True)):
            if not is_moving(flag):
                continue
            state = dict(zip("qva", prim.boundary_state(at_end), strict=True))
            if flag not in flags:
                g = flags.create_group(flag)
                for k, x in state.items():
                    write_dataset(g, k, x, units=("rad", "rad/s", "rad/s^2")["qva".index(k)])
                g.attrs["first_named_by"] = prim.name
                continue
            g = flags[flag]
            err = max(float(np.abs(g[k][()] - x).max()) for k, x in state.items())
            if err > STANDARD.flag_state_max:
                raise DatabaseError(
                    f"{path}: {prim.name} {'ends' if at_end else 'starts'} {err:.2e} away from "
                    f"the stored state of {flag} (named by {as_str(g.attrs['first_named_by'])}); "
                    "a moving flag joins one state: write to a new file"
                )
