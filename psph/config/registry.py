"""The registry of case schemas: case name -> the frozen dataclass of a whole scene.

A case's configuration class has a ``case`` name, a ``shortcuts`` mapping (command-line
flag -> dotted scene key) and one field per scene section, each a frozen dataclass
(the ``[effects.*]`` tables are :class:`psph.config.effects.Effects`). A field without
a default is a required section. :func:`register` adds a class; the scene reader
(:mod:`psph.config.scene`) knows every case through here, and the case implementations
(:mod:`psph.cases`) register against the same classes.
"""

from __future__ import annotations

import dataclasses

_CASES: dict[str, type] = {}

COMMON_SHORTCUTS = {
    "scheme": "numerics.scheme", "kernel": "numerics.kernel",
    "h_over_dx": "numerics.h_over_dx", "integrator": "numerics.integrator",
    "chi": "numerics.chi",
}
"""Flags every case takes (each case has a ``[numerics]`` section)."""


def register(cls: type) -> type:
    """Class decorator: make ``cls`` the schema of case ``cls.case``."""
    if not (dataclasses.is_dataclass(cls) and isinstance(getattr(cls, "case", None), str)):
        raise TypeError(f"{cls.__name__} must be a dataclass with a case name")
    _CASES[cls.case] = cls
    return cls


def cases() -> dict:
    """Case name -> configuration class."""
    return dict(_CASES)


def shortcuts(cls) -> dict:
    """Command-line flag -> scene key for the case configuration class ``cls``."""
    return {**COMMON_SHORTCUTS, **getattr(cls, "shortcuts", {})}
