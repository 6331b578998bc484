"""Renamed names that keep working for one release (pinocchio's ``deprecation.py`` habit).

A name renamed for "one word per concept" (``docs/design.md``, *Names*) stays importable or
readable under its old spelling until :data:`REMOVED_IN`, with a :class:`DeprecationWarning`
that names the new spelling. Three kinds of old name are covered:

- an attribute of a class (:class:`renamed_attribute`, a read-only descriptor);
- a keyword argument (:func:`renamed_keywords`, e.g. of ``PrimitiveSpec.with_changes``);
- a module-level name (:func:`module_getattr`, a module's PEP 562 ``__getattr__``).

Files written with the old names (HDF5 groups, TOML keys) are read by their readers, which say
so in their docstrings; nothing here rewrites a file.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping
from importlib import import_module
from typing import Any

#: the release that drops the old names
REMOVED_IN = "0.3"


def warn_renamed(old: str, new: str, stacklevel: int = 3) -> None:
    """One :class:`DeprecationWarning`: ``old`` is now ``new``."""
    warnings.warn(
        f"{old} is deprecated and will be removed in wpsynth {REMOVED_IN}: use {new}",
        DeprecationWarning,
        stacklevel=stacklevel,
    )


class renamed_attribute:  # noqa: N801 (a descriptor, used like property)
    """A read-only attribute under its old name: ``old = renamed_attribute("new")`` reads
    ``self.new`` (or ``convert(self)`` when given, for an old name whose value differed, e.g.
    None where the new one is resolved) and warns.
    """

    def __init__(self, new: str, convert: Callable[[Any], Any] | None = None) -> None:
        self.new, self.convert = new, convert

    def __set_name__(self, owner: type, name: str) -> None:
        self.old, self.owner = name, owner.__name__

    def __get__(self, obj: Any, objtype: type | None = None) -> Any:
        if obj is None:
            return self
        warn_renamed(f"{self.owner}.{self.old}", f"{self.owner}.{self.new}")
        return self.convert(obj) if self.convert else getattr(obj, self.new)


def renamed_keywords(kwargs: dict[str, Any], renames: Mapping[str, str], where: str) -> dict:
    """``kwargs`` with old keywords replaced by new ones (a warning each); both spellings of
    one keyword is a :class:`TypeError`.
    """
    out = dict(kwargs)
    for old, new in renames.items():
        if old in out:
            if new in out:
                raise TypeError(f"{where}: {old!r} and {new!r} are the same argument")
            warn_renamed(f"{where}({old}=...)", f"{where}({new}=...)", stacklevel=4)
            out[new] = out.pop(old)
    return out


def module_getattr(module: str, renames: Mapping[str, str]) -> Callable[[str], Any]:
    """A PEP 562 ``__getattr__`` for ``module``: an old name of ``renames`` (old -> new, the
    new one ``"pkg.module:name"`` or a name of ``module``) warns and returns the new object.
    """

    def __getattr__(name: str) -> Any:
        new = renames.get(name)
        if new is None:
            raise AttributeError(f"module {module!r} has no attribute {name!r}")
        where, _, attr = new.rpartition(":")
        warn_renamed(f"{module}.{name}", f"{where or module}.{attr}")
        return getattr(import_module(where or module), attr)

    return __getattr__


def moved_module(
    module: str, new_module: str, renames: Mapping[str, str], same: tuple[str, ...] = ()
) -> Callable[[str], Any]:
    """The ``__getattr__`` of a module that moved to ``new_module``: its old names ``renames``
    (old -> new name there) and the names it kept (``same``) warn and return the new objects.
    """
    targets = {old: f"{new_module}:{new}" for old, new in renames.items()}
    targets.update({name: f"{new_module}:{name}" for name in same})
    return module_getattr(module, targets)
