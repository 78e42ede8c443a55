"""Particle labels, the seed's four-step removal update, and colour-function normals.

Every particle carries a label (seed section 3.2, ``laser-model.md``):

=========  =====  ===========================================================
label      value  meaning
=========  =====  ===========================================================
INTERIOR   0      active, computed with the scene's scheme
WALL       1      on an outer face of the sheet (not the top face)
SURFACE    2      laser surface: the top face, and every surface removal opens
REMOVED    3      molten and deleted: read by no weight, no sum, no normal
=========  =====  ===========================================================

WALL and SURFACE rows are the *surface rows*: their Laplacian uses the surface scheme
(PSE, the seed's choice) over their active neighbours.

The removal update runs after every time step, in the seed's order:

1. a particle with ``T >= T_m`` is marked molten;
2. the neighbours of every molten particle are flagged as candidates;
3. a candidate that is neither molten nor already a surface particle (WALL or
   SURFACE) becomes SURFACE;
4. the molten particles are deleted (REMOVED).

"Neighbour" in step 2 is a scene choice (``effects.removal.candidates``):
``"nearest"`` (the default) takes the 26 nearest lattice neighbours, the particles
whose lattice indices differ by at most one along every axis; ``"support"`` takes the
whole kernel support (every particle within ``2h``). Either way, every row that had
a molten particle in its support is re-assembled over its live neighbours
(:meth:`psph.operator.LaplacianOperator.rebuild_rows`), so no weight reads a removed
particle.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from psph import kernels

INTERIOR = np.int8(0)
WALL = np.int8(1)
SURFACE = np.int8(2)
REMOVED = np.int8(3)
NAMES = {0: "interior", 1: "wall", 2: "surface", 3: "removed"}
"""Label value -> name (the keys of the run summary's label counts)."""

CANDIDATE_RULES = ("nearest", "support")


def initial_labels(ijk, counts) -> np.ndarray:
    """Labels of a fresh sheet: the top face (``iz = nz - 1``) is SURFACE, the other
    outer faces are WALL, the rest INTERIOR. A pure function of the lattice indices,
    so ghosts get the same labels as their owners."""
    counts = np.asarray(counts)
    on_face = np.any((ijk == 0) | (ijk == counts - 1), axis=1)
    label = np.where(on_face, WALL, INTERIOR).astype(np.int8)
    label[ijk[:, 2] == counts[2] - 1] = SURFACE
    return label


def is_surface(label) -> np.ndarray:
    """True for the surface rows (WALL or SURFACE)."""
    return (label == WALL) | (label == SURFACE)


@njit(cache=True)
def neighbours_of(ptr, end, col, rows, n_owned):
    """Sorted unique owned particles in the rows ``rows`` (with the rows themselves)."""
    total = rows.shape[0]
    for m in range(rows.shape[0]):
        total += end[rows[m]] - ptr[rows[m]]
    out = np.empty(total, dtype=np.int64)
    n = 0
    for m in range(rows.shape[0]):
        i = rows[m]
        out[n] = i
        n += 1
        for k in range(ptr[i], end[i]):
            if col[k] < n_owned:
                out[n] = col[k]
                n += 1
    return np.unique(out[:n])


@njit(cache=True)
def mark_candidates(ptr, end, col, rows, molten, label, ijk, nearest, affected):
    """Steps 2 and 3 over the owned ``rows`` (those that can see a molten particle).

    ``molten`` (uint8, owned and ghost, halo-current) marks this step's molten
    particles. Every live, non-molten owned row with a molten neighbour is flagged in
    ``affected``; it becomes SURFACE if it is a candidate (a nearest lattice neighbour
    with ``nearest``, any neighbour otherwise) and was INTERIOR. Returns the number of
    new SURFACE particles. The neighbour relation is symmetric, so "the neighbours of
    a molten particle" are exactly the rows that see it, on any rank.
    """
    new = 0
    for m in range(rows.shape[0]):
        i = rows[m]
        if label[i] == REMOVED or molten[i]:
            continue
        for k in range(ptr[i], end[i]):
            j = col[k]
            if not molten[j]:
                continue
            affected[i] = True
            if label[i] != INTERIOR:
                continue
            if nearest and (abs(ijk[i, 0] - ijk[j, 0]) > 1 or abs(ijk[i, 1] - ijk[j, 1]) > 1
                            or abs(ijk[i, 2] - ijk[j, 2]) > 1):
                continue
            label[i] = SURFACE
            new += 1
    return new


@njit(cache=True)
def colour_normals(pos, vol, ptr, end, col, label, rows, h, kernel, out):
    """Outward unit normals of ``rows`` from the colour function (seed eqs. 22-24).

    ``grad c_i = (1/V_i) sum_j (V_i^2 + V_j^2) / 2 * c_ij * grad_i W_ij`` with
    ``c_ij = 2 rho_i / (rho_i + rho_j) = 1`` (one material) when ``i`` and ``j`` carry
    different labels and 0 otherwise, as the seed prints it: INTERIOR, WALL and SURFACE
    are three phases; removed particles are not in the rows at all. For a surface
    particle ``grad c`` points into the material behind it (the bulk, or the wall
    particles under the bottom of a hole), so the outward normal is
    ``n = -grad c / |grad c|``. Writes ``(n_x, n_y, n_z, |grad c|)`` per row into
    ``out``; a row without any neighbour in the other phase gets ``(0, 0, 0, 0)``.
    """
    for m in range(rows.shape[0]):
        i = rows[m]
        gx = 0.0
        gy = 0.0
        gz = 0.0
        li = label[i]
        for k in range(ptr[i], end[i]):
            j = col[k]
            if label[j] == li:
                continue
            x0 = pos[i, 0] - pos[j, 0]
            x1 = pos[i, 1] - pos[j, 1]
            x2 = pos[i, 2] - pos[j, 2]
            r = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
            f = 0.5 * (vol[i] * vol[i] + vol[j] * vol[j]) * kernels.dw_over_r(r, h, kernel)
            gx += f * x0
            gy += f * x1
            gz += f * x2
        norm = math.sqrt(gx * gx + gy * gy + gz * gz) / vol[i]
        if norm > 0.0:
            s = -1.0 / (norm * vol[i])
            out[m, 0] = gx * s
            out[m, 1] = gy * s
            out[m, 2] = gz * s
        else:
            out[m, 0] = 0.0
            out[m, 1] = 0.0
            out[m, 2] = 0.0
        out[m, 3] = norm


def lattice_offsets(radius_over_dx: float) -> np.ndarray:
    """Integer lattice offsets ``o != 0`` with ``|o| < radius/dx`` (the kernel support)."""
    m = int(math.ceil(radius_over_dx))
    k = np.arange(-m, m + 1)
    o = np.stack(np.meshgrid(k, k, k, indexing="ij"), axis=-1).reshape(-1, 3)
    r2 = np.sum(o * o, axis=1)
    keep = (r2 > 0) & (r2 < radius_over_dx**2 * (1 - 1e-12))
    return np.ascontiguousarray(o[keep].astype(np.int32))


class LabelGrid:
    """Labels of the local particles (owned and ghost) on their lattice index box, so a
    row can look up any lattice node of its support, removed or not."""

    def __init__(self, ijk):
        self.origin = ijk.min(axis=0).astype(np.int32)
        shape = tuple(int(v) for v in ijk.max(axis=0) - self.origin + 1)
        self.flat = np.ravel_multi_index(tuple((ijk - self.origin).T), shape)
        self.grid = np.full(shape, -1, dtype=np.int8)
        self.filled = False

    def update(self, label, changed=None, n_owned=0) -> np.ndarray:
        """The grid holding ``label``: written at every node, or, given ``changed`` (the
        only owned particles, below ``n_owned``, whose labels changed since the last
        call), at those and at the ghosts (from ``n_owned`` on) whose labels differ."""
        flat = self.grid.reshape(-1)
        if changed is None or not self.filled:
            flat[self.flat] = label
            self.filled = True
        else:
            ghosts = n_owned + np.flatnonzero(flat[self.flat[n_owned:]] != label[n_owned:])
            rows = np.concatenate((np.asarray(changed, dtype=np.int64), ghosts))
            flat[self.flat[rows]] = label[rows]
        return self.grid


@njit(cache=True)
def void_normals(ijk, rows, grid, origin, counts, offsets, dx, h, kernel, exterior, out):
    """Outward unit normals of ``rows`` from the colour function of the void.

    The colour ``c`` is 1 in the void and 0 in the material, and
    ``grad c_i = sum_{j void} V grad_i W_ij`` over the lattice nodes ``j`` of the
    support of ``i`` that are void: removed particles, and every node above the top
    face (over the whole plane ``z > lz``, where the beam comes from). Nodes outside
    the other faces do not count: no beam reaches them. On a part (``exterior``) every
    node outside it is void. ``grad c`` points from the material into the void, so
    ``n = grad c / |grad c|``. Only positions and labels are read, never a removed
    particle's temperature. Writes ``(n_x, n_y, n_z, |grad c|)`` into ``out``.
    """
    vol = dx * dx * dx
    for m in range(rows.shape[0]):
        i = rows[m]
        g0 = 0.0
        g1 = 0.0
        g2 = 0.0
        for q in range(offsets.shape[0]):
            a = ijk[i, 0] + offsets[q, 0]
            b = ijk[i, 1] + offsets[q, 1]
            c = ijk[i, 2] + offsets[q, 2]
            if exterior:  # a part: every node outside it is void, and removed ones
                ga = a - origin[0]
                gb = b - origin[1]
                gc = c - origin[2]
                if (0 <= ga < grid.shape[0] and 0 <= gb < grid.shape[1]
                        and 0 <= gc < grid.shape[2]):
                    g = grid[ga, gb, gc]
                    if g != REMOVED and g >= 0:
                        continue
            elif c < counts[2]:
                if a < 0 or a >= counts[0] or b < 0 or b >= counts[1] or c < 0:
                    continue
                if grid[a - origin[0], b - origin[1], c - origin[2]] != REMOVED:
                    continue
            o0 = offsets[q, 0] * dx
            o1 = offsets[q, 1] * dx
            o2 = offsets[q, 2] * dx
            r = math.sqrt(o0 * o0 + o1 * o1 + o2 * o2)
            f = -vol * kernels.dw_over_r(r, h, kernel)  # grad_i W_ij = (W'/r)(x_i - x_j)
            g0 += f * o0
            g1 += f * o1
            g2 += f * o2
        norm = math.sqrt(g0 * g0 + g1 * g1 + g2 * g2)
        if norm > 0.0:
            out[m, 0] = g0 / norm
            out[m, 1] = g1 / norm
            out[m, 2] = g2 / norm
        else:
            out[m, 0] = 0.0
            out[m, 1] = 0.0
            out[m, 2] = 0.0
        out[m, 3] = norm


class VoidNormals:
    """Outward normals from the void's colour function (:func:`void_normals`) on a
    lattice: the label grid, the support offsets and the kernel, wired once.

    ``ijk``: lattice indices of every particle whose label is known (a rank's owned and
    ghost particles, or all the particles of a snapshot, removed ones included); calls
    give the labels of those particles and the rows (indices into ``ijk``) to evaluate.
    """

    def __init__(self, lattice, ijk, h, kernel_name, exterior=False):
        self.ijk = np.ascontiguousarray(np.asarray(ijk).astype(np.int32))
        self.grid = LabelGrid(self.ijk)
        self.offsets = lattice_offsets(kernels.SUPPORT_FACTOR * h / lattice.dx)
        self.counts = np.array(lattice.counts, dtype=np.int64)
        self.dx = lattice.dx
        self.h = h
        self.kernel = kernels.kernel_id(kernel_name)
        self.exterior = bool(exterior)

    def __call__(self, label, rows, changed=None, n_owned=0) -> np.ndarray:
        """``(len(rows), 4)``: outward unit normal and ``|grad c|`` of each row
        (``changed``, ``n_owned``: see :meth:`LabelGrid.update`)."""
        out = np.zeros((len(rows), 4))
        grid = self.grid.update(label, changed, n_owned)
        void_normals(self.ijk, np.asarray(rows, dtype=np.int64), grid,
                     self.grid.origin, self.counts, self.offsets, self.dx, self.h,
                     self.kernel, self.exterior, out)
        return out


class ColumnTops:
    """The topmost live particle of every lattice column (x, y) this rank owns, as
    :func:`column_tops` finds them, kept from the particles whose labels changed: between
    two :meth:`reset` calls labels only become REMOVED, so a column's top only moves
    down. The owned particles sorted by column, top first (4 B a particle), and a cursor
    per column at its topmost live one; :meth:`update` moves the cursors of the columns of
    the changed particles only (a refresh at 1.6M spent 2 ms a call in
    :func:`column_tops`' pass over every particle)."""

    def __init__(self, ijk, n_owned, nx, ny):
        self.ijk, self.nx = ijk, int(nx)
        column = self._columns(np.arange(n_owned))
        self.order = np.lexsort((-ijk[:n_owned, 2], column)).astype(np.int32)
        self.end = np.searchsorted(column[self.order], np.arange(1, nx * ny + 1))
        self.start = np.concatenate(([0], self.end[:-1]))
        self.cursor = self.start.copy()

    def _columns(self, rows):
        return self.ijk[rows, 0].astype(np.int64) + self.nx * self.ijk[rows, 1]

    def reset(self, label) -> np.ndarray:
        """Every column's top from the labels: :meth:`tops`."""
        self.cursor[:] = self.start
        _advance(self.order, self.end, label, np.arange(self.end.shape[0]), self.cursor)
        return self.tops()

    def update(self, label, rows) -> np.ndarray:
        """The tops after the labels of the owned particles ``rows`` (and no others)
        changed since the last call: :meth:`tops`."""
        _advance(self.order, self.end, label, np.unique(self._columns(rows)), self.cursor)
        return self.tops()

    def tops(self) -> np.ndarray:
        """The local index of each column's topmost live particle, in column order."""
        live = self.cursor < self.end
        return self.order[self.cursor[live]].astype(np.int64)


@njit(cache=True)
def _advance(order, end, label, columns, cursor):
    for n in range(columns.shape[0]):
        c = columns[n]
        k = cursor[c]
        while k < end[c] and label[order[k]] == REMOVED:
            k += 1
        cursor[c] = k


class SurfaceList:
    """The owned live surface particles (WALL and SURFACE) in index order, as
    ``flatnonzero(is_surface(label[:n_owned]))`` gives them, kept from the particles
    whose labels changed: the others keep their place, the changed ones that are
    surface particles now are inserted in order."""

    def __init__(self, n_owned):
        self.n = int(n_owned)
        self.index = np.zeros(0, dtype=np.int64)
        self.kept = self.at = self.added = None  # the last update, for splice()

    def reset(self, label) -> np.ndarray:
        self.index = np.flatnonzero(is_surface(label[: self.n]))
        self.kept = self.at = self.added = None
        return self.index

    def update(self, label, changed, rows) -> np.ndarray:
        """``changed`` (bool over the owned particles) marks the only ones whose labels
        changed since the last call; ``rows`` lists them, sorted. The changed ones are
        ``added`` again if they are surface particles now."""
        self.kept = ~changed[self.index]
        keep = self.index[self.kept]
        self.added = rows[is_surface(label[rows])]
        self.at = np.searchsorted(keep, self.added)
        self.index = np.insert(keep, self.at, self.added)
        return self.index

    def splice(self, values, added) -> np.ndarray:
        """An array aligned with the index before the last :meth:`update`, aligned with
        it after: the kept entries' ``values``, and ``added`` (one a row of ``added``)
        in their places; no gather from arrays over every particle."""
        return np.insert(values[self.kept], self.at, added)


@njit(cache=True)
def column_tops(ijk, label, n_owned, nx, ny):
    """Local index of the topmost live particle of every lattice column (x, y) that
    this rank owns, in column order. The beam points down -z, so these are the only
    particles it can reach ("no active material above them")."""
    top = np.full(nx * ny, -1, dtype=np.int64)
    for i in range(n_owned):
        if label[i] == REMOVED:
            continue
        c = ijk[i, 0] + nx * ijk[i, 1]
        t = top[c]
        if t < 0 or ijk[i, 2] > ijk[t, 2]:
            top[c] = i
    return top[top >= 0]


def normals(particles, operator, label, rows, kernel_name) -> np.ndarray:
    """``(len(rows), 4)``: outward unit normal and ``|grad c|`` of each row."""
    out = np.zeros((len(rows), 4))
    colour_normals(particles.positions, particles.volume, operator.ptr, operator.end,
                   operator.col, label, np.asarray(rows, dtype=np.int64), operator.h,
                   kernels.kernel_id(kernel_name), out)
    return out
