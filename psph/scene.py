"""Scene files (TOML) -> validated, frozen case configurations.

A scene names its ``case`` and gives the case's parameters in sections. Every key is
checked: unknown keys are errors (with a suggestion for a misspelt one), values must
have the right type, and the case's own constructor checks ranges and legal choices.
Command-line overrides use the same ``section.key=value`` form.

Schema version 1 knows one case, ``gaussian_pulse``; see ``run/gaussian_pulse.toml``.
"""

from __future__ import annotations

import difflib
import tomllib
from dataclasses import fields
from pathlib import Path

from psph.cases.gaussian_pulse import GaussianPulse

SCHEMA_VERSION = 1

# case name -> (configuration class, {section: [keys]})
CASES = {
    "gaussian_pulse": (
        GaussianPulse,
        {
            "lattice": ["dx", "arrangement", "seed", "half_width"],
            "numerics": ["scheme", "kernel", "h_over_dx", "integrator", "chi", "cond_limit"],
            "time": ["t0", "tf"],
            "material": ["alpha"],
            "parallel": ["slab_axis"],
        },
    ),
}

SCENE_DIR = Path(__file__).resolve().parent.parent / "run"


class SceneError(ValueError):
    """A scene that cannot be run; the message names the key, the value and the choices."""


def builtin_scenes() -> dict[str, Path]:
    """Built-in scene names and their files (the TOML files under ``run/``)."""
    return {p.stem: p for p in sorted(SCENE_DIR.glob("*.toml"))}


def resolve(name_or_path: str) -> Path:
    path = Path(name_or_path)
    if path.is_file():
        return path
    scenes = builtin_scenes()
    if name_or_path in scenes:
        return scenes[name_or_path]
    hint = _suggest(name_or_path, scenes)
    raise SceneError(
        f"no scene file or built-in scene {name_or_path!r}{hint}; "
        f"built-in scenes: {', '.join(scenes) or 'none'}"
    )


def load(name_or_path: str, overrides=()):
    """Read a scene, apply ``section.key=value`` overrides, return ``(case, config)``."""
    path = resolve(name_or_path)
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"{path}: not valid TOML: {exc}") from None
    for item in overrides:
        _apply_override(data, item)
    return parse(data, source=str(path))


def parse(data: dict, source: str = "<scene>"):
    version = data.pop("schema_version", SCHEMA_VERSION)
    if version != SCHEMA_VERSION:
        raise SceneError(f"{source}: schema_version = {version!r} is not supported; use {SCHEMA_VERSION}")
    case = data.pop("case", None)
    if case not in CASES:
        raise SceneError(
            f"{source}: case = {case!r} is not a known case{_suggest(case, CASES)}; "
            f"choose one of {', '.join(CASES)}"
        )
    cls, sections = CASES[case]
    types = {f.name: f.type for f in fields(cls)}
    kwargs = {}
    for section, table in data.items():
        if section not in sections:
            raise SceneError(
                f"{source}: unknown section [{section}]{_suggest(section, sections)}; "
                f"sections of case {case!r}: {', '.join(sections)}"
            )
        if not isinstance(table, dict):
            raise SceneError(f"{source}: {section} must be a table ([{section}])")
        for key, value in table.items():
            if key not in sections[section]:
                raise SceneError(
                    f"{source}: unknown key {section}.{key}{_suggest(key, sections[section])}; "
                    f"keys of [{section}]: {', '.join(sections[section])}"
                )
            kwargs[key] = _typed(f"{section}.{key}", value, types[key])
    try:
        return case, cls(**kwargs)
    except ValueError as exc:
        raise SceneError(f"{source}: {exc}") from None


def _typed(name, value, annotation):
    kind = {"float": float, "int": int, "str": str}[str(annotation)]
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if not isinstance(value, kind) or isinstance(value, bool):
        raise SceneError(f"{name} = {value!r} must be of type {kind.__name__}")
    return value


def _apply_override(data: dict, item: str):
    if "=" not in item or "." not in item.split("=", 1)[0]:
        raise SceneError(f"override {item!r} must look like section.key=value")
    dotted, text = item.split("=", 1)
    section, key = dotted.strip().split(".", 1)
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        value = text  # a bare word: take it as a string
    data.setdefault(section, {})[key] = value


def _suggest(word, choices) -> str:
    match = difflib.get_close_matches(str(word), list(choices), n=1)
    return f" (did you mean {match[0]!r}?)" if match else ""
