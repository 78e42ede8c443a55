"""The keys of ``[domain]`` that describe a part instead of the box: their checks, and
the part they build (cached per process, so validation and set-up read a mesh once)."""

from __future__ import annotations

import dataclasses
import functools
import os

from psph.geometry.mesh import UNITS



def _vector(name, value):
    from psph.geometry.primitives import vector

    return () if value == () else vector("domain", name, value, "")


def check(domain) -> None:
    """Refuse contradictory keys; turn ``parts`` into :class:`Part` objects."""
    from psph.geometry.primitives import Part

    if domain.mesh and domain.parts:
        raise ValueError("domain.mesh and domain.parts both describe the part; give one")
    if domain.units and not domain.mesh:
        raise ValueError(f"domain.units = {domain.units!r} applies to domain.mesh, which is "
                         f"not given (domain.parts are in m)")
    if domain.mesh and not domain.units:
        raise ValueError(f"domain.mesh = {domain.mesh!r} needs domain.units: 'm', 'mm' or 'um' "
                         f"(a mesh file carries no units)")
    if domain.units and domain.units not in UNITS:
        raise ValueError(f"domain.units = {domain.units!r} is not known; choose one of "
                         f"{', '.join(repr(u) for u in UNITS)}")
    object.__setattr__(domain, "rotate", _vector("rotate", domain.rotate))
    object.__setattr__(domain, "translate", _vector("translate", domain.translate))
    if not (domain.mesh or domain.parts):
        if domain.rotate or domain.translate:
            raise ValueError("domain.rotate and domain.translate place a part (domain.mesh "
                             "or domain.parts); the box has none")
        return
    defaults = {f.name: f.default for f in dataclasses.fields(domain)}
    changed = [k for k in ("lx", "ly", "lz") if getattr(domain, k) != defaults[k]]
    if changed:
        raise ValueError(f"domain.{changed[0]} sizes the box; a part (domain.mesh or "
                         f"domain.parts) takes its size from its shape: drop it")
    if domain.parts:
        parts = tuple(p if isinstance(p, Part) else Part.from_table(i, p)
                      for i, p in enumerate(domain.parts))
        if parts[0].operation != "union":
            raise ValueError("domain.parts[0].operation must be 'union': a difference needs "
                             "a part to cut from")
        object.__setattr__(domain, "parts", parts)


@functools.lru_cache(maxsize=8)
def _build(mesh, units, parts, rotate, translate, stamp):
    from psph.geometry.solid import Solid

    if mesh:
        return Solid.from_mesh(mesh, units, rotate, translate)
    return Solid.from_parts(parts, rotate, translate)


def solid(domain):
    """The domain's part, read once per process (again if the mesh file changed)."""
    stamp = None
    if domain.mesh:
        try:
            st = os.stat(domain.mesh)
            stamp = (st.st_mtime_ns, st.st_size)
        except OSError:
            pass  # the reader says what is wrong
    return _build(domain.mesh, domain.units, domain.parts, domain.rotate, domain.translate,
                  stamp)


def check_numerics(domain, numerics) -> None:
    """A part has no mirror planes and no box cells; it needs a row with a full support."""
    what = "domain.mesh" if domain.mesh else "domain.parts"
    if numerics.walls != "one_sided":
        raise ValueError(f"a part ({what}) has no mirror planes: set numerics.walls = "
                         f"'one_sided' (got {numerics.walls!r})")
    if numerics.volumes not in ("full", "own"):
        raise ValueError(f"a part ({what}) has no box cells: set numerics.volumes = 'full' "
                         f"or 'own' (got {numerics.volumes!r})")
    if numerics.cut_flux != "particle" and domain.mesh:
        raise ValueError(f"numerics.cut_flux = {numerics.cut_flux!r} measures the depth below "
                         f"a part's exact surface, which a mesh ({domain.mesh!r}) does not "
                         f"give: set numerics.cut_flux = 'particle', or build the part from "
                         f"primitives (domain.parts)")
    if numerics.volumes == "own" and domain.mesh:
        raise ValueError(f"numerics.volumes = 'own' (the part's volume in each boundary cell) "
                         f"needs a part made of primitives (domain.parts), not a mesh "
                         f"({domain.mesh!r}); use volumes = 'full'")
    from psph.geometry.surface import first_full_support
    from psph.numerics.kernels import SUPPORT_FACTOR
    from psph.numerics.lattice import lattice_offsets

    lattice = domain.lattice()
    nx, ny, nz = lattice.counts
    mask = domain.solid().mask(lattice)
    if first_full_support(mask, nx, ny, nz,
                          lattice_offsets(SUPPORT_FACTOR * numerics.h_over_dx)) < 0:
        raise ValueError(f"domain.dx = {domain.dx!r}: the part ({what}) has no particle whose "
                         f"whole kernel support (radius {SUPPORT_FACTOR * numerics.h_over_dx:g} "
                         f"dx) lies inside it; use a smaller domain.dx")
