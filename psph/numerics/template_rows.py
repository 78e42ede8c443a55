"""Template rows without weights of their own, and an assembly that skips them.

On a lattice most rows carry the template row's weights (to round-off; see
:mod:`psph.numerics.operator`). They keep no weights of their own: ``operator.val`` holds the
weights of the other rows only, row ``i``'s from ``operator.vptr[i]`` on (``-1`` for a
template row), and a row that leaves the template (rebuilt, re-coupled, averaged) gets
storage appended (:meth:`psph.numerics.operator.LaplacianOperator.materialise`). At 1.6M
particles that spares 8 B a neighbour, half the operator, on 82% of the rows.

:func:`assemble` (the set-up's) never makes the weights of every row either. It
assembles the template row first, on the rank that owns it, and shares it with its
geometry: each column's displacement, volume and row set, the row's own volume, set
and surface flag. A row with the same geometry (as many columns, each displacement
within :data:`DISPLACEMENT_ULPS` ulps of the coordinates, the same volumes and sets,
no mirror image in its support) gives the template's weights to the rounding of its
positions, which :meth:`~psph.numerics.operator.LaplacianOperator.use_template` would snap to
the template: it joins without being assembled. The others are assembled in chunks of
:data:`CHUNK` rows and matched against the template as they come, so no array of
weights over every slot is ever made. Every :data:`SAMPLE`-th row that joins by its
geometry is assembled all the same and must match; if one does not, every such row is
assembled and matched (the result is then the plain assembly's, only slower).
``tests/test_template.py`` checks that the operator is bit for bit the one that
assembling every row and matching them gives.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from psph.numerics.csr import fill_rows, match_rows, move_rows, scatter_rows, slot_weights

TEMPLATE_TOLERANCE = 1e-12
"""A row joins the template when each weight is within this times the template's largest
weight (lattice rows differ by ~2e-14 from the rounding of their positions)."""

CHUNK = 1 << 15
"""Rows per chunk of the assembly (its weights: about 20 MB at 1.6M particles)."""

SAMPLE = 61
"""Every how many rows that join the template by their geometry are assembled anyway."""

DISPLACEMENT_ULPS = 16.0
"""How many ulps (of the largest coordinate) a column's displacement may differ from the
template's (a lattice position is rounded once or twice)."""


