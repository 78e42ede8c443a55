"""What a sheet scene reads of its workpiece, for the box and for a solid part.

The labels, the one-sided rows, the template row, the beam's axis and column areas, the
losses' areas and the beam's normals all come from here, so the effects and the report
never ask which geometry they run on. :class:`Box` keeps the seed's arithmetic bit for
bit; :class:`Part` reads a solid's node mask (the same on every rank) and the surface
sampled from its triangles (:mod:`psph.geometry.surface`).
"""

from __future__ import annotations

import functools

import numpy as np

from psph.geometry import labels
from psph.numerics.lattice import lattice_offsets
from psph.geometry.surface import cut_supports, depth_layers, first_full_support
from psph.numerics.lattice import centre_row


class Box:
    """The seed's sheet: the box of the lattice."""

    solid = False
    exterior_void = False  # only removed particles and the half-space above are void
    mask = None

    def __init__(self, lattice):
        self.lattice = lattice
        self.counts = lattice.counts

    def labels(self, ijk) -> np.ndarray:
        return labels.initial_labels(ijk, self.counts)

    def one_sided(self, ijk, positions, radius) -> np.ndarray:
        from psph.numerics.schemes.stability import near_faces

        return near_faces(positions, self.lattice.lo, self.lattice.hi, radius, self.lattice.dx)

    def template(self, ijk, radius):
        """``(row, found)``: the template row's local index on the rank that holds it."""
        return centre_row(ijk, self.counts), True

    def surface_area(self, gid) -> np.ndarray:
        """The area of the workpiece's surface each particle stands for (0 inside)."""
        return self.lattice.face_areas(gid)

    def column_area(self, gid) -> np.ndarray:
        """The beam's cross-section of each particle's lattice column."""
        fractions = self.lattice.boundary_fractions(gid)
        return self.lattice.dx**2 * fractions[:, 0] * fractions[:, 1]

    def normals(self, gid):
        """Outward normals from the geometry (None: the labels' colour function)."""
        return None

    def centre_xy(self) -> tuple[float, float]:
        lo, hi = self.lattice.lo, self.lattice.hi
        return 0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])

    def column_bottoms(self) -> np.ndarray:
        """The lowest node index ``iz`` of every lattice column (``ix + nx iy``)."""
        return np.zeros(self.counts[0] * self.counts[1], dtype=np.int32)

    def axis_column(self, x, y) -> tuple[float, float]:
        """``(top z, thickness)`` of the part along the vertical line through (x, y)."""
        return self.lattice.hi[2], self.lattice.hi[2] - self.lattice.lo[2]

    def held(self, ijk, layers) -> np.ndarray:
        """The particles within ``layers`` lattice steps of the surface."""
        mask = np.ones(self.lattice.size, dtype=np.bool_)
        return _held(mask, self.counts, ijk, layers)


def _held(mask, counts, ijk, layers):
    nx, ny, nz = counts
    depth = depth_layers(mask, nx, ny, nz, layers)
    return depth[ijk[:, 0] + nx * (ijk[:, 1] + ny * ijk[:, 2])] > 0


