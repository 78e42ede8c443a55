"""Scene files (TOML) -> validated, frozen case configurations.

A scene gives ``schema_version``, names its ``case`` and gives the case's parameters
in sections. Every key is checked: unknown keys are errors (with a suggestion for a
misspelt one), values must have the right type, required values must be present, and
each section's constructor checks ranges and legal choices. Command-line overrides use
the same dotted form, ``section.key=value`` or ``effects.laser.power=50``.

Schema version 1 knows two cases:

- ``gaussian_pulse``: the 3D Gaussian heat pulse (``run/gaussian_pulse.toml``);
- ``sheet``: a heated sheet with the effects the scene names, the seed's laser
  drilling model among them (``run/laser_27k.toml``; the schema is documented in
  ``docs/scenes.md``).
"""

from __future__ import annotations

import difflib
import tomllib
from dataclasses import MISSING, dataclass, fields
from pathlib import Path

from psph.cases import sheet
from psph.cases.gaussian_pulse import GaussianPulse

SCHEMA_VERSION = 1

# flat cases: case name -> (configuration class, {section: [keys]})
FLAT_CASES = {
    "gaussian_pulse": (
        GaussianPulse,
        {
            "lattice": ["dx", "arrangement", "seed", "half_width"],
            "numerics": ["scheme", "kernel", "h_over_dx", "integrator", "chi", "cond_limit",
                         "boundary_rows", "stabilise", "stability_estimate",
                         "accept_unstable", "auto_chi", "rkc_stages"],
            "time": ["t0", "tf"],
            "material": ["alpha"],
            "parallel": ["slab_axis"],
        },
    ),
}
CASES = (*FLAT_CASES, "sheet")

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


@dataclass(frozen=True)
class Scene:
    """A parsed scene: its case, its frozen configuration and where it came from."""

    case: str
    config: object
    source: str = "<scene>"

    @property
    def name(self) -> str:
        return Path(self.source).stem


def _read(path) -> dict:
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise SceneError(f"{path}: not valid TOML: {exc}") from None


def case_of(name_or_path: str):
    """The ``case`` a scene file names (None if it names none), without validating it."""
    return _read(resolve(name_or_path)).get("case")


def load(name_or_path: str, overrides=()) -> Scene:
    """Read a scene, apply ``section.key=value`` overrides, return the :class:`Scene`."""
    path = resolve(name_or_path)
    data = _read(path)
    for item in overrides:
        _apply_override(data, item)
    return parse(data, source=str(path))


def parse(data: dict, source: str = "<scene>") -> Scene:
    data = dict(data)
    if "schema_version" not in data:
        raise SceneError(f"{source}: missing required key schema_version (use {SCHEMA_VERSION})")
    version = data.pop("schema_version")
    if version != SCHEMA_VERSION:
        raise SceneError(f"{source}: schema_version = {version!r} is not supported; use {SCHEMA_VERSION}")
    if "case" not in data:
        raise SceneError(f"{source}: missing required key case; choose one of {', '.join(CASES)}")
    case = data.pop("case")
    if case not in CASES:
        raise SceneError(
            f"{source}: case = {case!r} is not a known case{_suggest(case, CASES)}; "
            f"choose one of {', '.join(CASES)}"
        )
    try:
        if case in FLAT_CASES:
            config = _parse_flat(case, data, source)
        else:
            config = _parse_sheet(data, source)
    except ValueError as exc:
        if isinstance(exc, SceneError):
            raise
        raise SceneError(f"{source}: {exc}") from None
    return Scene(case, config, source)


def sheet_from_dict(sections: dict, source: str = "<checkpoint>") -> Scene:
    """A sheet scene from its plain-data form (``dataclasses.asdict`` of the config, as
    checkpoints store it), validated like a scene file."""
    data = {k: dict(v) for k, v in sections.items() if k != "effects"}
    data["effects"] = {k: v for k, v in sections.get("effects", {}).items() if v is not None}
    return parse({"schema_version": SCHEMA_VERSION, "case": "sheet", **data}, source=source)


