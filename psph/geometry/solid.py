"""A placed part, its bounding lattice and its node mask.

A solid is a closed mesh read from a file (:mod:`psph.geometry.mesh`), or primitives
folded in order with ``union`` and ``difference`` (:mod:`psph.geometry.primitives`),
then rotated (degrees about x, then y, then z, about the centre of its bounding box)
and moved. Its lattice is the node-centred lattice of spacing ``dx`` over its bounding
box, widened to whole steps plus one node on every side, so that every particle on the
part's boundary has an empty node beside it. The particles are the lattice nodes inside
the part (:meth:`Solid.mask`); the gid stays a function of the lattice index, so
everything keyed by gid (the halo, restart on any rank count, the gathered fields)
works unchanged.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from psph.geometry import inside, mesh as meshes
from psph.geometry.surface import boundary_surface
from psph.numerics.lattice import Lattice

MIN_SIDE = 4
"""The smallest side of a part's bounding box, in lattice spacings."""


def rotation(degrees) -> np.ndarray:
    """The rotation about x, then y, then z by ``degrees``."""
    ax, ay, az = (math.radians(float(d)) for d in (tuple(degrees) + (0.0, 0.0, 0.0))[:3])
    rx = np.array([[1, 0, 0], [0, math.cos(ax), -math.sin(ax)], [0, math.sin(ax), math.cos(ax)]])
    ry = np.array([[math.cos(ay), 0, math.sin(ay)], [0, 1, 0], [-math.sin(ay), 0, math.cos(ay)]])
    rz = np.array([[math.cos(az), -math.sin(az), 0], [math.sin(az), math.cos(az), 0], [0, 0, 1]])
    return rz @ ry @ rx


