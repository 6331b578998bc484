"""Validators of TOML fields (robot files and primitive specifications): each raises one
:class:`~..errors.SpecError` naming the file, the field and the allowed values.
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from ..errors import SpecError


def parse_toml(text: str, path: str | Path) -> dict[str, Any]:
    """The table of TOML ``text``; ``path`` names it in the error if it is not valid TOML."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(path, "<file>", f"not valid TOML: {exc}") from exc


def read_text(path: str | Path, what: str) -> str:
    """The text of the file ``path``, ``what`` it is in the errors (e.g. "robot file"): one
    :class:`~..errors.SpecError` if it is missing or unreadable.
    """
    path = Path(path)
    if not path.is_file():
        raise SpecError(path, "<file>", f"{what} not found (cannot read it)")
    try:
        return path.read_text()
    except OSError as exc:
        raise SpecError(path, "<file>", f"cannot read the {what}: {exc.strerror}") from exc


def read_toml(path: str | Path, what: str) -> dict[str, Any]:
    """The table of the TOML file ``path`` (:func:`read_text`, then :func:`parse_toml`)."""
    return parse_toml(read_text(path, what), path)


def _interval(lo: float, hi: float, lo_open: bool) -> str:
    return f"{'(' if lo_open else '['}{lo}, {hi}]"


def number(
    path: str | Path,
    fld: str,
    value: Any,
    lo: float = -math.inf,
    hi: float = math.inf,
    lo_open: bool = False,
) -> float:
    """``value`` as a float in ``lo < x <= hi`` (``lo <= x`` unless ``lo_open``).

    With an upper bound the message names the interval; without one, a lower bound reads
    ``must be > lo`` (``>=``).
    """
    bounded = math.isfinite(hi)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        where = f" in {_interval(lo, hi, lo_open)}" if bounded else ""
        raise SpecError(path, fld, f"expected a number{where}, got {value!r}")
    x = float(value)
    if not bounded:
        if not math.isfinite(x):
            raise SpecError(path, fld, f"must be finite, got {x}")
        if (x <= lo) if lo_open else (x < lo):
            raise SpecError(path, fld, f"must be {'>' if lo_open else '>='} {lo:g}, got {x}")
        return x
    if not ((x > lo if lo_open else x >= lo) and x <= hi):
        raise SpecError(path, fld, f"{x} is outside the allowed range {_interval(lo, hi, lo_open)}")
    return x


def integer(path: str | Path, fld: str, value: Any, lo: int, hi: int) -> int:
    """``value`` as an int in ``[lo, hi]``."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise SpecError(path, fld, f"expected an integer in [{lo}, {hi}], got {value!r}")
    if not lo <= value <= hi:
        raise SpecError(path, fld, f"{value} is outside the allowed range [{lo}, {hi}]")
    return value


class _Required:
    def __repr__(self) -> str:
        return "REQUIRED"


#: The default of a :class:`Field` that must be given.
REQUIRED: Any = _Required()


@dataclass(frozen=True)
class Field:
    """One field of a TOML table, declared once: its key, type, range, default and meaning.

    ``type`` is ``float`` (a number in ``lo < x <= hi``, ``lo <= x`` unless ``lo_open``),
    ``int`` (in ``[lo, hi]``), ``bool``, ``str`` (one of ``choices``, or matching ``pattern``),
    ``list`` (of ``items``: numbers in the range, sorted, or strings of ``choices``) or
    ``dict`` (a table, read by its own fields). :meth:`read` validates and returns the value,
    or raises one :class:`~..errors.SpecError` naming the file, the field and the reason.
    """

    key: str
    type: type
    doc: str
    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    default: Any = REQUIRED
    choices: tuple[str, ...] = ()
    pattern: str | None = None
    items: type = float

    def read(self, path: str | Path, table: dict[str, Any], prefix: str = "", **override) -> Any:
        """The value of this field in ``table`` (a table named ``prefix`` in its file), or its
        default when absent; ``override`` replaces declared attributes for this read (e.g. a
        larger ``lo``, or a ``default`` that depends on other fields).
        """
        f = replace(self, **override) if override else self
        if f.key not in table:
            if f.default is REQUIRED:
                raise SpecError(path, prefix + f.key, f"missing ({f.doc})")
            return f.default
        return f.check(path, prefix + f.key, table[f.key])

    def check(self, path: str | Path, fld: str, value: Any) -> Any:
        """``value`` validated as this field's (``fld``: its full name in the file)."""
        if self.type is float:
            return number(path, fld, value, self.lo, self.hi, self.lo_open)
        if self.type is int:
            return integer(path, fld, value, int(self.lo), int(self.hi))
        if self.type is bool:
            if not isinstance(value, bool):
                raise SpecError(path, fld, f"expected true or false, got {value!r}")
            return value
        if self.type is dict:
            if not isinstance(value, dict):
                raise SpecError(path, fld, f"expected a table ({self.doc})")
            return value
        if self.type is list:
            if not isinstance(value, list):
                what = "numbers" if self.items is float else "strings"
                raise SpecError(path, fld, f"expected a list of {what} ({self.doc})")
            item = replace(self, key=self.key.removesuffix("s"), type=self.items)
            out = [item.check(path, f"{fld}[{i}]", v) for i, v in enumerate(value)]
            return sorted(out) if self.items is float else out
        return self._string(path, fld, value)

    def _string(self, path: str | Path, fld: str, value: Any) -> str:
        if self.choices and value not in self.choices:
            allowed = ", ".join(self.choices)
            raise SpecError(path, fld, f"unknown {self.key} {value!r} (allowed: {allowed})")
        if not isinstance(value, str):
            raise SpecError(path, fld, f"expected a string ({self.doc}), got {value!r}")
        if self.pattern is not None and not re.fullmatch(self.pattern, value):
            raise SpecError(path, fld, f"expected {self.doc}, got {value!r}")
        return value


