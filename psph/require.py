"""Validation helpers for scene parameters: every message names the key, the bad
value and what would be legal."""

from __future__ import annotations

import math


def _number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def finite(section: str, obj, *names):
    for name in names:
        value = getattr(obj, name)
        if not _number(value):
            raise ValueError(f"{section}.{name} = {value!r} must be a finite number")


def positive(section: str, obj, *names):
    for name in names:
        value = getattr(obj, name)
        if not (_number(value) and value > 0):
            raise ValueError(f"{section}.{name} = {value!r} must be a positive number")


def non_negative(section: str, obj, *names):
    for name in names:
        value = getattr(obj, name)
        if not (_number(value) and value >= 0):
            raise ValueError(f"{section}.{name} = {value!r} must be zero or positive")


def temperature(section: str, obj, *names):
    for name in names:
        value = getattr(obj, name)
        if not (_number(value) and value > 0):
            raise ValueError(
                f"{section}.{name} = {value!r} K is not a temperature: it must be above 0 K"
            )


def fraction(section: str, obj, *names):
    for name in names:
        value = getattr(obj, name)
        if not (_number(value) and 0.0 <= value <= 1.0):
            raise ValueError(f"{section}.{name} = {value!r} must lie in [0, 1]")


def choice(section: str, name: str, value, choices):
    if value not in choices:
        import difflib

        match = difflib.get_close_matches(str(value), [str(c) for c in choices], n=1)
        hint = f" (did you mean {match[0]!r}?)" if match else ""
        raise ValueError(
            f"{section}.{name} = {value!r} is not known{hint}; choose one of "
            + ", ".join(repr(c) for c in choices)
        )
