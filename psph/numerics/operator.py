"""The assembled Laplacian: one sparse product per evaluation.

``lap(T)_i = sum_j w_ij (T_j - T_i)`` over CSR rows (owned particles) and columns
(owned and ghost particles). Rows that are not updated (for example the fixed outer
layer of the Gaussian-pulse benchmark) are stored empty and give 0.

Each row has its own scheme: the operator's ``scheme`` on interior rows, and
``surface_scheme`` (PSE by default, the seed's choice) on the rows flagged as surface.
Row ``i`` occupies ``col[ptr[i]:end[i]]``: a row can shrink in place when material is
removed (:meth:`LaplacianOperator.rebuild_rows`), so that no weight ever reads a
removed particle, without re-packing the whole matrix.

Correction matrices whose 1-norm condition number exceeds ``cond_limit``, or that are
singular, are never used: that particle's row falls back to the (fixed, conservative)
PSE weights, and the count is reported in :meth:`LaplacianOperator.summary`.

On a lattice most rows carry the same weights (the bulk, away from faces and removed
material), to round-off. :meth:`LaplacianOperator.use_template` marks the rows that
match one *template* row and gives them the template's weights exactly; the product
then reads their weights from the template, which stays in cache, and streams only
their column indices: 4 instead of 12 bytes a nonzero, which is what two ranks sharing
this machine's memory bandwidth are short of. They store no weights of their own
(``val`` holds the other rows', row ``i``'s from ``vptr[i]`` on), and the set-up's
assembly skips the rows with the template's geometry (:mod:`psph.numerics.template_rows`). A
rebuilt or re-coupled row leaves the template and gets storage (:meth:`materialise`).
The template rows whose neighbours lie at fixed index offsets (the box's bulk) do not
even read their columns: they are swept along the local index (:mod:`psph.numerics.stencil_rows`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from psph import require
from psph.numerics import coupling
from psph.numerics import stencil_rows
from psph.numerics import template_rows
from psph.numerics.csr import (compact, compact_rows, concatenated_ranges, gather_rows,
                               gershgorin, ghost_rows, neighbours_of, row_slots,
                               rows_with_marked_column, scatter_rows)
from psph.numerics.kernels import SUPPORT_FACTOR, kernel_id
from psph.numerics.schemes import CORRECTED, scheme_name
from psph.numerics.schemes import pse
from psph.numerics.schemes.assemble import assemble_weights
from psph.numerics.template_rows import TEMPLATE_TOLERANCE, WeightStorage, share_template  # noqa: F401

DEFAULT_COND_LIMIT = 1e8
"""Largest accepted 1-norm condition number of a correction matrix."""

FALLBACK_SCHEME = "PSE"


@dataclass
class LaplacianOperator(WeightStorage):
    """Assembled weights over the owned rows of a rank (one scheme per row); the storage
    of the weights, the template's and the others', is :class:`WeightStorage`'s."""

    ptr: np.ndarray  # int64, n_rows + 1: first slot of each row
    end: np.ndarray  # int64, n_rows: one past the last used slot of each row
    col: np.ndarray
    val: np.ndarray  # the weights of the rows that are not template rows (from vptr)
    scheme: str
    kernel: str
    h: float
    dx: float
    cond: np.ndarray  # per owned row; nan for rows not assembled
    fallback: np.ndarray  # bool per owned row: fell back to PSE
    surface: np.ndarray  # bool per owned row: assembled with surface_scheme
    surface_scheme: str = FALLBACK_SCHEME
    cond_limit: float = DEFAULT_COND_LIMIT
    mirror: tuple | None = None  # (lo, hi): box faces that reflect
    blend: float = 0.0  # fraction of blend_scheme blended into interior rows (stability)
    blend_scheme: str = FALLBACK_SCHEME
    template: np.ndarray | None = None  # weights shared by the template rows (none: empty)
    uses_template: np.ndarray | None = None  # bool per owned row: its weights are the template's
    blend_fallback: np.ndarray | None = None  # bool per owned row: the blend's partner fell back
    coupling: str = "rows"  # "pairs", "average": pairs share one conductance (numerics.coupling)
    column_set: np.ndarray | None = None  # int8 per local particle: 0 interior, 1 surface, -1
    own: np.ndarray | None = None  # "average": the rows' own weights, aligned with col
    vptr: np.ndarray | None = None  # int64 per row: its weights' start in val; -1: template

    def __post_init__(self):
        if self.vptr is None:  # val aligned with col
            self.vptr = self.ptr[:-1].astype(np.int64, copy=True)
        self.used = int(self.val.shape[0])  # val[used:] is free
        if self.template is None:
            self.template = np.zeros(0)
        if self.uses_template is None:
            self.uses_template = np.zeros(self.n_rows, dtype=np.bool_)
        if self.blend_fallback is None:
            self.blend_fallback = np.zeros(self.n_rows, dtype=np.bool_)
        self.flipped = np.zeros(self.n_rows, dtype=np.bool_)  # rows whose set changed
        self.touched = np.zeros(self.n_rows, dtype=np.bool_)  # own weights changed ("average")
        self._ghost_rows = None
        self._stencil = None  # psph.numerics.stencil_rows.Stencil, found on the first product

    @property
    def pair_scheme(self) -> str:
        """The scheme of the cross pairs' shared weights
        (:func:`psph.numerics.coupling.pair_scheme`)."""
        return coupling.pair_scheme(self.scheme, self.surface_scheme)

    @property
    def n_rows(self) -> int:
        return self.ptr.shape[0] - 1

    @property
    def nnz(self) -> int:
        return int(np.sum(self.end - self.ptr[:-1]))

    @property
    def fallback_rows(self) -> np.ndarray:
        """The rows that fell back to PSE."""
        return np.flatnonzero(self.fallback)

    def entries(self):
        """``(slots, rows)``: the used positions in ``col`` (and :meth:`weights`) and
        their rows."""
        return concatenated_ranges(self.ptr[:-1], self.end)

    def matrix(self):
        """The operator as a scipy CSR matrix over the local rows and columns,
        ``L_ij = w_ij - delta_ij sum_k w_ik`` (on one rank, the whole operator; for
        eigenvalue analyses)."""
        import scipy.sparse as sp

        slots, rows = self.entries()
        n = self.n_rows
        w = sp.csr_matrix((self.weights()[slots], (rows, self.col[slots].astype(np.int64))),
                          shape=(n, max(n, int(self.col[slots].max(initial=-1)) + 1)))
        diagonal = sp.diags(np.asarray(w.sum(axis=1)).ravel(), shape=w.shape)
        return (w - diagonal).tocsr()

    def apply(self, field, out, scale=1.0):
        """``out[i] = scale * sum_j w_ij (field_j - field_i)`` for every owned row ``i``.

        ``field`` holds owned then ghost values (the ghosts must be current). The
        stencil rows (:mod:`psph.numerics.stencil_rows`) are swept first, the others by their
        columns.
        """
        self.stencil.apply(self, field, out, scale)
        return out

    @property
    def stencil(self) -> stencil_rows.Stencil:
        """The stencil rows, found again after a new template."""
        if self._stencil is None:
            self._stencil = stencil_rows.Stencil(self)
        return self._stencil

    def stability_bound(self, rows=None) -> float:
        """Gershgorin bound on the spectral radius of the local rows (``>= |lambda|``).

        Row ``i`` of ``lap`` has diagonal ``-sum_j w_ij`` and off-diagonals ``w_ij``, so
        every eigenvalue satisfies ``|lambda| <= max_i (|sum_j w_ij| + sum_j |w_ij|)``.
        Take the maximum over ranks for the global bound. ``rows`` restricts the maximum
        to some rows (e.g. those just rebuilt).
        """
        if rows is None:
            rows = np.arange(self.n_rows)
        return float(gershgorin(self.ptr, self.end, self.vptr, self.val, self.uses_template,
                                self.template, np.asarray(rows, np.int64)))

    def rebuild_rows(self, rows, positions, volume, alive, surface):
        """Drop dead columns from ``rows`` and re-assemble them over the live ones.

        ``alive`` is a bool mask over local particles (owned and ghost); ``surface``
        the new surface flag of each of ``rows``. Dead rows among ``rows`` become empty.
        Interior rows are re-assembled with the operator's scheme (with the PSE
        fallback), surface rows with ``surface_scheme``.
        """
        rows = np.asarray(rows, dtype=np.int64)
        if rows.size == 0:
            return
        if self._stencil is not None:  # their columns change: not from a packed copy
            self._stencil.changed(self, rows)
        self.surface[rows] = surface
        if self.column_set is not None:
            sets = np.where(alive[rows], coupling.row_sets(None, surface), coupling.NO_ROW)
            if self.coupling == "pairs":  # the rows that the sheet re-couples
                self.flipped[rows[(sets != self.column_set[rows]) & alive[rows]]] = True
            self.column_set[rows] = sets
        live_rows = rows[alive[rows]]
        self.end[rows[~alive[rows]]] = self.ptr[rows[~alive[rows]]]
        self.cond[rows[~alive[rows]]] = np.nan
        self.fallback[rows] = False
        self.blend_fallback[rows] = False
        compact_rows(self.ptr, self.end, self.col, live_rows, alive)
        self.allocate(np.unique(rows[self.uses_template[rows]]))  # they leave the template
        sub_ptr, sub_col = gather_rows(self.ptr, self.end, self.col, live_rows, self.n_rows)
        w = np.zeros(sub_col.shape[0])
        self._assemble(positions, volume, sub_ptr, sub_col, live_rows, w)
        scatter_rows(sub_ptr, w, self.vptr, self.val, live_rows)
        if self.own is not None:  # the mean conductances follow in coupling.average
            scatter_rows(sub_ptr, w, self.ptr, self.own, live_rows)
            self.touched[rows] = True

    def _assemble(self, positions, volume, ptr, col, rows, w):
        """Weights of ``rows`` (by their surface flag) into ``w``, aligned with ``col``."""
        kid = kernel_id(self.kernel)
        radius = SUPPORT_FACTOR * self.h
        pse_scale = pse.lattice_normalisation(self.h, self.dx, radius)
        for interior, scheme, chosen in ((True, self.scheme, rows[~self.surface[rows]]),
                                         (False, self.surface_scheme, rows[self.surface[rows]])):
            if chosen.size == 0:
                continue
            assemble_weights(scheme, positions, volume, ptr, col, chosen, self.h, kid,
                             pse_scale, w, self.cond, self.mirror)
            if interior and self.blend > 0.0:  # the blend is for interior rows only
                _blend(self, positions, volume, ptr, col, chosen, w, kid, pse_scale)
            if scheme in CORRECTED:
                bad = chosen[~(self.cond[chosen] <= self.cond_limit)]
                if bad.size:
                    assemble_weights(FALLBACK_SCHEME, positions, volume, ptr, col, bad,
                                     self.h, kid, pse_scale, w, np.empty(self.n_rows),
                                     self.mirror)
                    self.fallback[bad] = True
        if self.coupling == "pairs":
            coupling.couple(self, positions, volume, ptr, ptr[1:], col, rows, w, kid,
                            pse_scale)

    def recouple(self, rows, positions, volume):
        """Give the cross pairs of interior ``rows`` the pair scheme's weights after a
        neighbour changed set (their own weights do not depend on the sets, so no row is
        re-assembled; :mod:`psph.numerics.coupling`)."""
        rows = np.asarray(rows, dtype=np.int64)
        self.materialise(rows)  # a template row starts from the template's weights
        coupling.couple(self, positions, volume, self.ptr, self.end, self.col, rows,
                        self.val, kernel_id(self.kernel),
                        pse.lattice_normalisation(self.h, self.dx, SUPPORT_FACTOR * self.h),
                        wptr=self.vptr)

    def rows_listing(self, owned, ghosts) -> np.ndarray:
        """The owned rows whose lists hold one of the ``owned`` particles (neighbour lists
        are symmetric) or one of the ``ghosts`` (numbered from 0 at the first ghost; from
        a ghost-to-row map made on first use, a superset of the current lists, which only
        shrink)."""
        rows = neighbours_of(self.ptr, self.end, self.col, np.asarray(owned, np.int64),
                             self.n_rows)
        if len(ghosts) == 0:
            return rows
        if self._ghost_rows is None:
            self._ghost_rows = _ghost_to_rows(self)
        ptr, owners = self._ghost_rows
        ghosts = np.asarray(ghosts, np.int64)
        slots, _ = concatenated_ranges(ptr[ghosts], ptr[ghosts + 1])
        return np.union1d(rows, owners[slots])

    def columns(self) -> tuple:
        """``(ptr, end, col)``: row ``i`` lists the local particles ``col[ptr[i]:end[i]]``
        (read by the kernels that walk the neighbour lists; written only here)."""
        return self.ptr, self.end, self.col

    def rows_with_column(self, marked) -> np.ndarray:
        """Bool over the owned rows: which list a local particle that ``marked`` flags."""
        return rows_with_marked_column(self.ptr, self.end, self.col, marked)

    @property
    def averaged(self) -> bool:
        """Whether the pairs take the mean of their rows' conductances (``"average"``)."""
        return self.own is not None

    def sets_of(self, rows) -> np.ndarray:
        """The sets of the local particles ``rows``: 0 interior, 1 surface, -1 no row."""
        return self.column_set[rows]

    def assign_sets(self, sets, exchange) -> np.ndarray:
        """Give the owned rows the sets ``sets``, bring the ghosts' current with
        ``exchange(array)`` (a halo update); bool over the local particles: which changed
        to a live set."""
        before = self.column_set.copy()
        self.column_set[: self.n_rows] = sets
        exchange(self.column_set)
        return (before != self.column_set) & (self.column_set >= 0)

    def forget_changed_sets(self) -> None:
        """Start the record of rows whose set changed (read by the pair coupling) again."""
        self.flipped[:] = False

    def storage_bytes(self) -> int:
        """Bytes of the operator's rows and weights."""
        return sum(a.nbytes for a in (self.ptr, self.end, self.col, self.val, self.vptr,
                                      self.template))

    def summary(self) -> dict:
        """Local counts and conditioning (reduce across ranks for global figures)."""
        c = self.cond[~np.isnan(self.cond)]
        return {
            "scheme": self.scheme,
            "surface_scheme": self.surface_scheme,
            "kernel": self.kernel,
            "rows": int(np.count_nonzero(self.end - self.ptr[:-1])),
            "surface_rows": int(np.count_nonzero(self.surface & (self.end > self.ptr[:-1]))),
            "nnz": self.nnz,
            "fallback": int(np.count_nonzero(self.fallback)),
            "blend_fallback": int(np.count_nonzero(self.blend_fallback)),
            "template_rows": int(np.count_nonzero(self.uses_template)),
            "cond_min": float(c.min()) if c.size else float("nan"),
            "cond_median": float(np.median(c)) if c.size else float("nan"),
            "cond_max": float(c.max()) if c.size else float("nan"),
            "cond_over_limit": int(np.count_nonzero(c > self.cond_limit)),
        }