def read_table(
    path: str | Path, table: Any, fields: dict[str, Field], name: str = ""
) -> dict[str, Any]:
    """Every field of ``fields`` read from ``table`` (the table ``name`` of the file, ``""`` for
    the top level): unknown keys and a value that is not a table are errors.
    """
    prefix = f"{name}." if name else ""
    if not isinstance(table, dict):
        raise SpecError(path, name or "<file>", f"expected a table ({', '.join(fields)})")
    check_keys(path, table, fields, name)
    return {key: f.read(path, table, prefix) for key, f in fields.items()}


def check_keys(path: str | Path, table: dict[str, Any], allowed: Any, name: str = "") -> None:
    """An error naming the first key of ``table`` that is not in ``allowed``."""
    prefix = f"{name}." if name else ""
    for key in table:
        if key not in allowed:
            raise SpecError(
                path, prefix + key, f"unknown field (allowed: {', '.join(sorted(allowed))})"
            )


def numbers(
    path: str | Path, fld: str, value: Any, n: int, positive: bool = False
) -> tuple[float, ...]:
    """``value`` as a list of ``n`` numbers (each ``> 0`` with ``positive``), e.g. a centre or a
    size in an obstacle or scene file; one error naming the field otherwise.
    """
    what = f"{n} numbers{' > 0' if positive else ''}"
    if not isinstance(value, list) or len(value) != n:
        raise SpecError(path, fld, f"expected a list of {what}, got {value!r}")
    lo = 0.0 if positive else -math.inf
    return tuple(number(path, f"{fld}[{i}]", v, lo, lo_open=positive) for i, v in enumerate(value))


def table_array(path: str | Path, data: dict[str, Any], key: str) -> list[dict[str, Any]]:
    """The array of tables ``[[key]]`` of ``data`` (empty when absent); anything else is an
    error naming the key.
    """
    val = data.get(key, [])
    if not isinstance(val, list) or not all(isinstance(t, dict) for t in val):
        raise SpecError(path, key, f"expected an array of tables [[{key}]], got {val!r}")
    return val


def fields_by_key(*fields: Field) -> dict[str, Field]:
    """A field table: key -> field, in the given order."""
    return {f.key: f for f in fields}


class FrozenMap(dict):
    """A dict that cannot change: a frozen value's table (a spec's phases or Ipopt options).
    Equal to a dict of the same items; hashable (its values must be); picklable.
    """

    __slots__ = ()

    def _frozen(self, *args: Any, **kwargs: Any) -> Any:
        raise TypeError(f"{type(self).__name__} cannot change")

    __setitem__ = __delitem__ = __ior__ = _frozen  # type: ignore[assignment]
    clear = pop = popitem = setdefault = update = _frozen  # type: ignore[assignment]

    def __hash__(self) -> int:  # type: ignore[override]
        return hash(tuple(sorted(self.items())))

    def __reduce__(self) -> tuple:
        return (FrozenMap, (dict(self),))

    def __repr__(self) -> str:
        return f"FrozenMap({dict.__repr__(self)})"


_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def _toml_key(key: str) -> str:
    return key if _BARE_KEY.fullmatch(key) else json.dumps(key)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value) if isinstance(value, float) else str(value)
    if isinstance(value, str):
        return json.dumps(value)  # a TOML basic string: JSON's escapes are TOML's
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"no TOML form for {value!r}")


def dump_toml(data: dict[str, Any]) -> str:
    """TOML text of ``data`` (nested tables of numbers, booleans, strings and lists of them),
    keys sorted, so that equal data give equal text; ``tomllib.loads`` gives ``data`` back
    (floats written with ``repr``, exactly; empty tables are left out).
    """
    lines: list[str] = []

    def table(d: dict[str, Any], name: str) -> None:
        scalars = [(k, v) for k, v in sorted(d.items()) if not isinstance(v, dict)]
        if name and scalars:
            lines.append(f"[{name}]")
        lines.extend(f"{_toml_key(k)} = {_toml_value(v)}" for k, v in scalars)
        for k, v in sorted(d.items()):
            if isinstance(v, dict):
                table(v, f"{name}.{_toml_key(k)}" if name else _toml_key(k))

    table(data, "")
    return "\n".join(lines) + "\n"
