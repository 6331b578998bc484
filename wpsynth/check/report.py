"""What a verification returns: one :class:`CheckResult` per check and the
:class:`VerificationReport` of a primitive or a walk (its checks, energy figures and grid sizes).

Lengths are reported in mm (:data:`.standard.MM`); a check's ``worst`` and ``limit`` are in its
``unit`` already scaled. ``to_dict`` gives JSON-able dicts (non-finite numbers become None).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .standard import MM

__all__ = ["CheckResult", "VerificationReport"]


@dataclass(frozen=True)
class CheckResult:
    """One check of the standard.

    Attributes
    ----------
    name: Check name (``stored.`` prefix: on the stored samples).
    worst: Worst value over the grid, in ``unit``.
    limit: The standard, in ``unit``; None for a reported (informational) value.
    passed: Whether ``worst`` meets ``limit``.
    unit: Unit of ``worst`` and ``limit`` (``mm``, ``rad``, ``x limit``, ``x mg``, ...).
    where: Time [s] of the worst value (None if it is not a time-local value).
    kind: ``max`` (``worst <= limit`` passes) or ``min`` (``worst >= limit`` passes).
    detail: Which joint/foot/vertex gave the worst value, and context.
    """

    name: str
    worst: float
    limit: float | None
    passed: bool
    unit: str
    where: float | None
    kind: str = "max"
    detail: str = ""

    @classmethod
    def from_series(
        cls,
        name: str,
        values: np.ndarray,
        t: np.ndarray,
        limit: float | None,
        unit: str,
        kind: str = "max",
        scale: float = 1.0,
        details: list[str] | None = None,
        where: bool = True,
    ) -> CheckResult | None:
        """The worst of ``values`` over the instants ``t`` (NaN = not applicable there) against
        ``limit`` (``kind`` "max": values must stay <= it, "min": >=), reported in ``unit``
        after multiplying by ``scale``; ``details[i]`` names what is worst at instant i. None
        if nothing applies.
        """
        vals = np.asarray(values, float)
        ok = ~np.isnan(vals)
        if not ok.any():
            return None
        idx = np.flatnonzero(ok)
        j = idx[np.argmax(vals[idx])] if kind == "max" else idx[np.argmin(vals[idx])]
        worst = float(vals[j]) * scale
        lim = None if limit is None else limit * scale
        if lim is None:
            passed = True
        else:
            passed = bool(worst <= lim) if kind == "max" else bool(worst >= lim)
        return cls(
            name=name,
            worst=worst,
            limit=lim,
            passed=passed,
            unit=unit,
            where=float(t[j]) if where else None,
            kind=kind,
            detail=details[j] if details else "",
        )

    @classmethod
    def from_columns(
        cls,
        name: str,
        values: np.ndarray,
        labels: list[str],
        t: np.ndarray,
        limit: float | None,
        unit: str,
        kind: str = "max",
        scale: float = 1.0,
    ) -> CheckResult | None:
        """:meth:`from_series` of the worst column of ``values`` (N x m) at every instant,
        ``labels[c]`` naming column c (a joint, a foot); NaN entries do not count.
        """
        v = np.asarray(values, float)
        pad = np.where(np.isnan(v), -np.inf if kind == "max" else np.inf, v)
        k = np.argmax(pad, axis=1) if kind == "max" else np.argmin(pad, axis=1)
        worst = v[np.arange(v.shape[0]), k]
        return cls.from_series(name, worst, t, limit, unit, kind, scale, [labels[j] for j in k])

    def line(self) -> str:
        """One line: ``name: worst -3.2 mm at t=0.41 s (limit -1 mm)``."""
        s = f"{self.name}: worst {_fmt(self.worst)} {self.unit}"
        if self.where is not None:
            s += f" at t={self.where:.3f} s"
        s += f" (limit {_fmt(self.limit)} {self.unit})" if self.limit is not None else " (reported)"
        if self.detail:
            s += f" [{self.detail}]"
        return s

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict."""
        return {
            "name": self.name,
            "worst": _finite_or_none(self.worst),
            "limit": _finite_or_none(self.limit),
            "passed": bool(self.passed),
            "unit": self.unit,
            "where": None if self.where is None else float(self.where),
            "kind": self.kind,
            "detail": self.detail,
        }