def _ghost_to_rows(op):
    """For each ghost, the owned rows whose neighbour list contains it (CSR). Two passes
    over the rows, no per-slot temporaries (at 1.6M particles a per-slot int64 array is
    0.5 GB a rank)."""
    n_owned = op.n_rows
    n_ghost = (op.column_set.shape[0] if op.column_set is not None
               else int(op.col.max(initial=n_owned - 1)) + 1) - n_owned
    ptr = np.zeros(max(n_ghost, 0) + 1, dtype=np.int64)
    owners = ghost_rows(op.ptr, op.end, op.col, n_owned, ptr)
    return ptr, owners


def assemble_operator(
    positions,
    volume,
    neighbors,
    scheme,
    kernel,
    h,
    dx,
    active_rows=None,
    cond_limit=DEFAULT_COND_LIMIT,
    surface_rows=None,
    surface_scheme=FALLBACK_SCHEME,
    mirror=None,
    blend=None,
    coupling_rule="rows",
    column_set=None,
    consume=False,
    template=None,
) -> LaplacianOperator:
    """Assemble ``scheme`` with ``kernel`` and smoothing length ``h`` into weights.

    Parameters
    ----------
    positions, volume:
        Local particles (owned first, then ghosts).
    neighbors:
        :class:`psph.numerics.neighbours.NeighborList` with radius ``2h`` over the owned rows.
    dx:
        Lattice spacing; fixes the PSE normalisation (see :mod:`psph.numerics.schemes.pse`).
    active_rows:
        Boolean mask over owned rows; rows outside it are stored empty.
    cond_limit:
        Rows whose correction matrices have a larger condition number fall back to PSE.
    surface_rows, surface_scheme:
        Boolean mask over owned rows assembled with ``surface_scheme`` instead of
        ``scheme`` (the seed computes surface rows with PSE).
    mirror:
        ``(lo, hi)`` of a box whose faces reflect for the BSH and PSE rows (insulated
        faces by mirror images; needs cell volumes), or None.
    blend:
        ``(partner scheme, theta)``: the interior rows get ``(1 - theta)`` of their scheme's
        weights plus ``theta`` of the partner's, or None (no blend). The set-up decides it
        (:func:`psph.numerics.schemes.stability.blend_for` removes growing modes).
    coupling_rule, column_set:
        ``"pairs"``: pairs of rows of different sets share one conductance, so energy is
        conserved whatever the schemes (:mod:`psph.numerics.coupling`); ``"average"``: every pair
        takes the mean of its rows' conductances once :func:`psph.numerics.coupling.average` has
        run (the set-up calls it); ``"rows"``: each row its own scheme's weights.
        ``column_set`` (int8 over the local particles: 0 interior, 1 surface, -1 not
        updated) gives the ghosts' sets; None on one rank without ghosts derives it
        from ``active_rows`` and ``surface_rows``.
    consume:
        The operator may take over ``neighbors``' arrays (the caller drops the list; at
        1.6M particles a copy is 0.26 GB a rank at the set-up's peak).
    template:
        ``(row, comm)``: the rows join the template of row ``row`` (its local index on
        the rank that owns it, None on the others) as they are assembled, and those of
        its geometry are not assembled (:func:`psph.numerics.template_rows.assemble`;
        collective); None: every row is assembled and keeps its weights (a later
        :meth:`LaplacianOperator.use_template` can match them). Not with
        ``"average"``, whose template comes after the averaging.
    """
    scheme = scheme_name(scheme)
    kernel_id(kernel)  # an unknown kernel name raises here, before anything is allocated
    radius = SUPPORT_FACTOR * h
    if abs(neighbors.radius - radius) > 1e-12 * radius:
        raise ValueError(f"neighbour radius {neighbors.radius} does not match 2h = {radius}")
    n_rows = neighbors.n_rows
    if active_rows is None:
        active_rows = np.ones(n_rows, dtype=np.bool_)
    if surface_rows is None:
        surface_rows = np.zeros(n_rows, dtype=np.bool_)
    surface_scheme = scheme_name(surface_scheme)
    partner, theta = (FALLBACK_SCHEME, 0.0) if blend is None else blend
    partner = scheme_name(partner)
    rows = np.flatnonzero(active_rows).astype(np.int64)
    require.choice("numerics", "coupling", coupling_rule, coupling.COUPLINGS)
    if column_set is None:
        if positions.shape[0] != n_rows:
            raise ValueError("column_set (the ghosts' row sets) is needed with ghosts")
        column_set = coupling.row_sets(active_rows, surface_rows)
    positions = np.ascontiguousarray(positions, dtype=np.float64)
    volume = np.ascontiguousarray(volume, dtype=np.float64)
    if template is not None and coupling_rule == "average":
        raise ValueError("the averaged conductances take the template after averaging")
    ptr, col = compact(neighbors.ptr, neighbors.col, active_rows, copy=not consume)
    op = LaplacianOperator(
        ptr=ptr, end=ptr[1:].copy(), col=col,
        val=np.zeros(col.shape[0] if template is None else 0), scheme=scheme,
        kernel=kernel, h=float(h), dx=float(dx), cond=np.full(n_rows, np.nan),
        fallback=np.zeros(n_rows, dtype=np.bool_), surface=np.array(surface_rows, dtype=np.bool_),
        surface_scheme=surface_scheme, cond_limit=float(cond_limit), mirror=mirror,
        blend=float(theta), blend_scheme=partner, coupling=coupling_rule,
        column_set=np.array(column_set, dtype=np.int8),
        vptr=None if template is None else np.full(n_rows, -1, dtype=np.int64),
    )
    if template is None:
        op._assemble(positions, volume, ptr, col, rows, op.val)
    else:
        template_rows.assemble(op, positions, volume, rows, *template, TEMPLATE_TOLERANCE)
    if coupling_rule == "average":  # the set-up averages (coupling.average, collective)
        op.own = op.val.copy()
        op.touched[rows] = True
    return op


def _blend(op, positions, volume, ptr, col, rows, w, kid, pse_scale):
    """``w = (1 - theta) w + theta w_partner`` on ``rows`` (see
    :mod:`psph.numerics.schemes.stability`). Where the partner's correction matrices are too
    ill-conditioned it falls back to PSE's weights, and the row is counted in
    ``op.blend_fallback`` (it is then linearly exact only to ``1 - theta``)."""
    theta = op.blend
    w_partner = np.zeros_like(w)
    cond = np.full(op.n_rows, np.nan)
    assemble_weights(op.blend_scheme, positions, volume, ptr, col, rows, op.h, kid, pse_scale,
                     w_partner, cond, op.mirror)
    if op.blend_scheme in CORRECTED:
        bad = rows[~(cond[rows] <= op.cond_limit)]
        if bad.size:
            assemble_weights(FALLBACK_SCHEME, positions, volume, ptr, col, bad, op.h, kid,
                             pse_scale, w_partner, cond, op.mirror)
            op.blend_fallback[bad] = True
    used = np.zeros(w.shape[0], dtype=np.bool_)
    used[row_slots(ptr, rows)] = True
    w[used] = (1.0 - theta) * w[used] + theta * w_partner[used]


