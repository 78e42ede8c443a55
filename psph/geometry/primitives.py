"""Primitive parts: a box, a cylinder and a sphere (SI units, m).

Each gives an exact, closed inside test (a point within ``tolerance`` of the surface is
inside) and a fine outward triangulation of its surface, from which the boundary
particles' areas and normals are sampled (:mod:`psph.geometry.surface`). A scene folds
them in order with ``union`` and ``difference`` (:mod:`psph.geometry.solid`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

SHAPES = ("box", "cylinder", "sphere")
OPERATIONS = ("union", "difference")
AXES = ("x", "y", "z")
SEGMENTS = 256
"""Sides of a cylinder's triangulated surface (its area is short by 2.5e-5)."""


def vector(section, name, value, unit=" (m)"):
    """``value`` as three finite floats, or ``ValueError`` naming ``section.name``."""
    try:
        v = tuple(float(x) for x in value)
    except (TypeError, ValueError):
        v = ()
    if len(v) != 3 or not all(map(math.isfinite, v)):
        raise ValueError(f"{section}.{name} = {value!r} must be three finite numbers{unit}")
    return v


@dataclass(frozen=True)
class Part:
    """One entry of ``[[domain.parts]]``."""

    shape: str
    operation: str = "union"
    lo: tuple = ()  # box
    hi: tuple = ()
    centre: tuple = ()  # cylinder (the middle of its axis) and sphere
    radius: float = 0.0
    height: float = 0.0  # cylinder
    axis: str = "z"

    KEYS = {"box": ("lo", "hi"), "cylinder": ("centre", "radius", "height", "axis"),
            "sphere": ("centre", "radius")}

    @classmethod
    def from_table(cls, index: int, table) -> "Part":
        from psph import require

        s = f"domain.parts[{index}]"
        if not isinstance(table, dict):
            raise ValueError(f"{s} = {table!r} must be a table ([[domain.parts]])")
        shape = table.get("shape")
        require.choice(s, "shape", shape, SHAPES)
        allowed = ("shape", "operation") + cls.KEYS[shape]
        table = {k: v for k, v in table.items()  # the other shapes' defaults (a scene.json)
                 if k in allowed or v not in ((), [], 0.0, "z")}
        for key in table:
            if key not in allowed:
                raise ValueError(f"{s}.{key} is not a key of a {shape}; its keys: "
                                 f"{', '.join(allowed)}")
        missing = [k for k in cls.KEYS[shape] if k not in table and k != "axis"]
        if missing:
            raise ValueError(f"{s}: a {shape} needs {', '.join(missing)}")
        kw = {"shape": shape, "operation": table.get("operation", "union")}
        require.choice(s, "operation", kw["operation"], OPERATIONS)
        for key in ("lo", "hi", "centre"):
            if key in table:
                kw[key] = vector(s, key, table[key])
        for key in ("radius", "height"):
            if key in table:
                value = table[key]
                if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                        math.isfinite(value) and value > 0):
                    raise ValueError(f"{s}.{key} = {value!r} must be a positive number (m)")
                kw[key] = float(value)
        if "axis" in table:
            require.choice(s, "axis", table["axis"], AXES)
            kw["axis"] = table["axis"]
        part = cls(**kw)
        if shape == "box" and not all(b > a for a, b in zip(part.lo, part.hi)):
            raise ValueError(f"{s}: a box needs lo < hi on every axis, got lo = {part.lo}, "
                             f"hi = {part.hi}")
        return part

    def to_table(self) -> dict:
        out = {"shape": self.shape, "operation": self.operation}
        for key in self.KEYS[self.shape]:
            out[key] = list(getattr(self, key)) if key in ("lo", "hi", "centre") else getattr(
                self, key)
        return out

    # --- geometry in the part's own frame ---------------------------------------------
    def _local(self, points):
        """Points in a frame where the cylinder's axis is z."""
        p = np.asarray(points, dtype=np.float64) - np.asarray(self.centre)
        a = AXES.index(self.axis)
        return p[:, [(a + 1) % 3, (a + 2) % 3, a]]

    def inside(self, points, tolerance: float) -> np.ndarray:
        """True for points inside or within ``tolerance`` of the surface."""
        p = np.asarray(points, dtype=np.float64)
        if self.shape == "box":
            return np.all((p >= np.asarray(self.lo) - tolerance)
                          & (p <= np.asarray(self.hi) + tolerance), axis=1)
        if self.shape == "sphere":
            d = p - np.asarray(self.centre)
            return np.einsum("ij,ij->i", d, d) <= (self.radius + tolerance) ** 2
        q = self._local(p)
        return ((q[:, 0] ** 2 + q[:, 1] ** 2 <= (self.radius + tolerance) ** 2)
                & (np.abs(q[:, 2]) <= 0.5 * self.height + tolerance))

    def faces(self, points) -> tuple[np.ndarray, np.ndarray]:
        """``(depth, normal)``: the distance of ``points`` inside each face's surface
        (``(faces, m)``; a plane, the sphere, the cylinder's mantle) and the outward unit
        normal at its foot (``(faces, m, 3)``)."""
        p = np.asarray(points, dtype=np.float64)
        m = p.shape[0]
        if self.shape == "box":
            depth, normal = [], []
            for axis in range(3):
                for side, bound in ((-1.0, self.lo[axis]), (1.0, self.hi[axis])):
                    depth.append(side * (bound - p[:, axis]))
                    n = np.zeros((m, 3))
                    n[:, axis] = side
                    normal.append(n)
            return np.array(depth), np.array(normal)
        if self.shape == "sphere":
            d = p - np.asarray(self.centre)
            r = np.maximum(np.linalg.norm(d, axis=1), 1e-300)
            return (self.radius - r)[None], (d / r[:, None])[None]
        q = self._local(p)
        rho = np.maximum(np.hypot(q[:, 0], q[:, 1]), 1e-300)
        a = AXES.index(self.axis)
        mantle = np.zeros((m, 3))
        mantle[:, (a + 1) % 3] = q[:, 0] / rho
        mantle[:, (a + 2) % 3] = q[:, 1] / rho
        top, bottom = np.zeros((m, 3)), np.zeros((m, 3))
        top[:, a], bottom[:, a] = 1.0, -1.0
        half = 0.5 * self.height
        return (np.array([self.radius - rho, half - q[:, 2], half + q[:, 2]]),
                np.array([mantle, top, bottom]))

    def corners(self) -> np.ndarray:
        """An outward triangulation of the surface, ``(m, 3, 3)`` corners."""
        if self.shape == "box":
            return box_corners(self.lo, self.hi)
        if self.shape == "sphere":
            points, tri = icosphere(5)
            return np.asarray(self.centre) + self.radius * points[tri]
        angle = 2.0 * np.pi * (np.arange(SEGMENTS + 1) % SEGMENTS) / SEGMENTS
        ring = np.stack([np.cos(angle), np.sin(angle)], axis=1) * self.radius
        z0, z1 = -0.5 * self.height, 0.5 * self.height
        tris = []
        for k in range(SEGMENTS):
            a, b = ring[k], ring[k + 1]
            tris += [[(*a, z0), (*b, z0), (*b, z1)], [(*a, z0), (*b, z1), (*a, z1)],
                     [(0, 0, z1), (*a, z1), (*b, z1)], [(0, 0, z0), (*b, z0), (*a, z0)]]
        local = np.array(tris)
        a = AXES.index(self.axis)
        world = np.empty_like(local)
        world[..., (a + 1) % 3], world[..., (a + 2) % 3], world[..., a] = (
            local[..., 0], local[..., 1], local[..., 2])
        return world + np.asarray(self.centre)

    def sagitta(self) -> float:
        """How far the triangulation lies inside the exact surface, at the most (m)."""
        if self.shape == "box":
            return 0.0
        if self.shape == "cylinder":
            return self.radius * (1.0 - math.cos(math.pi / SEGMENTS))
        points, tri = icosphere(5)
        return self.radius * (1.0 - float(np.linalg.norm(points[tri].mean(axis=1), axis=1).min()))

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        if self.shape == "box":
            return np.asarray(self.lo), np.asarray(self.hi)
        c = np.asarray(self.centre)
        if self.shape == "sphere":
            return c - self.radius, c + self.radius
        half = np.full(3, self.radius)
        half[AXES.index(self.axis)] = 0.5 * self.height
        return c - half, c + half


