"""What an effect may be, what it may touch, and the registry of effects.

An effect is the physics a scene switches on with a table ``[effects.NAME]``; conduction
is always on. Only the effects a scene names are constructed, compiled, allocated and
stepped: an absent effect is a missing object, never a flag tested in a hot loop.

An effect is one class, registered with :func:`register`, of one of three kinds:

- a :class:`Source` adds to the rate of the state variable on some particles
  (:meth:`Source.add_rate`) and returns the power it put in (``ledger = "absorbed"``)
  or took out (``ledger = "lost"``), which the energy ledger integrates with the
  integrator's own stage weights; :meth:`Source.refresh` rebuilds its particle lists
  after labels changed;
- an :class:`Update` acts between steps (removal), in two calls:
  :meth:`Update.local_figures` returns a few numbers of this rank, which the step sums
  over ranks in its one collective, and :meth:`Update.after_step` acts given those sums
  and returns how many particles it changed;
- a :class:`StateChange` makes the integrated state something other than the
  temperature (enthalpy): it gives ``T`` of the state, which conduction and the sources
  then see.

Each class declares what it ``reads``, what it ``writes`` and which fields it needs
current in the ghosts (``halo``); the step exchanges the union of the written fields
that some effect needs in the halo after the updates that changed anything. An effect
gets a narrow :class:`Context`, never the whole simulation, and owns its state:
:meth:`Effect.state` and :meth:`Effect.restore` carry it through checkpoints, and
:meth:`Effect.output_fields` adds per-particle fields to the run's output.

A new effect is one file: subclass a kind, give it ``name`` and a frozen dataclass
``Params`` (the keys of its table, checked in ``__post_init__``; the built-in ones are
in :mod:`psph.config.effects`, where configuration finds them without the models),
decorate it with :func:`register`, and a scene can name it.

Effects apply in an explicit order that each schema declares
(:mod:`psph.config.effects.schemas`): the state change, the sources, the losses, then
the updates; a plug-in gives ``order`` (the default puts it after the built-in ones).
"""

from __future__ import annotations

import dataclasses
from collections import Counter
from dataclasses import dataclass
from typing import Any, Callable, ClassVar

import numpy as np

from psph.config.effects.schemas import DEFAULT_ORDER, schema, schemas
from psph.config.effects.schemas import unregister as unregister_schema

FIELDS = ("temperature", "label", "rate", "operator", "position")
"""The names an effect may give in ``reads``, ``writes`` and ``halo``."""

KINDS = ("source", "update", "state")

_REGISTRY: dict[str, type] = {}

BUILT: Counter = Counter()
"""How many times each effect has been constructed in this process (so tests can check
that a scene without an effect never builds it)."""


@dataclass
class Context:
    """What an effect may see and use: the particles and their labels, the material, the
    operator, the energy ledger, the halo and the reductions.

    ``changed`` (bool over owned particles) collects the rows whose support saw a label
    change in this step: updates set it, sources refresh from it. ``rebuild_rows(rows,
    cut)`` re-assembles operator rows after labels changed, with the set-up's rule for
    which rows get the surface scheme (``cut``: rows whose support lost a particle), and
    keeps the stable step's record up to date.
    """

    comm: Any
    particles: Any
    halo: Any
    operator: Any
    ledger: Any
    material: Any
    lattice: Any
    workpiece: Any  # psph.geometry.workpiece: the box or a part (areas, normals, beam axis)
    ijk: np.ndarray
    label: np.ndarray
    heat_capacity: np.ndarray  # rho c_p V of each owned particle, J/K
    kernel: str
    dt: float
    changed: np.ndarray
    rebuild_rows: Callable
    state_change: Any = None  # the scene's StateChange effect (built first), or None
    face_spread: Any = None  # psph.numerics.face_images.FaceSpread of the top face, or None
    cut_spread: bool = False  # spread the other absorbers' flux (psph.numerics.surface_spread)
    previous: Any = None  # the state of the owned particles at the start of the step
    conducted: Any = None  # the field conduction acts on, in the current rate evaluation

    @property
    def n_owned(self) -> int:
        return self.particles.n_owned


class Effect:
    """The base of every effect (use a kind: :class:`Source`, :class:`Update`,
    :class:`StateChange`)."""

    name: ClassVar[str]
    kind: ClassVar[str]
    Params: ClassVar[type]
    reads: ClassVar[tuple] = ()
    writes: ClassVar[tuple] = ()
    halo: ClassVar[tuple] = ()
    order: ClassVar[float] = DEFAULT_ORDER  # when it applies, for an effect whose schema is new

    def __init__(self, params, context: Context):
        self.params = params
        self.context = context

    def state(self) -> dict:
        """This effect's state for a checkpoint: numpy arrays over the owned particles
        (written per rank), and plain values that are the same on every rank."""
        return {}

    def restore(self, state: dict) -> None:
        """Take back what :meth:`state` returned (on a freshly built effect)."""

    def output_fields(self) -> dict:
        """Per-particle fields over the owned particles to add to the run's output."""
        return {}

    def companions(self) -> list:
        """Sources that come with this effect (built by it, not named by a scene): the
        step adds them to its sources."""
        return []

    def initialise(self, field) -> float:
        """Act on the initial state ``field`` (owned particles) before the first step;
        return the energy it put in (J, summed over ranks into the ledger's absorbed)."""
        return 0.0

    @classmethod
    def stiffness(cls, params, config) -> float:
        """The most this effect's rate can fall per kelvin of a particle's rise (1/s; a
        loss's ``d(q A)/dT / (rho c V)`` at the hottest a run gets): the stable step
        counts it. 0 for most effects."""
        return 0.0

    @classmethod
    def diffusivity_ratio(cls, params, config) -> float:
        """How much larger than the material's reference diffusivity this effect can make
        the effective one (the stable step divides by it); 1 for most effects."""
        return 1.0