@dataclass(frozen=True, eq=False)
class Solid:
    """A part in world coordinates (m)."""

    corners: np.ndarray  # (m, 3, 3): the triangles of the mesh, or of every primitive
    parts: tuple = ()  # the primitives, when the solid is made of them
    rotate: np.ndarray = field(default_factory=lambda: np.eye(3))
    centre: np.ndarray = field(default_factory=lambda: np.zeros(3))  # rotated about
    shift: np.ndarray = field(default_factory=lambda: np.zeros(3))  # then moved by
    flipped: bool = False
    source: str = ""

    @classmethod
    def from_mesh(cls, path, units, rotate=(), translate=()) -> "Solid":
        surface = meshes.read(path, units)
        return cls._placed(surface.corners(), (), rotate, translate, surface.flipped, str(path))

    @classmethod
    def from_parts(cls, parts, rotate=(), translate=()) -> "Solid":
        corners = np.concatenate([p.corners() for p in parts])
        return cls._placed(corners, tuple(parts), rotate, translate, False, "parts")

    @classmethod
    def _placed(cls, corners, parts, rotate, translate, flipped, source):
        r = rotation(rotate or (0.0,))
        lo, hi = corners.reshape(-1, 3).min(0), corners.reshape(-1, 3).max(0)
        if parts:
            bounds = np.array([b for p in parts if p.operation == "union" for b in p.bounds()])
            lo, hi = bounds.min(0), bounds.max(0)
        centre = 0.5 * (lo + hi)
        shift = np.zeros(3) if not translate else np.asarray(translate, dtype=np.float64)
        world = (corners - centre) @ r.T + centre + shift
        return cls(world, parts, r, centre, shift, flipped, source)

    def to_body(self, points) -> np.ndarray:
        return (np.asarray(points) - self.centre - self.shift) @ self.rotate + self.centre

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The world bounding box (of the unions' triangles, for primitives)."""
        if self.parts:
            unions = np.concatenate([p.corners() for p in self.parts if p.operation == "union"])
            world = (unions - self.centre) @ self.rotate.T + self.centre + self.shift
            points = world.reshape(-1, 3)
        else:
            points = self.corners.reshape(-1, 3)
        return points.min(0), points.max(0)

    def lattice(self, dx: float, key: str = "domain.dx") -> Lattice:
        lo, hi = self.bounds()
        side = hi - lo
        if side.min() < MIN_SIDE * dx:
            a = int(np.argmin(side))
            raise ValueError(
                f"{key} = {dx!r}: the part is {side[a]:.4g} m thick along {'xyz'[a]}, less than "
                f"{MIN_SIDE} lattice steps; use dx <= {side[a] / MIN_SIDE:.4g}")
        # snap bounds within 1e-4 dx of a node onto it (float32 files), then pad by one node
        lo, hi = _snap(lo / dx), _snap(hi / dx)
        first = np.floor(lo) - 1.0
        last = np.ceil(hi) + 1.0
        return Lattice(tuple(first * dx), tuple(first * dx + (last - first) * dx), dx)

    def inside(self, points, tolerance) -> np.ndarray:
        """The fold of the primitives at world ``points``, as a closed set: a point is
        inside if one of the eight diagonal steps of ``tolerance`` per axis from it
        lies in the fold's open interior (the interior of a union, and of ``A`` outside
        the closed ``B`` for a difference). So a node on a face, an edge or a corner of a
        box, or on the wall of a hole, is inside, and a node on a face that a difference
        cuts through (a through-hole's ends) is not."""
        body = self.to_body(points)
        shrink = 0.1 * tolerance
        result = np.zeros(body.shape[0], dtype=np.bool_)
        steps = [np.array(d, float) * tolerance for d in np.ndindex(2, 2, 2)] if tolerance else [
            np.zeros(3)]
        for step in steps:
            q = body + (2.0 * step - tolerance if tolerance else 0.0)
            hit = np.zeros(body.shape[0], dtype=np.bool_)
            for p in self.parts:
                if p.operation == "union":
                    hit |= p.inside(q, -shrink)
                else:
                    hit &= ~p.inside(q, shrink)
            result |= hit
        return result

    def lit_foot(self, points, towards) -> tuple[np.ndarray, np.ndarray]:
        """``(depth, normal)`` of world ``points`` below the nearest face of a part of
        primitives that faces ``towards`` (a unit vector: the beam's source; its outward
        normal ``n`` has ``n . towards > 0``), and that face's outward normal at the foot:
        a row under the lit top face next to an edge takes the top face, not the nearer
        side face or hole wall that the beam does not reach. Where no face is lit, the
        nearest face (its ``n . towards <= 0``)."""
        if not self.parts:
            raise ValueError("a mesh part has no exact faces (only parts of primitives)")
        body = self.to_body(points)
        depths, normals = [], []
        for p in self.parts:
            d, n = p.faces(body)
            sign = 1.0 if p.operation == "union" else -1.0
            depths.append(sign * d)
            normals.append(sign * n)
        depth = np.concatenate(depths)
        normal = np.concatenate(normals) @ self.rotate.T  # to the world's axes
        lit = np.einsum("fmi,i->fm", normal, np.asarray(towards, dtype=np.float64)) > 0.0
        near = np.where(depth >= 0.0, depth, np.inf)
        choice = np.argmin(np.where(lit, near, np.inf), axis=0)
        none = ~np.any(lit & np.isfinite(near), axis=0)
        choice[none] = np.argmin(near[:, none], axis=0)
        m = np.arange(depth.shape[1])
        return depth[choice, m], normal[choice, m]

    def mask(self, lattice) -> np.ndarray:
        """A bool per node of ``lattice`` (gid order): inside the part."""
        return _mask(self, lattice)

    def surface(self, lattice, mask):
        """``(gid, area, normal, lost)`` of the boundary nodes (:func:`boundary_surface`)."""
        if not self.parts:
            return boundary_surface(self.corners, lattice, mask)
        # a step across the surface, beyond the facets' sagitta from the exact shapes
        step = max(0.1 * lattice.dx, 2.0 * max(p.sagitta() for p in self.parts))
        owner = np.repeat(np.arange(len(self.parts)),
                          [p.corners().shape[0] for p in self.parts])
        union = np.array([p.operation == "union" for p in self.parts])

        def select(points, normals, triangles):
            """A sample is on the fold's surface where the fold changes across it; on a
            face two unions share in one plane, only the first union's counts."""
            inner = self.inside(points - step * normals, 0.0)
            outer = self.inside(points + step * normals, 0.0)
            keep = inner != outer
            part = owner[triangles]
            later_union = union[part]
            below = self.to_body(points - step * normals)
            above = self.to_body(points + step * normals)
            for j, p in enumerate(self.parts):
                if p.operation == "union":  # part j's own surface, facing the same way
                    keep &= ~(later_union & (part > j) & p.inside(below, 0.0)
                              & ~p.inside(above, 0.0))
            return keep, np.where(inner, 1.0, -1.0)

        return boundary_surface(self.corners, lattice, mask, select)

    def digest(self) -> str:
        """A fingerprint of the placed part (its triangles, in m)."""
        import hashlib

        return hashlib.sha256(np.ascontiguousarray(self.corners).tobytes()).hexdigest()[:16]

    def area(self) -> float:
        """The area of the triangles (a mesh's surface; for primitives, all of theirs)."""
        c = self.corners
        return float(0.5 * np.linalg.norm(np.cross(c[:, 1] - c[:, 0], c[:, 2] - c[:, 0]),
                                          axis=1).sum())


def _snap(v):
    near = np.round(v)
    return np.where(np.abs(v - near) < 1e-4, near, v)


@functools.lru_cache(maxsize=4)
def _mask(solid, lattice):
    if not solid.parts:
        mask, bad, overlaps = inside.node_mask(solid.corners, lattice)
        if overlaps:
            raise ValueError(f"domain.mesh = {solid.source!r}: its shells overlap (the lattice "
                             f"rays pass through two at once {overlaps} times), so its surface "
                             f"is not the part's; join them into one shell before meshing")
        if bad:
            raise ValueError(f"domain.mesh = {solid.source!r}: {bad} lattice rays cross the "
                             f"surface an odd number of times (self-intersecting?)")
        return mask
    nx, ny, nz = lattice.counts
    mask = np.empty(lattice.size, dtype=np.bool_)
    x = lattice.lo[0] + np.arange(nx) * lattice.dx
    y = lattice.lo[1] + np.arange(ny) * lattice.dx
    gx, gy = np.meshgrid(x, y, indexing="xy")
    plane = np.stack([gx.ravel(), gy.ravel(), np.zeros(nx * ny)], axis=1)
    for k in range(nz):
        plane[:, 2] = lattice.lo[2] + k * lattice.dx
        mask[k * nx * ny:(k + 1) * nx * ny] = solid.inside(plane, inside.TOLERANCE * lattice.dx)
    return mask
