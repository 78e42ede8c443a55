"""The schema of case ``sheet``: a heated sheet with the effects the scene names (the
seed's laser-drilling model among them; ``docs/scenes.md``)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

from psph import require
from psph.config import solid as solid_keys
from psph.config.common import Numerics, Output, Parallel, Watchdog
from psph.config.effects import Effects
from psph.config.material import Material
from psph.config.registry import register
from psph.numerics.lattice import Lattice
from psph.parallel.decomposition import VOLUMES
from psph.numerics.schemes import SCHEMES

WALLS = ("mirror", "one_sided")
TRUNCATED_ROWS = ("surface_scheme", "scheme")
SURFACE_FLUXES = ("images", "particle")
CUT_FLUXES = ("particle", "spread")


@dataclass(frozen=True)
class Domain:
    """``[domain]``: the workpiece and its lattice spacing, in m (seed section 4.2).

    The seed's sheet is the box ``[0, lx] x [0, ly] x [0, lz]``. A part from a mesh file
    (``mesh``, with its ``units``) or made of primitives (``parts``: boxes, cylinders and
    spheres, folded in order with union and difference) replaces it; ``rotate``
    (degrees about x, y, z) and ``translate`` (m) place that part
    (:mod:`psph.geometry.solid`)."""

    paths: ClassVar[tuple] = ("mesh",)  # resolved against the scene file's folder

    dx: float
    lx: float = 100e-6
    ly: float = 200e-6
    lz: float = 150e-6
    mesh: str = ""  # a closed triangle surface: .stl, .obj, .msh, .vtu, .vtk, .ply, .off
    units: str = ""  # of the mesh file: "m", "mm" or "um"
    parts: tuple = ()  # [[domain.parts]]: shape, operation and the shape's keys
    rotate: tuple = ()  # degrees about x, then y, then z, about the part's centre
    translate: tuple = ()  # m, after the rotation

    def __post_init__(self):
        require.positive("domain", self, "dx", "lx", "ly", "lz")
        solid_keys.check(self)
        try:
            self.lattice()
        except ValueError as exc:
            text = str(exc)
            raise ValueError(text if text.startswith("domain.") else f"domain.{text}") from None

    @property
    def is_solid(self) -> bool:
        return bool(self.mesh or self.parts)

    def solid(self):
        """The placed part (:class:`psph.geometry.solid.Solid`), or None for the box."""
        return solid_keys.solid(self) if self.is_solid else None

    def lattice(self) -> Lattice:
        if self.is_solid:
            return self.solid().lattice(self.dx)
        return Lattice((0.0, 0.0, 0.0), (self.lx, self.ly, self.lz), self.dx)


@dataclass(frozen=True)
class SheetNumerics(Numerics):
    """``[numerics]`` of a sheet: the shared keys, and the surface treatment."""

    surface_scheme: str = "PSE"  # wall and laser-surface rows (the seed's choice)
    volumes: str = "cell"  # "cell": face particles carry the part of their cell in the box
    # ("own": a part's boundary particles carry the part of their cell inside it)
    walls: str = "mirror"  # box faces reflect (mirror images); "one_sided": they do not
    truncated_rows: str = "surface_scheme"  # rows that lose a neighbour to removal: or "scheme"
    template: bool = True  # bulk rows share one template row's weights (a faster product)
    # the beam's flux on the mirrored top face: carried by the images of the rows under it
    # (second order, psph.numerics.face_images), or put into the face particle (the seed)
    surface_flux: str = "images"
    # the flux of an absorber off the intact top face (a cut face, a hole's wall): into the
    # particle, or spread over the rows under it in the shares of (L phi)_i, phi the depth
    # below its tangent plane (second order on a conducting cut; psph.numerics.surface_spread)
    cut_flux: str = "particle"

    def __post_init__(self):
        super().__post_init__()
        s = "numerics"
        object.__setattr__(self, "surface_scheme", str(self.surface_scheme).upper())
        require.choice(s, "surface_scheme", self.surface_scheme, SCHEMES)
        require.choice(s, "volumes", self.volumes, VOLUMES + ("own",))
        require.choice(s, "walls", self.walls, WALLS)
        require.choice(s, "truncated_rows", self.truncated_rows, TRUNCATED_ROWS)
        require.choice(s, "surface_flux", self.surface_flux, SURFACE_FLUXES)
        require.choice(s, "cut_flux", self.cut_flux, CUT_FLUXES)
        if self.walls == "mirror" and self.volumes != "cell":
            raise ValueError(
                f"numerics.walls = 'mirror' needs numerics.volumes = 'cell' (a face particle "
                f"carries half its cell, its image the other half), got {self.volumes!r}; "
                f"use walls = 'one_sided' with volumes = {self.volumes!r}"
            )


@dataclass(frozen=True)
class Time:
    """``[time]``: the run goes from 0 to ``end`` (s); the last step lands on it."""

    end: float = 150e-6

    def __post_init__(self):
        require.positive("time", self, "end")


@dataclass(frozen=True)
class SheetParallel(Parallel):
    """``[parallel]`` of a sheet: beam columns must stay on one rank, so x or y."""

    AXES: ClassVar[tuple] = (0, 1)

    slab_axis: int = 1


@register
@dataclass(frozen=True)
class Sheet:
    """A whole ``sheet`` scene."""

    case: ClassVar[str] = "sheet"
    shortcuts: ClassVar[dict] = {"dx": "domain.dx", "out": "output.dir"}

    domain: Domain
    material: Material = field(default_factory=Material)
    numerics: SheetNumerics = field(default_factory=SheetNumerics)
    time: Time = field(default_factory=Time)
    effects: Effects = field(default_factory=Effects)
    output: Output = field(default_factory=Output)
    parallel: SheetParallel = field(default_factory=SheetParallel)
    watchdog: Watchdog = field(default_factory=Watchdog)

    def __post_init__(self):
        if self.domain.is_solid:
            solid_keys.check_numerics(self.domain, self.numerics)
        elif self.numerics.volumes == "own":
            raise ValueError("numerics.volumes = 'own' is for a part (domain.parts): the box "
                             "has 'cell' volumes (or 'full')")
        for name, params in self.effects.named().items():
            check = getattr(params, "check_scene", None)
            if check is not None:
                check(self)
