"""The one registry of checks, for primitives and walks alike.

:data:`REGISTRY` lists every check once, in report order: a :class:`Check` names a function
``run(grid, std) -> list[CheckResult | None]`` (:mod:`.physical`, :mod:`.consistency`,
:mod:`.phases`), the subjects it applies to (``"primitive"``, ``"walk"``), whether it also runs
on stored samples (or on the verifier's dense grid only) and whether it needs the samples'
contact wrenches. :func:`run_checks` applies the registry to one :class:`~.grid.Grid`: a
primitive's verification (:func:`.verify.verify`) and a walk's (:func:`.walk.walk_checks`) are
both this one call on their grid, the walk adding its joins (:func:`.walk.join_checks`).

Adding a check
--------------
Write ``def my_check(g: Grid, std: Standard) -> list[CheckResult | None]`` in a module of this
room (e.g. ``contact.py``), naming its rows without the ``stored.`` prefix (the runner adds it),
and add one row to :data:`REGISTRY`: ``Check("my_check", contact.my_check, PRIMITIVE)``. A new
threshold is a field of :class:`~.standard.Standard`. Nothing else changes: the reports, the
CLI and the database store every check the registry gives.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

from . import consistency, contact, phases, physical, solids
from .grid import SUBJECTS, Grid
from .report import CheckResult
from .standard import STANDARD, Standard

__all__ = ["BOTH", "PRIMITIVE", "REGISTRY", "WALK", "Check", "run_checks"]

BOTH = frozenset(SUBJECTS)
PRIMITIVE = frozenset({"primitive"})
WALK = frozenset({"walk"})


@dataclass(frozen=True)
class Check:
    """One entry of the registry.

    Attributes
    ----------
    name: The check's name in the registry (its rows carry their own names).
    run: ``run(grid, std)``: the result rows (None where nothing applies).
    subjects: Where it applies: :data:`BOTH`, :data:`PRIMITIVE` or :data:`WALK`.
    stored: Also on stored samples (False: the verifier's dense grid only).
    wrenches: Only when the samples carry contact wrenches.
    """

    name: str
    run: Callable[[Grid, Standard], Sequence[CheckResult | None]]
    subjects: frozenset[str] = BOTH
    stored: bool = True
    wrenches: bool = False

    def applies(self, g: Grid) -> bool:
        """Whether this check runs on the grid ``g``."""
        return (
            g.subject in self.subjects
            and (g.dense or self.stored)
            and (g.E.has_wrenches or not self.wrenches)
        )


REGISTRY: tuple[Check, ...] = (
    Check("finite", consistency.finite),
    # the physical standard
    Check("contact_slip", physical.contact_slip),
    Check("penetration", physical.penetration),
    Check("stance_motion", physical.stance_motion, PRIMITIVE),
    Check("swing_min_height", physical.swing_min_height),
    Check("foot_separation", physical.foot_separation),
    Check("zmp_margin", physical.zmp_margin),
    Check("ground_wrench_cone", physical.ground_wrench_cone),
    Check("joint_limits", physical.joint_limits),
    Check("contact_forces", physical.contact_forces, wrenches=True),
    Check("cop_margin", physical.cop_margin, wrenches=True),
    Check("wrench_cone", physical.wrench_cone, wrenches=True),
    Check("airborne_wrench", physical.airborne_wrench, wrenches=True),
    Check("contact_height", physical.contact_height, BOTH),
    Check("foot_solid", solids.foot_solid, BOTH, stored=False),
    # the samples as data
    Check("time_grid", consistency.time_grid),
    Check("time_span", consistency.time_span, PRIMITIVE),
    Check("quaternion_norm", consistency.quaternion_norm),
    Check("sample_errors", consistency.sample_errors),
    Check("wrench_balance", consistency.wrench_balance, wrenches=True),
    Check("finite_differences", consistency.finite_differences, PRIMITIVE),
    # a primitive's trajectory, once
    Check("joint_continuity", phases.joint_continuity, PRIMITIVE, stored=False),
    Check("swing_clearance", phases.swing_clearance, PRIMITIVE, stored=False),
    Check("nlp_split", phases.nlp_split, PRIMITIVE, stored=False),
    Check("landings", contact.landings, PRIMITIVE, stored=False),
)
"""Every check, in report order (module docstring)."""


def run_checks(
    g: Grid,
    std: Standard = STANDARD,
    prefix: str = "",
    registry: Sequence[Check] = REGISTRY,
) -> dict[str, CheckResult]:
    """The results of every check of ``registry`` that applies to ``g`` (:meth:`Check.applies`),
    by name, each name prefixed by ``prefix`` (``"stored."`` for stored samples).
    """
    out: dict[str, CheckResult] = {}
    for check in registry:
        if not check.applies(g):
            continue
        for r in check.run(g, std):
            if r is not None:
                out[prefix + r.name] = replace(r, name=prefix + r.name) if prefix else r
    return out
