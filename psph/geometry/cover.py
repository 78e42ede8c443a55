"""What a part covers of each beam column and of each lattice cell.

A beam column (``ix, iy``) takes the power that falls on the part's vertical shadow within
its ``dx x dx`` square, and a boundary particle carries the part of its cell inside the
part. Both are found by sampling: ``SAMPLES`` x ``SAMPLES`` vertical rays a square (a ray
hits if a point of it, every ``dx / Z_SAMPLES``, is inside), ``CELL_SAMPLES^3`` points a
cell, only where the answer is not whole (next to the part's boundary). What falls on a
column, or lies in a cell, that has no particle goes to the nearest one that has (the
4, then the 8 lattice neighbours), so the totals are the shadow's area and the part's
volume, to the sampling's error. For parts made of primitives (their inside test is
exact at any point).
"""

from __future__ import annotations

import numpy as np

SAMPLES = 32
Z_SAMPLES = 8
CELL_SAMPLES = 12
_RINGS = ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1))


def _offsets(k):
    """``k`` points across a unit interval centred on 0, at the midpoints of ``k`` parts."""
    return (np.arange(k) + 0.5) / k - 0.5


def column_cover(solid, lattice, has) -> np.ndarray:
    """The shadow's area (m^2) in each column (``ix + nx iy``) given ``has`` (bool a
    column: it has a particle), what falls on a column without one moved to a neighbour."""
    nx, ny, _ = lattice.counts
    dx = lattice.dx
    grid = has.reshape(ny, nx)
    cover = np.where(grid, dx * dx, 0.0)
    near = np.zeros_like(grid)
    whole = grid.copy()
    padded = np.pad(grid, 1)
    for a, b in _RINGS:
        shifted = padded[1 + b:1 + b + ny, 1 + a:1 + a + nx]
        near |= shifted
        whole &= shifted
    edge = np.flatnonzero((grid & ~whole) | (~grid & near))
    if edge.size:
        lo, hi = solid.bounds()
        zs = np.arange(lo[2], hi[2] + dx / Z_SAMPLES, dx / Z_SAMPLES)
        u = _offsets(SAMPLES) * dx
        fx, fy = np.meshgrid(u, u, indexing="ij")
        for c in edge:
            x = lattice.lo[0] + (c % nx) * dx + fx.ravel()
            y = lattice.lo[1] + (c // nx) * dx + fy.ravel()
            points = np.stack([np.repeat(x, zs.size), np.repeat(y, zs.size),
                               np.tile(zs, x.size)], axis=1)
            hit = solid.inside(points, 0.0).reshape(x.size, zs.size).any(axis=1)
            cover.flat[c] = dx * dx * hit.mean()
    return _move_orphans(cover, grid).ravel()


def cell_volumes(solid, lattice, mask, boundary) -> np.ndarray:
    """The part's volume in each cell (m^3; gid order), sampled at the ``boundary`` nodes
    and at the nodes next to them outside the part, whole cells elsewhere; the volume of
    a cell without a particle moved to a neighbour's."""
    nx, ny, nz = lattice.counts
    dx = lattice.dx
    vol = np.where(mask, dx**3, 0.0).reshape(nz, ny, nx)
    region = boundary.reshape(nz, ny, nx).copy()
    padded = np.pad(region, 1)
    for d in np.ndindex(3, 3, 3):
        region |= padded[d[0]:d[0] + nz, d[1]:d[1] + ny, d[2]:d[2] + nx]
    cells = np.flatnonzero(region)
    u = _offsets(CELL_SAMPLES) * dx
    sub = np.stack(np.meshgrid(u, u, u, indexing="ij"), axis=-1).reshape(-1, 3)
    ix, iy, iz = cells % nx, (cells // nx) % ny, cells // (nx * ny)
    centre = np.stack([ix, iy, iz], axis=1) * dx + np.asarray(lattice.lo)
    for start in range(0, cells.size, 256):
        part = slice(start, start + 256)
        points = (centre[part, None, :] + sub[None, :, :]).reshape(-1, 3)
        inside = solid.inside(points, 0.0).reshape(-1, sub.shape[0])
        vol.flat[cells[part]] = dx**3 * inside.mean(axis=1)
    kept = mask.reshape(nz, ny, nx)
    out = np.where(kept, vol, 0.0)
    steps = sorted((d for d in np.ndindex(3, 3, 3) if d != (1, 1, 1)),
                   key=lambda d: sum((x - 1) ** 2 for x in d))  # the 6, the 12, the 8
    for k, j, i in zip(*np.nonzero(~kept & (vol > 0.0))):
        for dk, dj, di in steps:
            q = (k + dk - 1, j + dj - 1, i + di - 1)
            if 0 <= q[0] < nz and 0 <= q[1] < ny and 0 <= q[2] < nx and kept[q]:
                out[q] += vol[k, j, i]
                break
    return out.ravel()


def _move_orphans(amount, has):
    """``amount`` (2D) with what lies where ``has`` is False added to a neighbour that has
    (the first of the 4, then the 8, around it), where there is one."""
    out = np.where(has, amount, 0.0)
    ny, nx = has.shape
    for j, i in zip(*np.nonzero(~has & (amount > 0.0))):
        for a, b in _RINGS:
            if 0 <= i + a < nx and 0 <= j + b < ny and has[j + b, i + a]:
                out[j + b, i + a] += amount[j, i]
                break
    return out