def box_corners(lo, hi) -> np.ndarray:
    """The 12 outward triangles of the box ``[lo, hi]``."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    v = np.array([[x, y, z] for z in (lo[2], hi[2]) for y in (lo[1], hi[1]) for x in (lo[0], hi[0])])
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    tri = [t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]
    return v[np.array(tri)]


@functools.lru_cache(maxsize=8)
def icosphere(level: int) -> tuple[np.ndarray, np.ndarray]:
    """A unit sphere: the icosahedron subdivided ``level`` times, ``(points, triangles)``
    (``20 * 4**level`` outward triangles)."""
    t = (1.0 + 5.0 ** 0.5) / 2.0
    points = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t),
              (0, -1, -t), (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    points = [np.array(p, float) / np.linalg.norm(p) for p in points]
    tri = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
           (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
           (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    for _ in range(level):
        middle = {}

        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in middle:
                m = points[a] + points[b]
                points.append(m / np.linalg.norm(m))
                middle[key] = len(points) - 1
            return middle[key]

        tri = [f for a, b, c in tri for f in ((a, mid(a, b), mid(c, a)), (b, mid(b, c), mid(a, b)),
                                              (c, mid(c, a), mid(b, c)),
                                              (mid(a, b), mid(b, c), mid(c, a)))]
    return np.array(points), np.array(tri, dtype=np.int64)
