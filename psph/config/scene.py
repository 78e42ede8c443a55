"""Scene files (TOML) -> validated, frozen case configurations.

A scene gives ``schema_version``, names its ``case`` and gives the case's parameters
in sections. Every key is checked: unknown keys are errors (with a suggestion for a
misspelt one), values must have the right type and be finite, required values must be
present, and each section's constructor checks ranges and legal choices. Command-line
overrides use the same dotted form, ``section.key=value`` or ``effects.laser.power=50``.

The cases, their sections and the ``[effects.*]`` tables all come from registries
(:mod:`psph.config`, :mod:`psph.physics.effects.base`); this module knows none of them by name.
The built-in scenes are package data (``psph/scenes/*.toml``); ``docs/scenes.md``
documents the schema.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import tomllib
import typing
from dataclasses import MISSING, dataclass, fields
from pathlib import Path

from psph import config as _config
from psph.config.effects import Effects
from psph.config.effects.schemas import schemas
from psph.errors import SceneError

SCHEMA_VERSION = 1

SCENE_DIR = Path(__file__).resolve().parent.parent / "scenes"


def builtin_scenes() -> dict[str, Path]:
    """Built-in scene names and their files (the TOML files shipped in ``psph/scenes``)."""
    return {p.stem: p for p in sorted(SCENE_DIR.glob("*.toml"))}


def resolve(name_or_path: str) -> Path:
    """The file of a scene given as a path or a built-in name."""
    path = Path(name_or_path)
    if path.is_dir():
        raise SceneError(f"{name_or_path!r} is a directory, not a scene file; give a TOML "
                         f"file or a built-in scene: {', '.join(builtin_scenes())}")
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


@dataclass(frozen=True)
class Scene:
    """A parsed scene: its case, its frozen configuration and where it came from."""

    case: str
    config: object
    source: str = "<scene>"

    @property
    def name(self) -> str:
        return Path(self.source).stem


def read(path) -> dict:
    """The TOML table of a scene file."""
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise SceneError(f"{path}: not valid TOML: {exc}") from None
    except OSError as exc:
        raise SceneError(f"{path}: cannot be read: {exc.strerror}") from None
    if not data:
        raise SceneError(f"{path}: the scene is empty; a scene needs schema_version = "
                         f"{SCHEMA_VERSION}, a case ({', '.join(_config.cases())}) and its "
                         f"sections")
    return data


def case_of(name_or_path: str):
    """The configuration class of the case a scene file names (None if it names no
    known case), without validating the rest."""
    case = read(resolve(name_or_path)).get("case")
    return _config.cases().get(case) if isinstance(case, str) else None


def load(name_or_path: str, overrides=()) -> Scene:
    """Read a scene, apply ``section.key=value`` overrides, return the :class:`Scene`."""
    path = resolve(name_or_path)
    data = read(path)
    _resolve_paths(data, path.parent)  # the file's own paths: against its folder
    for item in overrides:
        apply_override(data, item)
    _resolve_paths(data, Path.cwd())  # an override's: against the working directory
    return parse(data, source=str(path))


def _resolve_paths(data: dict, folder) -> None:
    """Make the file keys a section names in its ``paths`` (a part's mesh file) absolute,
    against ``folder``; ``~`` is expanded."""
    cls = _config.cases().get(data.get("case")) if isinstance(data.get("case"), str) else None
    if cls is None:
        return
    hints = typing.get_type_hints(cls)
    for f in fields(cls):
        table = data.get(f.name)
        for key in getattr(hints.get(f.name), "paths", ()):
            value = table.get(key) if isinstance(table, dict) else None
            if isinstance(value, str) and value and not Path(value).is_absolute():
                table[key] = str((Path(folder) / Path(value).expanduser()).resolve())


def parse(data: dict, source: str = "<scene>") -> Scene:
    """Validate a scene's TOML table (schema version, case, sections)."""
    data = dict(data)
    cases = _config.cases()
    if "schema_version" not in data:
        raise SceneError(f"{source}: missing required key schema_version (use {SCHEMA_VERSION})")
    version = data.pop("schema_version")
    if version != SCHEMA_VERSION or isinstance(version, bool):
        raise SceneError(f"{source}: schema_version = {version!r} is not supported; use "
                         f"{SCHEMA_VERSION}")
    if "case" not in data:
        raise SceneError(f"{source}: missing required key case; choose one of "
                         f"{', '.join(cases)}")
    case = data.pop("case")
    if not isinstance(case, str) or case not in cases:
        raise SceneError(
            f"{source}: case = {case!r} is not a known case{_suggest(case, cases)}; "
            f"choose one of {', '.join(cases)}"
        )
    try:
        config = _build(cases[case], data, source)
    except SceneError:
        raise
    except (ValueError, TypeError, OverflowError) as exc:
        raise SceneError(f"{source}: {exc}") from None
    return Scene(case, config, source)


def to_data(config) -> dict:
    """A configuration as the plain data of a scene file (``schema_version``, ``case``,
    sections -> tables), for ``scene.json`` and checkpoints; :func:`from_data` reads it
    back."""
    out = {"schema_version": SCHEMA_VERSION, "case": type(config).case}
    for f in fields(config):
        value = getattr(config, f.name)
        if isinstance(value, Effects):
            out[f.name] = {k: dataclasses.asdict(v) for k, v in value.named().items()}
        else:
            out[f.name] = dataclasses.asdict(value)
    return out


def from_data(data: dict, source: str = "<data>") -> Scene:
    """A scene from :func:`to_data`'s form, validated like a scene file."""
    return parse(data, source=source)


def _build(cls, data, source):
    """The case configuration ``cls`` from its sections' tables."""
    types = typing.get_type_hints(cls)
    specs = {f.name: f for f in fields(cls)}
    parts = {}
    for section, table in data.items():
        if section not in specs:
            kind = "section" if isinstance(table, dict) else "key"
            name = f"[{section}]" if kind == "section" else section
            raise SceneError(
                f"{source}: unknown {kind} {name}{_suggest(section, specs)}; "
                f"sections of case {cls.case!r}: {', '.join(specs)}"
            )
        _require_table(source, section, table)
        if types[section] is Effects:
            parts[section] = _effects(source, table)
        else:
            parts[section] = _section(source, section, types[section], table)
    for name, f in specs.items():
        if name not in parts and f.default is MISSING and f.default_factory is MISSING:
            required = [g.name for g in fields(types[name])
                        if g.default is MISSING and g.default_factory is MISSING]
            raise SceneError(f"{source}: missing required section [{name}] (it needs at "
                             f"least {', '.join(required)})")
    return cls(**parts)


def _effects(source, table) -> Effects:
    known = schemas()
    chosen = {}
    for name, params in table.items():
        if name not in known:
            raise SceneError(
                f"{source}: unknown effect [effects.{name}]{_suggest(name, known)}; "
                f"effects: {', '.join(known)}"
            )
        _require_table(source, f"effects.{name}", params)
        chosen[name] = _section(source, f"effects.{name}", known[name], params)
    return Effects(**chosen)


def _section(source, section, cls, table):
    """Build the frozen dataclass ``cls`` of ``[section]`` from its TOML table."""
    known = {f.name: f for f in fields(cls)}
    types = typing.get_type_hints(cls)
    preset = getattr(cls, "preset", None)
    if preset is not None and table.get("name"):  # a built-in data file gives the defaults
        try:
            table = {**preset(_typed(source, f"{section}.name", table["name"], str)), **table}
        except ValueError as exc:
            raise SceneError(f"{source}: {exc}") from None
    for key in table:
        if key not in known:
            raise SceneError(
                f"{source}: unknown key {section}.{key}{_suggest(key, known)}; "
                f"keys of [{section}]: {', '.join(known)}"
            )
    for name, f in known.items():
        if f.default is MISSING and f.default_factory is MISSING and name not in table:
            raise SceneError(f"{source}: missing required key {section}.{name} (a "
                             f"{types[name].__name__})")
    kwargs = {key: _typed(source, f"{section}.{key}", value, types[key])
              for key, value in table.items()}
    try:
        return cls(**kwargs)
    except (ValueError, TypeError, OverflowError) as exc:
        raise SceneError(f"{source}: {exc}") from None


def _require_table(source, section, table):
    if not isinstance(table, dict):
        raise SceneError(f"{source}: {section} must be a table ([{section}]), got {table!r}")


def _typed(source, name, value, kind):
    if kind is tuple:  # a table of numbers: a list of [T, value] pairs, checked by its class
        if not isinstance(value, (list, tuple)):
            raise SceneError(f"{source}: {name} = {value!r} must be a list (docs/scenes.md "
                             f"gives its form)")
        return tuple(tuple(v) if isinstance(v, list) else v for v in value)
    if kind not in (float, int, str, bool):
        raise SceneError(f"{source}: {name}: unsupported type {kind!r} in the schema")
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if not isinstance(value, kind) or (kind is not bool and isinstance(value, bool)):
        raise SceneError(f"{source}: {name} = {value!r} must be of type {kind.__name__}, not "
                         f"{type(value).__name__}")
    if kind is float and not math.isfinite(value):
        raise SceneError(f"{source}: {name} = {value!r} must be a finite number")
    return value


def apply_override(data: dict, item: str):
    """Apply one ``section.key=value`` override to a scene's TOML table (in place)."""
    if not isinstance(item, str) or "=" not in item:
        raise SceneError(f"override {item!r} must look like section.key=value")
    dotted, text = item.split("=", 1)
    path = dotted.strip().split(".")
    if len(path) < 2 or not all(part.strip() for part in path):
        raise SceneError(f"override {item!r} must look like section.key=value (every part "
                         f"of {dotted.strip()!r} named)")
    *path, key = (part.strip() for part in path)
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        value = text.strip()  # a bare word: take it as a string
    table = data
    for depth, part in enumerate(path):
        table = table.setdefault(part, {})
        if not isinstance(table, dict):
            raise SceneError(f"override {item!r}: {'.'.join(path[: depth + 1])} is a value, "
                             f"not a table")
    table[key] = value


def _suggest(word, choices) -> str:
    match = difflib.get_close_matches(str(word), [str(c) for c in choices], n=1)
    return f" (did you mean {match[0]!r}?)" if match else ""