def _parse_flat(case, data, source):
    cls, sections = FLAT_CASES[case]
    types = {f.name: f.type for f in fields(cls)}
    kwargs = {}
    for section, table in data.items():
        if section not in sections:
            raise SceneError(
                f"{source}: unknown section [{section}]{_suggest(section, sections)}; "
                f"sections of case {case!r}: {', '.join(sections)}"
            )
        _require_table(source, section, table)
        for key, value in table.items():
            if key not in sections[section]:
                raise SceneError(
                    f"{source}: unknown key {section}.{key}{_suggest(key, sections[section])}; "
                    f"keys of [{section}]: {', '.join(sections[section])}"
                )
            kwargs[key] = _typed(f"{section}.{key}", value, types[key])
    return cls(**kwargs)


def _parse_sheet(data, source):
    from psph import effects

    effect_classes = effects.parameter_classes()
    legal = [*sheet.SECTIONS, "effects"]
    parts = {}
    for section, table in data.items():
        if section not in legal:
            raise SceneError(
                f"{source}: unknown section [{section}]{_suggest(section, legal)}; "
                f"sections of case 'sheet': {', '.join(legal)}"
            )
        _require_table(source, section, table)
        if section == "effects":
            chosen = {}
            for name, params in table.items():
                if name not in effect_classes:
                    raise SceneError(
                        f"{source}: unknown effect [effects.{name}]{_suggest(name, effect_classes)}; "
                        f"effects: {', '.join(effect_classes)}"
                    )
                _require_table(source, f"effects.{name}", params)
                chosen[name] = _section(source, f"effects.{name}", effect_classes[name], params)
            parts["effects"] = sheet.Effects(**chosen)
        else:
            parts[section] = _section(source, section, sheet.SECTIONS[section], table)
    if "domain" not in parts:
        raise SceneError(f"{source}: missing required section [domain] (it needs at least dx)")
    return sheet.Sheet(**parts)


def _section(source, section, cls, table):
    """Build the frozen dataclass ``cls`` of ``[section]`` from its TOML table."""
    known = {f.name: f for f in fields(cls)}
    for key in table:
        if key not in known:
            raise SceneError(
                f"{source}: unknown key {section}.{key}{_suggest(key, known)}; "
                f"keys of [{section}]: {', '.join(known)}"
            )
    for name, f in known.items():
        if f.default is MISSING and f.default_factory is MISSING and name not in table:
            raise SceneError(f"{source}: missing required key {section}.{name} (a {f.type})")
    kwargs = {key: _typed(f"{section}.{key}", value, known[key].type)
              for key, value in table.items()}
    return cls(**kwargs)


def _require_table(source, section, table):
    if not isinstance(table, dict):
        raise SceneError(f"{source}: {section} must be a table ([{section}]), got {table!r}")


def _typed(name, value, annotation):
    kind = {"float": float, "int": int, "str": str, "bool": bool}[str(annotation)]
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if not isinstance(value, kind) or (kind is not bool and isinstance(value, bool)):
        raise SceneError(
            f"{name} = {value!r} must be of type {kind.__name__}, not {type(value).__name__}"
        )
    return value


def _apply_override(data: dict, item: str):
    if "=" not in item or "." not in item.split("=", 1)[0]:
        raise SceneError(f"override {item!r} must look like section.key=value")
    dotted, text = item.split("=", 1)
    *path, key = dotted.strip().split(".")
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        value = text  # a bare word: take it as a string
    table = data
    for part in path:
        table = table.setdefault(part, {})
        if not isinstance(table, dict):
            raise SceneError(f"override {item!r}: {part} is not a table")
    table[key] = value


def _suggest(word, choices) -> str:
    match = difflib.get_close_matches(str(word), list(choices), n=1)
    return f" (did you mean {match[0]!r}?)" if match else ""
