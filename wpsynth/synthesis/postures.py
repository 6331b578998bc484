"""Statically stable boundary postures: one small NLP per (robot, flag), solved once and cached.

The posture of a flag is found with the kinematic tree rooted at the *loaded* foot's sole (the
stance sole: the foot carrying the weight; the left one at ``stand``), its sole frame at the
world origin:

    min ||q - q_nominal||^2
    s.t. other sole frame at the flag's relative pose (:func:`..motion.flags.relative_pose`:
         position and yaw; its height ``dz`` on a stair), flat,
         FCoM = centre of the loaded sole (or midway between the sole centres at stand); on a
         slope (a flag with ``slope``) the FCoM is the CoM's projection along the gravity that
         leans in the stance sole frame (``x - z tan(slope)``), and the base is free to lean,
         joint limits shrunk by ``POSTURE_LIMIT_MARGIN``,
         on stairs (a flag with ``dz``) the base tilted by at most ``STAIR_BASE_TILT`` about
         each horizontal axis (feet a tread apart and at two heights tilted TULip's base by
         0.33-0.46 rad without it).

Zero velocity and acceleration make the ZMP equal to the FCoM (report §4.2.1). Because every
primitive that names a flag takes the posture from here (never re-optimising it), every
primitive starting or ending at a flag has the identical joint vector.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from ..errors import SynthesisFailed
from ..files import atomic_replace
from ..model.dynamics import SymbolicBiped
from ..model.robot import Biped, Side
from ..motion.flags import (
    PostureFlag,
    Weight,
    relative_height,
    relative_pose,
    relative_transform,
)
from .spec_fields import STAIR_BASE_TILT

POSTURE_LIMIT_MARGIN = 0.05  # [rad] kept from the position limits in boundary postures
POSTURE_TOL = 1e-10


@dataclass(frozen=True)
class Posture:
    """A solved boundary posture.

    Attributes
    ----------
    flag: Its flag.
    stance: The sole at the world origin when the posture was solved (the loaded foot).
    q_joints: Joint positions [rad] (order of ``Biped.joint_names``).
    other_sole_position: World position of the other sole frame [m] (stance sole at origin).
    com: World CoM [m].
    """

    flag: PostureFlag
    stance: Side
    q_joints: np.ndarray
    other_sole_position: np.ndarray
    com: np.ndarray


def stance_of(flag: PostureFlag) -> Side:
    """The stance foot of a posture: the loaded one, or the left one at stand."""
    return flag.loaded_side or Side.LEFT


def other_sole_target(flag: PostureFlag, stance: Side) -> np.ndarray:
    """World position of the non-stance sole frame, stance sole frame at the origin [m] (on a
    stair its height is the flag's ``dz``, signed by which foot is in front).
    """
    x, y, _ = relative_pose(flag, stance)
    return np.array([x, y, relative_height(flag, stance)])


def other_sole_yaw(flag: PostureFlag, stance: Side) -> float:
    """Yaw [rad] of the non-stance sole frame, stance sole frame at the origin."""
    return relative_pose(flag, stance)[2]


def sole_centre(biped: Biped, side: Side) -> np.ndarray:
    """Centroid of the sole contact rectangle in the sole frame (x, y) [m]."""
    return biped.foot.vertices(side).mean(axis=0)


def fcom_target(biped: Biped, flag: PostureFlag, stance: Side) -> np.ndarray:
    """Where the FCoM must be for ``flag`` (world xy, stance sole at origin)."""
    c_stance = sole_centre(biped, stance)
    if flag.weight is not Weight.BOTH:
        return c_stance
    c_other = other_sole_target(flag, stance)[:2] + sole_centre(biped, stance.other)
    return 0.5 * (c_stance + c_other)


def stance_slope(flag: PostureFlag, stance: Side) -> float:
    """[deg] the slope of the ``stance`` sole's plane at ``flag``: the flag's ``slope`` under
    the rear sole, and that plus its ``pitch`` under the front one (two planes).
    """
    return flag.slope + (flag.pitch if flag.front is stance else 0.0)


def fcom_of(com: np.ndarray, flag: PostureFlag, stance: Side) -> np.ndarray:
    """The FCoM (xy) of a static CoM at ``flag`` (``stance`` sole frame): the CoM's projection
    along gravity onto the sole plane, which leans on a slope
    (:func:`~wpsynth.model.terrain.slope_gravity`).
    """
    t = np.tan(np.radians(stance_slope(flag, stance)))
    return np.array([com[0] - t * com[2], com[1]])


def robot_key(biped: Biped) -> str:
    """Digest of what a robot's postures and compiled functions depend on."""
    h = hashlib.sha256()
    h.update(biped.urdf_text.encode())
    h.update(json.dumps(biped.joint_names).encode())
    h.update(np.asarray(biped.locked_joint_positions, float).tobytes())
    h.update(np.asarray(biped.nominal_joints, float).tobytes())
    h.update(repr(biped.foot).encode())
    return h.hexdigest()[:16]


def cache_dir() -> Path:
    """Where postures and compiled code are cached (``WPSYNTH_CACHE`` or ``~/.cache/wpsynth``)."""
    return Path(os.environ.get("WPSYNTH_CACHE", Path.home() / ".cache" / "wpsynth"))


class PostureSolver:
    """Solves and caches the boundary postures of one robot."""

    def __init__(self, biped: Biped, sym: SymbolicBiped | None = None) -> None:
        self.biped = biped
        self.sym = sym or SymbolicBiped(biped)
        self._memo: dict[str, Posture] = {}
        self._nlp: dict[Side, ca.Function] = {}
        self._key = robot_key(biped)

    def _solver(self, stance: Side, upright: bool = False, slope: bool = False):
        if (stance, upright, slope) in self._nlp:
            return self._nlp[(stance, upright, slope)]
        b, S = self.biped, self.sym
        n = b.n_joints
        q = ca.SX.sym("q", n)
        z = ca.SX.zeros(n)
        st = S.rooted_state(stance, q, z, z)
        other_fid = b.sole_frame_ids[stance.other]
        p_other, _, _, R_other = S.frame_kinematics(st, other_fid)
        com, _, _ = S.com_and_momentum_rate(st)
        par = ca.SX.sym("p", 3 + 2 + 2 + n + 2 * slope)
        target, fcom, cs, q_nom = par[:3], par[3:5], par[5:7], par[7 : 7 + n]
        fc = com[:2]  # the FCoM; on a slope the CoM's projection along the leaning gravity
        pitch = 0.0  # R[0, 2] of the other sole: -sin of its pitch (two planes)
        if slope:
            fc = ca.vertcat(com[0] - par[7 + n] * com[2], com[1])
            pitch = par[8 + n]
        # flat (R[0,2] = R[1,2] = 0, with R[2,2] > 0) and its x axis at the yaw (c, s):
        # -s R[0,0] + c R[1,0] = 0 (at yaw 0: R[1,0] = 0)
        heading = -cs[1] * R_other[0, 0] + cs[0] * R_other[1, 0]
        g = ca.vertcat(p_other - target, R_other[0, 2] - pitch, R_other[1, 2], heading, fc - fcom)
        n_eq = g.numel()
        if upright:  # the base's z axis within the tilt cone (rows after the equalities)
            g = ca.vertcat(g, st.R_base[0, 2], st.R_base[1, 2])
        w = ca.DM(np.ones(n))
        f = ca.sumsqr(w * (q - q_nom))
        nlp = {"x": q, "p": par, "f": f, "g": g}
        opts = {
            "ipopt.print_level": 0,
            "print_time": False,
            "ipopt.tol": 1e-12,
            "ipopt.constr_viol_tol": POSTURE_TOL,
            "ipopt.max_iter": 300,
            "ipopt.sb": "yes",
        }
        name = f"posture_{stance.value}" + ("_upright" if upright else "")
        name += "_slope" if slope else ""
        solver = ca.nlpsol(name, "ipopt", nlp, opts)
        yaw = ca.atan2(R_other[1, 0], R_other[0, 0])
        post = ca.Function(
            "posture_eval", [q], [p_other, com, yaw], ["q"], ["other_sole", "com", "yaw"]
        )
        self._nlp[(stance, upright, slope)] = (solver, post, n_eq, g.numel() - n_eq, slope)
        return self._nlp[(stance, upright, slope)]

    def _cache_file(self) -> Path:
        return cache_dir() / "postures" / f"{self.biped.name}-{self._key}.json"

    def _load_disk(self) -> dict:
        f = self._cache_file()
        if f.is_file():
            try:
                return json.loads(f.read_text())
            except (OSError, ValueError):
                return {}
        return {}

    def posture(self, flag: PostureFlag) -> Posture:
        """The posture of ``flag`` (from memory, disk cache, or solved now)."""
        flag = flag.canonical()
        # a stair posture's key names its tilt bound (a cached posture of another bound is not it)
        key = str(flag) + (f"|tilt<={STAIR_BASE_TILT}" if flag.dz != 0.0 else "")
        if key in self._memo:
            return self._memo[key]
        stance = stance_of(flag)
        solver, post, ng, n_tilt, _ = self._solver(
            stance, upright=flag.dz != 0.0, slope=flag.slope != 0.0 or flag.pitch != 0.0
        )
        disk = self._load_disk()
        mirrored = self._mirrored(flag, stance, post)
        if mirrored is not None:
            q = mirrored
            if key not in disk:
                self._store(key, q)
        elif key in disk:
            q = np.array(disk[key])
        else:
            q = self._solve(flag, stance, solver, ng, n_tilt)
            self._store(key, q)
        p_other, com, _ = (np.array(x).ravel() for x in post(q))
        pst = Posture(flag=flag, stance=stance, q_joints=q, other_sole_position=p_other, com=com)
        self._memo[key] = pst
        return pst

    def _store(self, key: str, q: np.ndarray) -> None:
        """Add a posture to the disk cache (atomic replace of the cache file)."""
        disk = self._load_disk()
        disk[key] = q.tolist()
        f = self._cache_file()
        f.parent.mkdir(parents=True, exist_ok=True)
        with atomic_replace(f) as tmp:
            tmp.write_text(json.dumps(disk, indent=1))

    def _mirrored(self, flag: PostureFlag, stance: Side, post) -> np.ndarray | None:
        """The exact mirror image of the left-front twin's posture, if it is valid here.

        Flags with the right foot in front are the mirror images of left-front ones. Where the
        robot is symmetric (checked: the mirrored joints meet this flag's targets to 1e-10), the
        posture is that exact mirror image, so mirrored primitives join exactly; otherwise the
        flag gets its own solved posture.
        """
        from ..motion.mirror import mirror_flag

        if flag.front is None or flag.front is Side.LEFT:
            return None
        try:
            twin = self.posture(mirror_flag(flag))
        except SynthesisFailed:
            return None  # solve this flag on its own (and report it by its own name)
        q = self.biped.mirror_joints(twin.q_joints)
        p_other, com, yaw = (np.array(x).ravel() for x in post(q))
        err = max(
            float(np.abs(p_other - other_sole_target(flag, stance)).max()),
            abs(float(yaw[0]) - other_sole_yaw(flag, stance)),
            float(np.abs(fcom_of(com, flag, stance) - fcom_target(self.biped, flag, stance)).max()),
        )
        lo, hi = self.biped.limits.lower, self.biped.limits.upper
        if err < 1e-10 and np.all(q >= lo) and np.all(q <= hi):
            return q
        return None

    def _solve(self, flag: PostureFlag, stance: Side, solver, ng: int, n_tilt: int) -> np.ndarray:
        b = self.biped
        target = other_sole_target(flag, stance)
        fcom = fcom_target(b, flag, stance)
        a = other_sole_yaw(flag, stance)
        par = np.concatenate([target, fcom, [np.cos(a), np.sin(a)], b.nominal_joints])
        if flag.slope or flag.pitch:  # the stance sole's slope, the other sole's pitch
            par = np.append(par, [np.tan(np.radians(stance_slope(flag, stance))),
                                  -np.sin(relative_transform(flag, stance)[2])])  # fmt: skip
        lo = b.limits.lower + POSTURE_LIMIT_MARGIN
        hi = b.limits.upper - POSTURE_LIMIT_MARGIN
        x0 = np.clip(b.nominal_joints, lo, hi)
        tilt = float(np.sin(STAIR_BASE_TILT))
        lbg = np.concatenate([np.zeros(ng), np.full(n_tilt, -tilt)])
        ubg = np.concatenate([np.zeros(ng), np.full(n_tilt, tilt)])
        sol = solver(x0=x0, p=par, lbx=lo, ubx=hi, lbg=lbg, ubg=ubg)
        stats = solver.stats()
        q = np.array(sol["x"]).ravel()
        g = np.array(sol["g"]).ravel()
        viol = float(max(np.max(np.abs(g[:ng])), np.max(np.abs(g[ng:]) - tilt, initial=0.0)))
        if not stats.get("success", False) or viol > 1e-8:
            raise SynthesisFailed(
                f"posture {flag}",
                stats.get("return_status", "?"),
                stats,
                why=f"no statically stable posture within the joint limits (constraint "
                f"violation {viol:.2e}: other sole target {target.round(4).tolist()}, "
                f"FCoM target {fcom.round(4).tolist()})",
            )
        return q