class Source(Effect):
    kind = "source"
    ledger: ClassVar[str] = "absorbed"  # or "lost"
    writes = ("rate",)

    def add_rate(self, temperature, t, out) -> float:
        """Add this source's ``dT/dt`` at time ``t`` into ``out`` (owned particles);
        return the power it puts in (``ledger = "absorbed"``) or takes out (``"lost"``)."""
        raise NotImplementedError

    def refresh(self, changed=None) -> None:
        """Rebuild particle lists after labels changed (``changed``: rows whose support
        changed; None: all)."""

    def max_heating_rate(self, t) -> float:
        """The largest ``dT/dt`` this source gives any particle in the step that starts at
        ``t`` (0 for a source that only cools); bounds a step's rise from the sources."""
        return 0.0


class Update(Effect):
    kind = "update"

    def local_figures(self, field) -> list:
        """Numbers of this rank to be summed over ranks in the step's one collective."""
        return []

    def after_step(self, field, t, totals) -> int:
        """Act at the end of a step (time ``t``), given the sums of
        :meth:`local_figures`; return the global number of particles changed."""
        return 0


class StateChange(Effect):
    kind = "state"

    def temperature(self, state, out) -> np.ndarray:
        """``T`` of the state variable ``state`` (owned and ghost) into ``out``."""
        raise NotImplementedError

    def initial_state(self, temperature) -> np.ndarray:
        """The state variable of the initial temperature field."""
        raise NotImplementedError

    def temperature_and_conducted(self, state, out) -> tuple:
        """``(T, the field the Laplacian acts on)`` of ``state`` (owned and ghost), ``T``
        into ``out``: the conducted field is ``T`` itself, or a transform of it (the
        Kirchhoff temperature of a ``k(T)``)."""
        temperature = self.temperature(state, out)
        return temperature, temperature

    def state_at(self, temperature, after_step=False) -> float:
        """The state at ``temperature`` (the start of a latent-heat plateau there, or its
        end with ``after_step``): removal thresholds in the state variable."""
        raise NotImplementedError


def register(cls: type) -> type:
    """Class decorator: make ``cls`` the model of ``[effects.<name>]``.

    Its ``Params`` is the table's schema: a built-in one is registered already
    (:mod:`psph.config.effects`); a plug-in's is registered here, at the class's
    ``order``. Effects apply in the schemas' order, whatever the order of imports.
    """
    name = getattr(cls, "name", None)
    if not (isinstance(name, str) and name.isidentifier()):
        raise TypeError(f"effect {cls.__name__} needs a name that is an identifier, got {name!r}")
    if getattr(cls, "kind", None) not in KINDS or not issubclass(cls, Effect):
        raise TypeError(f"effect {name!r} must subclass Source, Update or StateChange")
    for what in ("reads", "writes", "halo"):
        unknown = set(getattr(cls, what)) - set(FIELDS)
        if unknown:
            raise TypeError(f"effect {name!r}: {what} names unknown fields {sorted(unknown)}; "
                            f"fields: {', '.join(FIELDS)}")
    if name in _REGISTRY and _REGISTRY[name].__qualname__ != cls.__qualname__:
        raise ValueError(f"an effect named {name!r} is already registered "
                         f"({_REGISTRY[name].__module__}.{_REGISTRY[name].__qualname__})")
    known = schemas().get(name)
    if known is None:
        schema(name, cls.order)(getattr(cls, "Params", None))
    elif getattr(cls, "Params", None) is not known:
        raise TypeError(f"effect {name!r}: Params must be its schema "
                        f"{known.__module__}.{known.__qualname__}")
    _REGISTRY[name] = cls
    return cls


def unregister(name: str) -> None:
    """Remove the effect ``name`` and its schema (for plug-ins loaded for a while, such as
    a test's own effects)."""
    _REGISTRY.pop(name, None)
    unregister_schema(name)


def registry() -> dict:
    """Effect name -> class, in the order effects apply (the schemas' order)."""
    return {name: _REGISTRY[name] for name in schemas() if name in _REGISTRY}


def build(named: dict, context: Context) -> list:
    """Construct the effects ``named`` (``name -> params``), in the order they apply; the state
    change first, so that the others find it in ``context.state_change``."""
    chosen = [(name, cls) for name, cls in registry().items() if named.get(name) is not None]
    states = [name for name, cls in chosen if cls.kind == "state"]
    if len(states) > 1:
        raise ValueError("a scene may name at most one effect that changes the state "
                         f"variable, got {states}")
    built = {}
    for name, cls in sorted(chosen, key=lambda item: item[1].kind != "state"):
        BUILT[name] += 1
        built[name] = cls(named[name], context)
        if cls.kind == "state":
            context.state_change = built[name]
    return [built[name] for name, _ in chosen]
