"""The schemas of the ``[effects.*]`` tables: effect name -> the frozen dataclass of its
keys, and the explicit order in which the effects apply.

A schema is registered with :func:`schema` where it is defined (the built-in ones in
this package, one module an effect); the models that act on the particles live in
:mod:`psph.physics.effects` and register against the same names. Configuration reads
only the schemas, never the models.

The order is a number a schema declares, not the order in which modules happen to be
imported: the effects apply by increasing ``order`` (ties by name). The built-in
ones: the state change first (``enthalpy`` 0), then the sources (``laser`` 10), the
losses (``convection`` 20, ``radiation`` 30), then the updates between steps
(``fixed_temperature`` 40, ``removal`` 50). An effect without an order of its own
applies after them (:data:`DEFAULT_ORDER`).
"""

from __future__ import annotations

import dataclasses

DEFAULT_ORDER = 100

_SCHEMAS: dict[str, type] = {}


def schema(name: str, order: float = DEFAULT_ORDER):
    """Class decorator: make the frozen dataclass ``Params`` the keys of ``[effects.name]``,
    applied at ``order``. ``Params.check_scene(config)``, when it has one, checks the
    table against the rest of the scene (raising ``ValueError``)."""

    def register(params: type) -> type:
        if not (isinstance(name, str) and name.isidentifier()):
            raise TypeError(f"an effect needs a name that is an identifier, got {name!r}")
        if not (dataclasses.is_dataclass(params) and params.__dataclass_params__.frozen):
            raise TypeError(f"effect {name!r} needs Params, a frozen dataclass of its table")
        known = _SCHEMAS.get(name)
        if known is not None and known.__qualname__ != params.__qualname__:
            raise ValueError(f"the table [effects.{name}] is already defined "
                             f"({known.__module__}.{known.__qualname__})")
        params.effect_order = float(order)
        _SCHEMAS[name] = params
        return params

    return register


def unregister(name: str) -> None:
    """Forget the schema ``name`` (for plug-ins registered for a while, such as tests')."""
    _SCHEMAS.pop(name, None)


def schemas() -> dict:
    """Effect name -> its frozen parameter class, in the order the effects apply."""
    return dict(sorted(_SCHEMAS.items(), key=lambda item: (item[1].effect_order, item[0])))