class WeightStorage:
    """The weights of an operator's rows (a mixin of
    :class:`psph.numerics.operator.LaplacianOperator`): ``template`` for the template rows
    (``uses_template``), ``val`` from ``vptr[i]`` on for the others; ``val[used:]`` is free."""

    def row(self, i: int):
        """``(columns, weights)`` of row ``i`` (views: of the template for a template
        row)."""
        length = self.end[i] - self.ptr[i]
        w = (self.template[:length] if self.uses_template[i]
             else self.val[self.vptr[i] : self.vptr[i] + length])
        return self.col[self.ptr[i] : self.end[i]], w

    def weights(self) -> np.ndarray:
        """Every row's weights aligned with ``col`` (a new array of 8 B a slot: for
        analyses and tests)."""
        out = np.zeros(self.col.shape[0])
        slot_weights(self.ptr, self.end, self.vptr, self.val, self.uses_template, self.template,
                     out)
        return out

    def reserve(self, size: int):
        """Room in ``val`` for ``size`` more weights (grown by a quarter at least)."""
        need = self.used + int(size)
        if need > self.val.shape[0]:
            grown = np.empty(max(need, self.val.shape[0] + self.val.shape[0] // 4))
            grown[: self.used] = self.val[: self.used]
            self.val = grown

    def allocate(self, rows):
        """Fresh storage in ``val`` for ``rows`` (sorted, unique; as long as they are
        now: rows only shrink); they leave the template."""
        lengths = self.end[rows] - self.ptr[rows]
        total = int(lengths.sum())
        self.reserve(total)
        self.vptr[rows] = self.used + np.cumsum(lengths) - lengths
        self.used += total
        self.uses_template[rows] = False
        stencil = getattr(self, "_stencil", None)
        if stencil is not None:  # their columns or weights are about to change
            stencil.leave(self, rows)

    def materialise(self, rows):
        """The template rows among ``rows`` get storage holding the template's weights
        (so that they can change); they leave the template, with the same weights."""
        rows = np.unique(np.asarray(rows, dtype=np.int64))
        rows = rows[self.uses_template[rows]]
        if rows.size:
            self.allocate(rows)
            fill_rows(self.ptr, self.end, self.vptr, self.val, rows, self.template)

    def pack(self):
        """Repack ``val`` to the rows that are not template rows, nothing free."""
        keep = np.flatnonzero(~self.uses_template)
        lengths = self.end[keep] - self.ptr[keep]
        vptr = np.full(self.n_rows, -1, dtype=np.int64)
        vptr[keep] = np.cumsum(lengths) - lengths
        val = np.empty(int(lengths.sum()))
        move_rows(self.ptr, self.end, self.vptr, self.val, keep, vptr, val)
        self.vptr, self.val, self.used = vptr, val, val.shape[0]

    def use_template(self, weights, tolerance=TEMPLATE_TOLERANCE) -> int:
        """Make ``weights`` (one row's, in column order) the template; return the number
        of local rows that join it.

        A row joins when it has as many weights and each is within ``tolerance`` times
        ``max |weights|`` of the template's in the same slot; its weights become the
        template's (it gives up its storage, ``val`` is repacked), so every other use
        of the weights (bounds, rebuilt neighbours, the eigenvalue analysis) sees
        exactly the operator that :meth:`apply` applies. For results independent of the
        rank count, pass the same row's weights on every rank (rows' weights are
        themselves rank-independent).
        """
        t = np.array(weights, dtype=np.float64, copy=True)  # never a view of self.val
        self.materialise(np.flatnonzero(self.uses_template))  # the rows of an earlier template
        self.uses_template = np.zeros(self.n_rows, dtype=np.bool_)
        if t.size:
            match_rows(self.ptr, self.end, self.val, self.vptr, np.arange(self.n_rows), t,
                       tolerance * float(np.max(np.abs(t))), self.uses_template)
        self.template = t
        self._stencil = None  # found again with the new template rows
        self.pack()
        return int(np.count_nonzero(self.uses_template))


def share_template(op, row, comm) -> int:
    """Make row ``row``'s weights the template of ``op`` on every rank (collective):
    ``row`` is that row's local index on the one rank that owns it, None on the others.
    Returns the global number of rows that join the template."""
    mine = op.row(int(row))[1].copy() if row is not None else None
    weights = next(w for w in comm.allgather(mine) if w is not None)
    return comm.sum(op.use_template(weights))




def share(op, positions, volume, row, comm, tolerance, buf) -> dict:
    """The template row ``row`` (local index on the rank that owns it, None on the
    others), assembled there, and its geometry, on every rank (collective)."""
    mine = None
    if row is not None:
        i = int(row)
        chosen = np.array([i], dtype=np.int64)
        w = _assemble_range(op, positions, volume, i, i + 1, chosen, buf)
        cols = op.col[op.ptr[i]:op.end[i]].astype(np.int64)
        mine = {"weights": w, "disp": positions[i] - positions[cols], "vol": volume[cols],
                "sets": op.column_set[cols], "self_vol": float(volume[i]),
                "self_set": int(op.column_set[i]), "surface": bool(op.surface[i]),
                "cond": float(op.cond[i]), "fallback": bool(op.fallback[i]),
                "blend_fallback": bool(op.blend_fallback[i])}
    t = next(g for g in comm.allgather(mine) if g is not None)
    t["tolerance"] = tolerance * float(np.max(np.abs(t["weights"]), initial=0.0))
    return t


def assemble(op, positions, volume, rows, row, comm, tolerance, sample=SAMPLE) -> int:
    """Assemble ``rows`` of ``op`` with the template row ``row`` (see the module
    docstring; collective). Returns the number of local rows that joined the template."""
    buf = np.empty(op.n_rows + 1, dtype=np.int64)
    t = share(op, positions, volume, row, comm, tolerance, buf)
    op.template = np.array(t["weights"], dtype=np.float64)
    like = like_template(op, positions, volume, rows, t)
    candidates = rows[like]
    checked = candidates[::sample] if sample else candidates[:0]
    op.uses_template[candidates] = True
    op.uses_template[checked] = False
    op.cond[candidates] = t["cond"]
    op.fallback[candidates] = t["fallback"]
    op.blend_fallback[candidates] = t["blend_fallback"]
    chosen = np.union1d(rows[~like], checked)
    op.reserve(int(np.sum(op.end[chosen] - op.ptr[chosen])))
    _assemble_chunks(op, positions, volume, chosen, t, buf)
    if not op.uses_template[checked].all():  # a row like the template that is not: assemble all
        rest = np.setdiff1d(candidates, checked)
        op.uses_template[rest] = False
        op.reserve(int(np.sum(op.end[rest] - op.ptr[rest])))
        _assemble_chunks(op, positions, volume, rest, t, buf)
    op._stencil = None  # found with these template rows
    return int(np.count_nonzero(op.uses_template))


def _assemble_range(op, positions, volume, a, b, chosen, buf):
    """The weights of ``chosen`` (rows in ``[a, b)``) over the slots of rows ``a`` to
    ``b``: ``buf[a:b + 1]`` becomes those rows' offsets into them."""
    base = op.ptr[a]
    buf[a:b + 1] = op.ptr[a:b + 1] - base
    w = np.zeros(int(op.ptr[b] - base))
    op._assemble(positions, volume, buf, op.col[base:op.ptr[b]], chosen, w)
    return w


def _assemble_chunks(op, positions, volume, chosen, t, buf):
    """Assemble ``chosen`` (sorted) chunk by chunk; those that match the template join
    it, the others get storage."""
    for a in range(0, op.n_rows, CHUNK):
        b = min(a + CHUNK, op.n_rows)
        part = chosen[np.searchsorted(chosen, a):np.searchsorted(chosen, b)]
        if part.size == 0:
            continue
        w = _assemble_range(op, positions, volume, a, b, part, buf)
        if t["weights"].size:
            match_rows(buf, buf[1:], w, buf, part, t["weights"], t["tolerance"], op.uses_template)
        keep = part[~op.uses_template[part]]
        op.allocate(keep)
        scatter_rows(buf, w, op.vptr, op.val, keep)


def like_template(op, positions, volume, rows, t) -> np.ndarray:
    """Which of ``rows`` have the template row's geometry (bool per row of ``rows``)."""
    out = np.zeros(rows.shape[0], dtype=np.bool_)
    if op.column_set is None or t["weights"].size == 0:
        return out
    mirror = op.mirror is not None
    lo, hi = (np.asarray(m, dtype=np.float64) for m in (op.mirror if mirror
                                                        else (np.zeros(3), np.zeros(3))))
    scale = float(np.max(np.abs(positions), initial=0.0))
    tol = DISPLACEMENT_ULPS * float(np.spacing(scale))
    _like(op.ptr, op.end, op.col, positions, volume, op.column_set, op.surface, rows,
          np.ascontiguousarray(t["disp"], dtype=np.float64), np.asarray(t["vol"], np.float64),
          np.asarray(t["sets"], np.int8), t["self_vol"], t["self_set"], t["surface"], mirror,
          lo, hi, 2.0 * op.h, tol, out)
    return out


@njit(cache=True)
def _like(ptr, end, col, pos, vol, sets, surface, rows, disp, tvol, tsets, self_vol, self_set,
          self_surface, mirror, lo, hi, radius, tol, out):
    m = disp.shape[0]
    for n in range(rows.shape[0]):
        i = rows[n]
        if (end[i] - ptr[i] != m or surface[i] != self_surface or sets[i] != self_set
                or vol[i] != self_vol):
            continue
        if mirror:  # no mirror image in the support (psph.numerics.schemes._pairs.near_faces)
            near = False
            for a in range(3):
                if pos[i, a] - lo[a] < radius or hi[a] - pos[i, a] < radius:
                    near = True
            if near:
                continue
        ok = True
        for k in range(m):
            j = col[ptr[i] + k]
            if vol[j] != tvol[k] or sets[j] != tsets[k]:
                ok = False
                break
            for a in range(3):
                if not abs((pos[i, a] - pos[j, a]) - disp[k, a]) <= tol:
                    ok = False
            if not ok:
                break
        out[n] = ok
