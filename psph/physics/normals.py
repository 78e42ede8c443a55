"""Outward surface normals from a colour function: of the particles' labels
(:func:`colour_normals`, seed eqs. 22-24) and of the void on the lattice
(:class:`VoidNormals`)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from psph.geometry.labels import REMOVED
from psph.numerics import kernels
from psph.numerics.lattice import lattice_offsets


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


def normals(particles, operator, label, rows, kernel_name) -> np.ndarray:
    """``(len(rows), 4)``: outward unit normal and ``|grad c|`` of each row."""
    out = np.zeros((len(rows), 4))
    colour_normals(particles.positions, particles.volume, *operator.columns(), label,
                   np.asarray(rows, dtype=np.int64), operator.h, kernels.kernel_id(kernel_name),
                   out)
    return out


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
def void_normals(ijk, rows, grid, origin, counts, offsets, dx, h, kernel, exterior, out,
                 mirrored=False):
    """Outward unit normals of ``rows`` from the colour function of the void.

    The colour ``c`` is 1 in the void and 0 in the material, and
    ``grad c_i = sum_{j void} V grad_i W_ij`` over the lattice nodes ``j`` of the
    support of ``i`` that are void: removed particles, and every node above the top
    face (over the whole plane ``z > lz``, where the beam comes from). Nodes below the
    bottom face do not count: no beam reaches them; nodes outside a side face count as
    the node they mirror where the box's walls mirror (``mirrored``: a cut that reaches a
    wall continues beyond it), and not otherwise. On a part (``exterior``) every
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
                if mirrored:  # the wall's image of the node (the face nodes lie on it)
                    a = -a if a < 0 else (2 * (counts[0] - 1) - a if a >= counts[0] else a)
                    b = -b if b < 0 else (2 * (counts[1] - 1) - b if b >= counts[1] else b)
                if a < 0 or a >= counts[0] or b < 0 or b >= counts[1] or c < 0:
                    continue
                ga = a - origin[0]
                gb = b - origin[1]
                if ga < 0 or ga >= grid.shape[0] or gb < 0 or gb >= grid.shape[1]:
                    continue  # an image beyond this rank's nodes
                if grid[ga, gb, c - origin[2]] != REMOVED:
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

    def __init__(self, lattice, ijk, h, kernel_name, exterior=False, mirrored=False):
        self.ijk = np.ascontiguousarray(np.asarray(ijk).astype(np.int32))
        self.grid = LabelGrid(self.ijk)
        self.offsets = lattice_offsets(kernels.SUPPORT_FACTOR * h / lattice.dx)
        self.counts = np.array(lattice.counts, dtype=np.int64)
        self.dx = lattice.dx
        self.h = h
        self.kernel = kernels.kernel_id(kernel_name)
        self.exterior = bool(exterior)
        self.mirrored = bool(mirrored)

    def __call__(self, label, rows, changed=None, n_owned=0) -> np.ndarray:
        """``(len(rows), 4)``: outward unit normal and ``|grad c|`` of each row
        (``changed``, ``n_owned``: see :meth:`LabelGrid.update`)."""
        out = np.zeros((len(rows), 4))
        grid = self.grid.update(label, changed, n_owned)
        void_normals(self.ijk, np.asarray(rows, dtype=np.int64), grid,
                     self.grid.origin, self.counts, self.offsets, self.dx, self.h,
                     self.kernel, self.exterior, out, self.mirrored)
        return out