@dataclass(frozen=True)
class VerificationReport:
    """Outcome of :func:`.verify.verify` (a primitive) or :func:`wpsynth.walk.walk.verify_walk`.

    Attributes
    ----------
    passed: Every check passed.
    checks: The checks by name (see the module docstring).
    mechanical_energy: ``int sum_i |tau_i qd_i| dt`` on the dense grid [J].
    positive_work: ``int sum_i max(tau_i qd_i, 0) dt`` [J].
    cost_of_transport: ``mechanical_energy / (m g d)``, d the forward CoM displacement; None if
        |d| < 1 mm.
    min_zmp_margin: Worst ZMP margin in the support polygon, dense grid and stored samples [m].
    dt: Dense grid step [s]; n_dense, n_stored: grid sizes (n_stored 0 without samples).
    verify_time: Wall time of the verification [s].
    """

    passed: bool
    checks: dict[str, CheckResult]
    mechanical_energy: float
    positive_work: float
    cost_of_transport: float | None
    min_zmp_margin: float
    dt: float = 1e-3
    n_dense: int = 0
    n_stored: int = 0
    verify_time: float = 0.0
    extras: dict[str, Any] = field(default_factory=dict)

    def failures(self) -> list[str]:
        """One line per failed check (empty if passed)."""
        return [c.line() for c in self.checks.values() if not c.passed]

    def summary(self) -> str:
        """Multi-line table of every check plus the energy figures."""
        w = max(len(n) for n in self.checks) if self.checks else 10
        head = f"{'check':<{w}}  {'worst':>12}  {'limit':>12}  {'unit':<8} {'t [s]':>7}  result"
        lines = [head, "-" * len(head)]
        for c in self.checks.values():
            where = f"{c.where:7.3f}" if c.where is not None else "       "
            res = "ok" if c.passed else "FAIL"
            if c.limit is None:
                res = "reported"
            lim = "-" if c.limit is None else ("<= " if c.kind == "max" else ">= ") + _fmt(c.limit)
            row = f"{c.name:<{w}}  {_fmt(c.worst):>12}  {lim:>12}  {c.unit:<8} {where}  {res}"
            if c.detail:
                row += f"  {c.detail}"
            lines.append(row)
        lines.append("-" * len(head))
        cot = "n/a" if self.cost_of_transport is None else f"{self.cost_of_transport:.4f}"
        lines.append(
            f"mechanical energy {self.mechanical_energy:.4f} J, positive work "
            f"{self.positive_work:.4f} J, cost of transport {cot}, min ZMP margin "
            f"{MM * self.min_zmp_margin:.2f} mm"
        )
        lines.append(
            f"{'PASSED' if self.passed else 'FAILED'} ({len(self.failures())} of "
            f"{len(self.checks)} checks failed; {self.n_dense} dense points at dt = {self.dt:g} s, "
            f"{self.n_stored} stored samples, {self.verify_time:.2f} s)"
        )
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict (nested; ``checks`` maps names to :meth:`CheckResult.to_dict`)."""
        return {
            "passed": bool(self.passed),
            "mechanical_energy": float(self.mechanical_energy),
            "positive_work": float(self.positive_work),
            "cost_of_transport": (
                None if self.cost_of_transport is None else float(self.cost_of_transport)
            ),
            "min_zmp_margin": _finite_or_none(self.min_zmp_margin),
            "dt": float(self.dt),
            "n_dense": int(self.n_dense),
            "n_stored": int(self.n_stored),
            "verify_time": float(self.verify_time),
            "failures": self.failures(),
            "checks": {k: c.to_dict() for k, c in self.checks.items()},
            **{k: _jsonable(v) for k, v in self.extras.items()},
        }


def _fmt(x: float | None) -> str:
    if x is None:
        return "-"
    x = float(x)
    if x == 0.0 or 1e-3 <= abs(x) < 1e5:
        return f"{x:.4g}"
    return f"{x:.3e}"


def _finite_or_none(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(float(x)) else float(x)


def _jsonable(v: Any) -> Any:
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    return v
