"""The per-sample constraint rows of the primitive NLP (:mod:`.nlp`) and their bounds.

Which row of the compiled per-sample function (:class:`~.compiled.SampleLayout` ``g``) is a
constraint at which sample, with which bounds, one family per method of :class:`SampleRows`:
dynamics, power slacks, ZMP, swing (landings, :meth:`SampleRows._swing`), rest, rolling and
held contacts. Bounds that depend on the spec are filled in by :meth:`SampleRows.bounds`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..model.robot import HEEL_VERTICES
from .compiled import REST_ROWS, SampleLayout
from .layouts import CONTACT_ROWS, CONTACT_VERTICES, Contact, PhaseStructure
from .spec_fields import STAIR_BASE_TILT, SWING_HEIGHT  # SWING_HEIGHT: a spec's default

__all__ = [
    "HOLD_BAND",
    "LANDING_SAMPLES",
    "SWING_HEIGHT",
    "SampleRows",
    "TOUCHDOWN_REST",
    "VERTICAL_BAND",
]

HOLD_BAND = 2e-5  # [m] a held contact coordinate between its hold instants (see SampleRows)
#: swing samples before the touch-down with the sole over its footprint (two: with one, 2 mm
#: up, the 0.20 m step took 4.5 J instead of 1.7). None after the lift-off: one cost the TULip
#: 0.20 m cycle 2.17 J instead of 1.53 J; without it the toe leaves within 1 mm of the floor
#: for one sample interval, 2.1 mm along it, reported as ``liftoff_travel``.
LANDING_SAMPLES = 2
VERTICAL_BAND = 1e-4  # [m] there, the corners' horizontal distance from their contact points
#: the rest rows of the heel corners: zero velocity and acceleration at a touch-down
TOUCHDOWN_REST = tuple(i for i, (v, _) in enumerate(REST_ROWS) if v in HEEL_VERTICES)


@dataclass
class _Row:
    """One candidate row of one sample: bounds, family label and spec-dependent bounds."""

    lo: float = -np.inf
    hi: float = np.inf
    label: str | None = None
    dynamic: tuple[str, Any] | None = None


class SampleRows:
    """The nonlinear constraint rows of an NLP and how their bounds follow from a spec.

    ``global_rows[ip]`` is a (rows per sample x samples) table of global constraint numbers,
    -1 where a row of the per-sample function is no constraint at that sample. Rows are
    numbered sample by sample, so that ``vec(G)[selected]`` of the mapped per-sample function
    is already in order. Bounds that depend on the spec (support polygon, clearance, contact
    targets, collision) are listed per kind in ``dynamic`` and filled in at solve time. Where
    two constraints hold one expression at one sample (a swing corner above the floor and
    above the clearance) they are one row with the tighter bound.

    Each constraint family is one method that marks its rows of a sample: :meth:`_dynamics`,
    :meth:`_power`, :meth:`_zmp`, :meth:`_swing` and :meth:`_rolling_contact`.
    """

    def __init__(
        self, first_row: int, stairs: bool = False, tilt: float = STAIR_BASE_TILT,
        crease: bool = False,
    ) -> None:  # fmt: skip
        #: a terrain structure: the swing corners' forward positions are rows too (bounded per
        #: sample by :func:`~wpsynth.model.terrain.corner_bounds`), the base's tilt is bounded
        #: by ``tilt`` [rad], the foot's solid by the ``upper`` rows
        self.stairs = stairs
        self.tilt = tilt
        #: a crease: the other sole's corners have the ``plane`` rows (:mod:`.crease`)
        self.crease = crease
        self.n_rows = first_row
        self.global_rows: list[np.ndarray] = []
        self.first: list[int] = []
        self.labels: list[str] = []
        self.lb: list[float] = []
        self.ub: list[float] = []
        self.dynamic: dict[str, list[tuple[int, Any]]] = {
            k: []
            for k in ("zmp", "swing_z", "stair_x", "surface_z", "collision", "hold", "band",
                      "vertical", "upper_x", "plane")
        }  # fmt: skip

    @staticmethod
    def hold_rows(contact: Contact) -> dict[int, int]:
        """Corner row (3 vertex + coordinate) -> offset into that phase's contact points."""
        out = {}
        for iv, coords in CONTACT_ROWS[contact]:
            vtx = CONTACT_VERTICES[contact][iv]
            for c in coords:
                out[3 * vtx + c] = 3 * iv + c
        return out

    @staticmethod
    def landing_start(ph: PhaseStructure) -> int:
        """The first swing sample held over the landing footprint (:meth:`_swing`)."""
        mid = int(np.argmin(np.abs(ph.s - 0.5)))
        return max(len(ph.s) - 1 - LANDING_SAMPLES, mid + 1)

    # -- families ------------------------------------------------------------------------------
    @staticmethod
    def _dynamics(rows: list[_Row], g: dict[str, slice]) -> None:
        """Base residual of the inverse dynamics = 0; lifted torques = inverse dynamics."""
        for r in range(g["res"].start, g["res"].stop):
            rows[r] = _Row(0.0, 0.0, "residual")
        for r in range(g["tau"].start, g["tau"].stop):
            rows[r] = _Row(0.0, 0.0, "torque")

    @staticmethod
    def _power(rows: list[_Row], g: dict[str, slice]) -> None:
        """Power slacks: s - tau q' >= 0 and s + tau q' >= 0."""
        for key in ("pow_pos", "pow_neg"):
            for r in range(g[key].start, g[key].stop):
                rows[r] = _Row(0.0, np.inf, "power_" + key[4:])

    @staticmethod
    def _zmp(rows: list[_Row], g: dict[str, slice], ip: int) -> None:
        """ZMP in the phase's support polygon shrunk by the margin (``A zmp <= b``)."""
        for i, r in enumerate(range(g["zmp"].start, g["zmp"].stop)):
            rows[r] = _Row(label="zmp", dynamic=("zmp", (ip, i)))

    def _swing(self, rows, g, ip, ph, phases, j) -> None:
        """A foot in the air: corners above the floor, above the clearance at mid-swing, clear
        of the stance sole laterally, and down where the next phase holds it at the end.

        It comes down onto the floor, it does not skim along it into its touch-down (a sole
        within 1 mm of the floor and moving slides on it, :mod:`wpsynth.check.contact`). Every
        corner is the spec's ``swing_height`` (:data:`SWING_HEIGHT`, 1 mm, by default) above the
        floor at every swing sample but the last ones,
        and at the last :data:`LANDING_SAMPLES` samples before the touch-down the corners the
        next contact holds are within :data:`VERTICAL_BAND` horizontally of their points (a
        vertical prism over the footprint, the first of those samples at that height too): from
        the first sample on, every sample interval joins two points of one convex set that
        keeps the sole off the floor or over its footprint. The landing edge touches down at
        rest (velocity and acceleration: no impact), so that it stays on its points between the
        samples that hold it after. Between samples the polynomial path leaves the straight
        segment a little; the dense check measures how much. Only the first interval, from the
        lift-off to the first sample, may skim (``liftoff_travel``; holding the sole over its
        lift-off points there too costs energy, see :data:`LANDING_SAMPLES`). Without the height
        over the first half of the swing the optimum moved the skimming to the lift-off: the
        0.25 -> 0.30 m transition's toe slid 37 mm within 1 mm of the floor after its lift-off
        (14.6 mm before these rows).
        """
        N, P = len(ph.s), len(phases)
        mid = int(np.argmin(np.abs(ph.s - 0.5)))  # exactly 0.5 (see PhaseStructure)
        touchdown = ip + 1 < P and phases[ip + 1].contact is not Contact.AIR
        hold_next = self.hold_rows(phases[ip + 1].contact) if touchdown else {}
        first_over = self.landing_start(ph)  # first sample over the footprint
        over_next = touchdown and first_over <= j < N - 1
        high = j <= first_over or not touchdown
        for cr in range(12):
            r, coord = g["corners"].start + cr, cr % 3
            # a corner's height: ``swing_height`` above the ground under it (``high``), the
            # clearance at mid-swing (``mid``), above the landing surface (``low``: over the
            # footprint, and the corners that have not landed at the touch-down); the bound
            # follows from the spec (:meth:`bounds`)
            at = (ip, j, cr // 3)
            if coord == 2 and ph.s[j] < 1.0:
                level = "mid" if j == mid else "high" if high else "low"
                rows[r] = _Row(label="clearance" if level == "mid" else "swing_z",
                               dynamic=("swing_z", (*at, level)))  # fmt: skip
            if touchdown and j == N - 1 and cr in hold_next:
                off = hold_next[cr]
                rows[r] = _Row(label=f"touchdown{off // 3}", dynamic=("hold", (ip + 1, off)))
            elif coord == 2 and j == N - 1:
                rows[r] = _Row(label="swing_z", dynamic=("swing_z", (*at, "low")))
            elif over_next and coord < 2 and cr in hold_next:
                rows[r] = _Row(label="landing_xy", dynamic=("vertical", (ip + 1, hold_next[cr])))
            elif self.stairs and coord == 0 and j < N - 1:
                rows[r] = _Row(label="stair_x", dynamic=("stair_x", at))
        if touchdown and j == N - 1 and not ph.rest_end:
            # touch-down without impact: the landing edge at rest (velocity and acceleration)
            for key in ("rest_v", "rest_a"):
                for i in TOUCHDOWN_REST:
                    rows[g[key].start + i] = _Row(0.0, 0.0, f"touchdown_{key}")
        # no foot collision: every corner beyond this sample's separating line (bound filled
        # in per sample by :func:`separating_lines`)
        for r in range(g["coll"].start, g["coll"].stop):
            rows[r] = _Row(label="collision", dynamic=("collision", (ip, j)))

    @staticmethod
    def _rest(rows: list[_Row], g: dict[str, slice], ph: PhaseStructure, j: int) -> None:
        """The other sole at rest at the last sample of a phase with ``rest_end`` (and at the
        first sample of a free start, ``rest_first``): its corner velocities and accelerations
        (:data:`~.compiled.REST_ROWS`) vanish.
        """
        if not ((ph.rest_end and j == len(ph.s) - 1) or (ph.rest_first and j == 0)):
            return
        for key in ("rest_v", "rest_a"):
            for r in range(g[key].start, g[key].stop):
                rows[r] = _Row(0.0, 0.0, key)

    def _rolling_contact(self, rows, g, ip, ph, phases, j) -> None:
        """A foot on an edge or flat: held at its instants (and at a flat touch-down, and at a
        rest end), its held coordinates within :data:`HOLD_BAND` of their points and its other
        corners above the floor at the other samples.
        """
        N, P = len(ph.s), len(phases)
        hold_here = self.hold_rows(ph.contact)
        flat_next = self.hold_rows(Contact.FLAT)
        # a free start (``rest_first``): the contact held at the first sample too, and the sole
        # flat there (one heel corner on the floor besides the held toe edge)
        start_hold = ph.rest_first and j == 0
        fixed = (ph.s[j] == 0.0 and not start_hold) or (ip == P - 1 and ph.s[j] == 1.0)
        free = (
            j not in ph.contact_idx and not fixed and not (ph.flat_touchdown_after and j == N - 1)
            and not start_hold
        )  # fmt: skip
        heel_z = 3 * HEEL_VERTICES[0] + 2
        for cr in range(12):
            r, coord = g["corners"].start + cr, cr % 3
            rest_hold = ph.rest_end and not ph.flat_touchdown_after and j == N - 1
            if (j in ph.contact_idx or rest_hold or start_hold) and cr in hold_here:
                off = hold_here[cr]
                rows[r] = _Row(label=f"{ph.contact.value}{off // 3}", dynamic=("hold", (ip, off)))
            elif start_hold and ph.contact is Contact.TOE and cr == heel_z:
                rows[r] = _Row(label="flat_start", dynamic=("surface_z", (ip, "on")))
            elif ph.flat_touchdown_after and j == N - 1 and cr in flat_next:
                off = flat_next[cr]
                rows[r] = _Row(label=f"flat_touchdown{off // 3}", dynamic=("hold", (ip + 1, off)))
            elif free and cr in hold_here:
                # between the hold instants the held coordinates stay in a band about their
                # points (inequalities: inactive ones keep the system regular, where equalities
                # at more instants make it degenerate, see PhaseStructure)
                off = hold_here[cr]
                rows[r] = _Row(label=f"{ph.contact.value}_band", dynamic=("band", (ip, off)))
            elif ph.contact is not Contact.FLAT and coord == 2 and free:
                rows[r] = _Row(label="rolling_z", dynamic=("surface_z", (ip, "above")))

    # -- numbering -----------------------------------------------------------------------------
    def add_phase(self, ip: int, phases, lay: SampleLayout) -> None:
        """Number the rows of phase ``ip``, sample by sample."""
        ph = phases[ip]
        g = lay.g
        table = np.full((lay.ng, len(ph.s)), -1)
        self.first.append(self.n_rows)
        for j in range(len(ph.s)):
            rows = [_Row() for _ in range(lay.ng)]
            self._dynamics(rows, g)
            self._power(rows, g)
            self._zmp(rows, g, ip)
            if ph.contact is Contact.AIR:
                self._swing(rows, g, ip, ph, phases, j)
            else:
                self._rolling_contact(rows, g, ip, ph, phases, j)
            self._rest(rows, g, ph, j)
            if self.stairs:
                bound = float(np.sin(self.tilt))
                for r in range(g["tilt"].start, g["tilt"].stop):
                    rows[r] = _Row(-bound, bound, "base_tilt")
                for c, r in enumerate(range(g["upper"].start, g["upper"].stop)):
                    rows[r] = _Row(label="foot_top_x", dynamic=("upper_x", (ip, j, c)))
            if self.crease:
                for c, r in enumerate(range(g["plane"].start, g["plane"].stop)):
                    rows[r] = _Row(label="crease_plane", dynamic=("plane", (ip, j, c)))
            for r, row in enumerate(rows):
                if row.label is None:
                    continue
                table[r, j] = self.n_rows
                if row.dynamic is not None:
                    self.dynamic[row.dynamic[0]].append((self.n_rows, row.dynamic[1]))
                self.labels.append(row.label)
                self.lb.append(row.lo)
                self.ub.append(row.hi)
                self.n_rows += 1
        self.global_rows.append(table)

    def bounds(
        self,
        first: int,
        zmp_b: list[np.ndarray],
        clearance: float,
        collision: dict[tuple[int, int], float],
        points: list[np.ndarray],
        swing_height: float = SWING_HEIGHT,
        terrain: dict[tuple[int, int, int], tuple[float, float, float, float]] | None = None,
        landing_height: float = 0.0,
        surfaces: tuple[float, ...] | None = None,
        upper: dict[tuple[int, int, int], tuple[float, float]] | None = None,
        planes: dict[tuple[int, int, int], float] | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Numeric bounds of the nonlinear rows (global rows ``first ..``).

        ``terrain``: per swing sample and corner ``(phase, sample, corner)`` the stair bounds
        ``(x_lo, x_hi, z_lo, ground)`` (:func:`~wpsynth.model.terrain.corner_bounds`; None on flat
        ground, where ``high`` rows are ``swing_height`` above the floor); ``landing_height``:
        the height of the surface the swing lands on (the ``low`` rows); ``surfaces``: per
        phase the height of the other foot's surface (the spec's numbers, exactly 0 on flat
        ground: the held points' forward-kinematics heights differ from it by 1e-16, which
        changed Ipopt's path; None: all 0); ``upper``: per sample and corner the bounds
        ``(x_lo, x_hi)`` of the foot's top corners (:func:`~.stairs.upper_bounds`; free where
        missing); ``planes``: per sample and corner the lower bound of its ``plane`` row
        (:func:`~.crease.plane_bounds`; free where missing).
        """
        lb = np.array(self.lb)
        ub = np.array(self.ub)
        for row, (ip, i) in self.dynamic["zmp"]:
            ub[row - first] = zmp_b[ip][i]
        for row, (ip, j, corner, level) in self.dynamic["swing_z"]:
            z_lo, ground = (swing_height, 0.0) if terrain is None else terrain[(ip, j, corner)][2:]
            if level == "mid":
                z_lo = max(z_lo, ground + clearance)
            elif level == "low":
                z_lo = landing_height
            lb[row - first] = z_lo
        for row, at in self.dynamic["stair_x"]:
            lb[row - first], ub[row - first] = terrain[at][:2]
        for row, (ip, how) in self.dynamic["surface_z"]:
            # the height of the surface the other foot stands on
            z = 0.0 if surfaces is None else float(surfaces[ip])
            lb[row - first] = z
            ub[row - first] = z if how == "on" else np.inf
        for row, at in self.dynamic["upper_x"]:
            lb[row - first], ub[row - first] = (upper or {}).get(at, (-np.inf, np.inf))
        for row, at in self.dynamic["plane"]:
            lb[row - first] = (planes or {}).get(at, -np.inf)
        for row, at in self.dynamic["collision"]:
            lb[row - first] = collision[at]
        for row, (ip, off) in self.dynamic["hold"]:
            lb[row - first] = ub[row - first] = points[ip][off]
        for row, (ip, off) in self.dynamic["band"]:
            # a height only above its point (the floor), a horizontal coordinate either side
            point = points[ip][off]
            lb[row - first] = point if off % 3 == 2 else point - HOLD_BAND
            ub[row - first] = point + HOLD_BAND
        for row, (ip, off) in self.dynamic["vertical"]:
            lb[row - first] = points[ip][off] - VERTICAL_BAND
            ub[row - first] = points[ip][off] + VERTICAL_BAND
        return lb, ub
