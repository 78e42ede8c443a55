"""Triangle surfaces from mesh files: read, merge, check closed and oriented.

A part must be a closed, consistently oriented 2-manifold: every undirected edge is
shared by exactly two triangles, which run along it in opposite directions. A surface
whose every connected shell encloses negative volume (normals pointing inward) is
flipped, and the flip is reported; a surface with mixed orientations, or shells of both
signs whose total is negative, is refused. meshio reads the files (STL, OBJ, Gmsh,
VTU, VTK, PLY, OFF); STL comes back in float32, which is widened before scaling.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

UNITS = {"m": 1.0, "mm": 1e-3, "um": 1e-6}
SUFFIXES = (".stl", ".obj", ".msh", ".vtu", ".vtk", ".ply", ".off")


@dataclass(frozen=True)
class Surface:
    """A closed, outward-oriented triangle surface in metres."""

    points: np.ndarray  # (n, 3) float64
    triangles: np.ndarray  # (m, 3) int64, counter-clockwise seen from outside
    flipped: bool = False  # the file's normals pointed inward and were flipped

    @property
    def area(self) -> float:
        return float(triangle_areas(self.points, self.triangles).sum())

    @property
    def volume(self) -> float:
        return float(signed_volumes(self.points, self.triangles).sum())

    def corners(self) -> np.ndarray:
        """The three corners of every triangle, ``(m, 3, 3)``."""
        return self.points[self.triangles]


def triangle_areas(points, triangles) -> np.ndarray:
    p = points[triangles]
    return 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)


def signed_volumes(points, triangles) -> np.ndarray:
    """Each triangle's signed tetrahedron volume against the points' mean."""
    p = points[triangles] - points.mean(axis=0)
    return np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])) / 6.0


def read(path, units: str, key: str = "domain.mesh") -> Surface:
    """The closed surface of the mesh file ``path`` in ``units`` (m, mm or um), checked
    and oriented outward; ``ValueError`` naming ``key`` for anything a part cannot be."""
    path = Path(path)
    if units not in UNITS:
        raise ValueError(f"{key} = {str(path)!r} needs domain.units: 'm', 'mm' or 'um' (a "
                         f"mesh file carries no units), got {units!r}")
    if path.suffix.lower() not in SUFFIXES:
        raise ValueError(f"{key} = {str(path)!r}: unknown mesh format {path.suffix!r}; "
                         f"use one of {', '.join(SUFFIXES)}")
    if not path.is_file():
        raise ValueError(f"{key} = {str(path)!r}: no such file")
    import contextlib
    import io
    import warnings

    import meshio

    try:
        with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
            warnings.simplefilter("ignore", RuntimeWarning)  # its STL sniffing overflows
            mesh = meshio.read(path)
    except SystemExit:  # meshio prints and exits when no reader fits
        raise ValueError(f"{key} = {str(path)!r} cannot be read as a mesh (meshio found no "
                         f"reader for it)") from None
    except Exception as exc:
        raise ValueError(f"{key} = {str(path)!r} cannot be read as a mesh "
                         f"({type(exc).__name__}: {exc})") from None
    blocks = [np.asarray(c.data, dtype=np.int64) for c in mesh.cells if c.type == "triangle"]
    blocks += [np.asarray(c.data, dtype=np.int64)[:, [0, 1, 2, 0, 2, 3]].reshape(-1, 3)
               for c in mesh.cells if c.type == "quad"]
    if not blocks:
        kinds = ", ".join(sorted({c.type for c in mesh.cells})) or "none"
        raise ValueError(f"{key} = {str(path)!r} has no surface triangles (cells: {kinds}); "
                         f"export the part's surface")
    points = np.asarray(mesh.points, dtype=np.float64)[:, :3] * UNITS[units]
    return closed_surface(points, np.concatenate(blocks), f"{key} = {str(path)!r}")


def closed_surface(points, triangles, what: str = "the surface") -> Surface:
    """Merge coincident points, drop collapsed triangles, check that the surface is
    closed, manifold and consistently oriented, and orient it outward."""
    points = np.asarray(points, dtype=np.float64)
    unique, inverse = np.unique(points, axis=0, return_inverse=True)
    tri = inverse.reshape(-1)[np.asarray(triangles, dtype=np.int64)]
    tri = tri[(tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 0] != tri[:, 2])]
    if tri.shape[0] < 4:
        raise ValueError(f"{what}: {tri.shape[0]} triangles cannot close a volume")
    n = np.int64(unique.shape[0])
    edges = tri[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    undirected = np.sort(edges, axis=1) @ np.array([n, 1])
    keys, counts = np.unique(undirected, return_counts=True)
    if np.any(counts == 1):
        raise ValueError(f"{what} is not closed: {int(np.sum(counts == 1))} edges belong to one "
                         f"triangle only (a hole in the surface); close it before meshing")
    if np.any(counts > 2):
        raise ValueError(f"{what} is not a manifold: {int(np.sum(counts > 2))} edges are shared "
                         f"by more than two triangles")
    directed = np.sort(edges @ np.array([n, 1]))
    reverse = edges[:, ::-1] @ np.array([n, 1])
    found = np.searchsorted(directed, reverse).clip(max=directed.size - 1)
    against = int(np.count_nonzero(directed[found] != reverse)) // 2  # both copies miss
    if against:
        raise ValueError(f"{what}: its triangles are not consistently oriented ({against} edges "
                         f"run the same way in both their triangles); re-orient the mesh")
    shell, volumes = _shell_volumes(tri, n, signed_volumes(unique, tri))
    flipped = False
    if np.all(volumes < 0):
        tri = tri[:, ::-1].copy()
        flipped = True
    elif volumes.sum() <= 0:
        raise ValueError(f"{what}: its shells enclose volumes of both signs "
                         f"({', '.join(f'{v:.3g}' for v in volumes)} m^3) with a negative "
                         f"total, so which side is inside is ambiguous; orient it outward")
    else:  # a negative shell is a cavity only inside a positive one
        outer = np.isin(shell, np.flatnonzero(volumes > 0))
        for k in np.flatnonzero(volumes < 0):
            point = unique[tri[shell == k][0, 0]]
            if winding_number(unique[tri[outer]], point) < 0.5:
                raise ValueError(
                    f"{what}: shell {k} encloses a negative volume ({volumes[k]:.3g} m^3) and "
                    f"lies inside no other shell: its normals point inward; orient it outward")
    return Surface(unique, np.ascontiguousarray(tri), flipped)


def winding_number(corners, point) -> float:
    """The generalised winding number of the triangles ``corners`` ``(m, 3, 3)`` about
    ``point``: the solid angle they subtend over 4 pi (1 inside a closed outward shell,
    0 outside)."""
    a, b, c = (corners[:, k] - point for k in range(3))
    la, lb, lc = (np.linalg.norm(v, axis=1) for v in (a, b, c))
    det = np.einsum("ij,ij->i", a, np.cross(b, c))
    div = (la * lb * lc + np.einsum("ij,ij->i", a, b) * lc + np.einsum("ij,ij->i", b, c) * la
           + np.einsum("ij,ij->i", c, a) * lb)
    return float(np.sum(2.0 * np.arctan2(det, div)) / (4.0 * np.pi))


def _shell_volumes(tri, n, volumes):
    """``(shell of each triangle, signed volume of each shell)``: connected shells are
    triangles joined by points."""
    parent = np.arange(n)
    pairs = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]]])
    while True:  # label propagation: every point takes the smallest label it touches
        low = np.minimum(parent[pairs[:, 0]], parent[pairs[:, 1]])
        new = parent.copy()
        np.minimum.at(new, pairs[:, 0], low)
        np.minimum.at(new, pairs[:, 1], low)
        new = new[new]
        if np.array_equal(new, parent):
            break
        parent = new
    shell = np.unique(parent[tri[:, 0]], return_inverse=True)[1].reshape(-1)
    return shell, np.bincount(shell, weights=volumes)
