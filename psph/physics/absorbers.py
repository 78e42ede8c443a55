"""The particles the beam and the losses act on, kept from the particles whose labels
changed: the top of every lattice column (:class:`ColumnTops`) and the list of surface
particles (:class:`SurfaceList`)."""

from __future__ import annotations

import numpy as np
from numba import njit

from psph.geometry.labels import REMOVED, is_surface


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
