"""``[effects.*]``: the effects a scene switches on, one table each.

The legal tables are the registered schemas (:func:`psph.config.effects.schemas.schemas`:
one module here an effect, each a frozen dataclass of its keys): a new effect adds its
table by registering its schema, and nothing else here changes. Configuration knows the
schemas only; the models that act on the particles are :mod:`psph.physics.effects`. An
absent effect is absent from this mapping, so it is never built.
"""

from __future__ import annotations

import difflib

from psph.config.effects import enthalpy, fixed_temperature, laser, losses, removal  # noqa: F401
from psph.config.effects.schemas import schemas


class Effects:
    """A frozen mapping ``effect name -> its frozen parameters``, in the order the effects
    apply.

    ``Effects(laser=LaserParams(), removal=RemovalParams())``; ``effects.laser`` is the
    laser's parameters, or None when the scene does not name it.
    """

    __slots__ = ("_named",)

    def __init__(self, **named):
        known = schemas()
        for name, params in named.items():
            if name not in known:
                match = difflib.get_close_matches(name, list(known), n=1)
                hint = f" (did you mean {match[0]!r}?)" if match else ""
                raise ValueError(f"unknown effect [effects.{name}]{hint}; effects: "
                                 f"{', '.join(known)}")
            if params is not None and not isinstance(params, known[name]):
                raise TypeError(f"effects.{name} must be a {known[name].__name__}, "
                                f"got {type(params).__name__}")
        ordered = {name: named[name] for name in known if named.get(name) is not None}
        object.__setattr__(self, "_named", ordered)

    def __setattr__(self, name, value):
        raise AttributeError("Effects is frozen; use replace()")

    def __getattr__(self, name):
        if name.startswith("_"):
            raise AttributeError(name)
        if name in schemas():
            return self._named.get(name)
        raise AttributeError(f"no effect {name!r}; effects: {', '.join(schemas())}")

    def named(self) -> dict:
        """``name -> params`` of the effects switched on, in the order they are applied."""
        return dict(self._named)

    def replace(self, **changes) -> "Effects":
        """A copy with effects switched on (params) or off (None)."""
        return Effects(**{**self._named, **changes})

    def __iter__(self):
        return iter(self._named)

    def __len__(self):
        return len(self._named)

    def __eq__(self, other):
        return isinstance(other, Effects) and self._named == other._named

    def __hash__(self):
        return hash(tuple(self._named.items()))

    def __reduce__(self):  # pickling and deep copies rebuild it through the constructor
        return (_effects, (self._named,))

    def __copy__(self):
        return self

    def __deepcopy__(self, memo):
        return self  # frozen, and its parameters are frozen too

    def __repr__(self):
        return f"Effects({', '.join(f'{k}={v!r}' for k, v in self._named.items())})"


def _effects(named: dict) -> Effects:
    return Effects(**named)