class Part:
    """A solid (:class:`psph.geometry.solid.Solid`) on its bounding lattice."""

    solid = True
    exterior_void = True  # every node outside the part is void

    def __init__(self, solid, lattice):
        self.lattice = lattice
        self.counts = lattice.counts
        self.part = solid
        self.mask = solid.mask(lattice)
        self._surface = None
        self._volumes = None

    def _index(self, ijk) -> np.ndarray:
        nx, ny, _ = self.counts
        return ijk[:, 0] + nx * (ijk[:, 1] + ny * ijk[:, 2])

    def labels(self, ijk) -> np.ndarray:
        """A boundary node (a 6-neighbour missing) is SURFACE if it tops its column (the
        beam comes down -z), WALL otherwise; the rest INTERIOR."""
        nx, ny, nz = self.counts
        ijk = np.asarray(ijk, dtype=np.int64)
        boundary = depth_layers(self.mask, nx, ny, nz, 1)[self._index(ijk)] == 1
        label = np.where(boundary, labels.WALL, labels.INTERIOR).astype(np.int8)
        top = self.column_tops
        label[boundary & (ijk[:, 2] == top[ijk[:, 0] + nx * ijk[:, 1]])] = labels.SURFACE
        return label

    @functools.cached_property
    def column_tops(self) -> np.ndarray:
        """The highest node index ``iz`` of every lattice column (-1: an empty column)."""
        nx, ny, nz = self.counts
        m = self.mask.reshape(nz, ny * nx)
        return np.where(m.any(axis=0), nz - 1 - np.argmax(m[::-1], axis=0), -1).astype(np.int32)

    def column_bottoms(self) -> np.ndarray:
        nx, ny, nz = self.counts
        m = self.mask.reshape(nz, ny * nx)
        return np.where(m.any(axis=0), np.argmax(m, axis=0), -1).astype(np.int32)

    def one_sided(self, ijk, positions, radius) -> np.ndarray:
        nx, ny, nz = self.counts
        offsets = lattice_offsets(radius / self.lattice.dx)
        return cut_supports(np.ascontiguousarray(ijk, dtype=np.int64), self.mask, nx, ny, nz,
                            offsets)

    def template(self, ijk, radius):
        """``(row, found)``: the local index of the part's first node (in gid order) whose
        support's particles all have whole supports themselves (so its row is a bulk
        row), on the rank that holds it (the same node on any rank count), and whether
        the part has one at all."""
        nx, ny, nz = self.counts
        g = first_full_support(self.mask, nx, ny, nz,
                               lattice_offsets(2.0 * radius / self.lattice.dx))
        hit = np.flatnonzero(self._index(np.asarray(ijk, dtype=np.int64)) == g)
        return (int(hit[0]) if hit.size else None), g >= 0

    def _sampled(self):
        if self._surface is None:
            gid, area, normal, lost = self.part.surface(self.lattice, self.mask)
            self._surface = gid, area, normal, lost
        return self._surface

    def _lookup(self, gid):
        bgid = self._sampled()[0]
        k = np.searchsorted(bgid, gid).clip(max=max(bgid.size - 1, 0))
        return k, (bgid.size > 0) & (bgid[k] == gid)

    def surface_area(self, gid) -> np.ndarray:
        k, found = self._lookup(gid)
        return np.where(found, self._sampled()[1][k], 0.0)

    def lost_area(self) -> float:
        """The mesh's area that found no boundary particle (features below dx)."""
        return self._sampled()[3]

    def column_area(self, gid) -> np.ndarray:
        """The area of the part's shadow in each particle's beam column
        (:func:`psph.geometry.cover.column_cover`) for a part made of primitives; ``dx^2``
        for a mesh."""
        gid = np.asarray(gid, dtype=np.int64)
        if not self.part.parts:
            return np.full(gid.shape[0], self.lattice.dx**2)
        nx, ny, _ = self.counts
        return self._cover[gid % (nx * ny)]

    @functools.cached_property
    def _cover(self) -> np.ndarray:
        from psph.geometry.cover import column_cover

        return column_cover(self.part, self.lattice, self.column_tops >= 0)

    def own_volumes(self) -> np.ndarray:
        """The part's volume in each node's cell (gid order; ``numerics.volumes = "own"``,
        a part made of primitives): :func:`psph.geometry.cover.cell_volumes`."""
        from psph.geometry.cover import cell_volumes

        if self._volumes is None:
            nx, ny, nz = self.counts
            boundary = depth_layers(self.mask, nx, ny, nz, 1) == 1
            self._volumes = cell_volumes(self.part, self.lattice, self.mask, boundary)
        return self._volumes

    def normals(self, gid):
        k, found = self._lookup(gid)
        return np.where(found[:, None], self._sampled()[2][k], 0.0)

    def centre_xy(self) -> tuple[float, float]:
        lo, hi = self.part.bounds()
        return 0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])

    def column(self, x, y) -> int:
        """The lattice column nearest the vertical line through (x, y), or -1 outside."""
        nx, ny, _ = self.counts
        i = int(round((x - self.lattice.lo[0]) / self.lattice.dx))
        j = int(round((y - self.lattice.lo[1]) / self.lattice.dx))
        if not (0 <= i < nx and 0 <= j < ny) or self.column_tops[i + nx * j] < 0:
            return -1
        return i + nx * j

    def axis_column(self, x, y) -> tuple[float, float]:
        """``(top z, thickness)`` along the vertical through (x, y); where that misses
        the part (a ring, no beam), the part's whole height."""
        c = self.column(x, y)
        if c < 0:
            lo, hi = self.part.bounds()
            return float(hi[2]), float(hi[2] - lo[2])
        top, bottom = self.column_tops[c], self.column_bottoms()[c]
        dx = self.lattice.dx
        return self.lattice.lo[2] + top * dx, (top - bottom) * dx

    def held(self, ijk, layers) -> np.ndarray:
        return _held(self.mask, self.counts, np.asarray(ijk, dtype=np.int64), layers)

    def describe(self) -> dict:
        """The part for the run summary (the same on every rank)."""
        lo, hi = self.part.bounds()
        _, sampled, _, lost = self._sampled()
        # a mesh's area is its triangles'; a fold of primitives' is what sampling kept
        area = self.part.area() if not self.part.parts else float(sampled.sum()) + lost
        return {"source": self.part.source, "flipped": self.part.flipped,
                "digest": self.part.digest(),
                "particles": int(np.count_nonzero(self.mask)),
                "lattice": list(self.counts), "bounds": [lo.tolist(), hi.tolist()],
                "area": area, "sampled_area": float(sampled.sum()),
                "unsampled_area": self.lost_area()}


def of(domain, lattice):
    """The workpiece of a ``[domain]`` on its lattice."""
    solid = domain.solid()
    return Part(solid, lattice) if solid is not None else Box(lattice)
