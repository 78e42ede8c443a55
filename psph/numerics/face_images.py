"""Images that carry a prescribed flux across a mirrored face (``physics-next.md`` section 6).

A mirrored face reflects each neighbour ``j`` of a row into an image ``j'`` that carries
``T_j``: that is an insulated face. A flux ``q`` into the body through the face is the
boundary condition ``-k dT/dn = q``; the image that carries it is the linear
continuation of the exact boundary gradient, ``T_j' = T_j + 2 d_j q / k``, with ``d_j``
the depth of ``j`` under the face. Row ``i``'s Laplacian then gains, over the even
images its operator already folds into its columns,

    ``k lap_i += sum_j' w_ij' 2 d_j q_c(j)``

(``w_ij'`` the weight row ``i``'s scheme gives the image point ``j'``; ``c(j)`` the face
particle of ``j``'s lattice column, at the foot of ``j``'s perpendicular on the face,
whose flux the image carries). The operator itself does not change (the flux is
prescribed: an affine term), so neither does its spectrum; only where the power goes.

The power that face particle ``c`` takes in, ``P_c = q_c A_c``, is therefore spread over
the rows near the face in the shares

    ``D_ic = V_i g_ic / sum_i V_i g_ic``,  ``g_ic = sum_{j in column c} w_ij' 2 d_j``,

normalised so that the rows take exactly ``P_c`` (the ledger closes to round-off, not to
the scheme's error). On the regular lattice, with one scheme exact for quadratics in
every row near the face, the normalisation is 1 to round-off and the images reproduce a
field quadratic in depth exactly up to the face; with FMFS inside and PSE on the surface
rows (the cross pairs coupled, which the images follow: an image takes its source's
set) it is 0.924, the coupling's own inconsistency in the rows next to the surface set
(an even quadratic gets 1.076 and 0.924 of its Laplacian there), and the surface
temperature is still second order (``psph verify``).

The weights ``w_ij'`` are each row's own scheme's: the rows near the face are assembled
once more over the cloud with the images made explicit (the face not mirrored, the face
particles' volumes doubled, since a face particle's image is itself), and the weights of
the image points read off. A row's support stays inside ``2h`` of the face particles
whose images it sees, so a column's shares are all within ``2h`` of its face particle:
:meth:`FaceSpread.intact` says whether they are all still there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from psph.numerics.kernels import SUPPORT_FACTOR
from psph.numerics.neighbours import PAIR_MARGIN, NeighborList

FACE_TOLERANCE = 1e-9
"""A particle within this many ``dx`` of the face is on it."""


@dataclass
class FaceSpread:
    """The shares of a mirrored face's flux over the rows near it (one rank)."""

    rows: np.ndarray  # int64: owned row i of each share
    cols: np.ndarray  # int64: local index (owned or ghost) of the face particle c
    share: np.ndarray  # D_ic: c's power that row i takes (over every rank, they sum to 1)
    gain: np.ndarray  # g_ic = sum_{j in column c} w_ij' 2 d_j (1/m): lap_i += g_ic q_c / k
    face: np.ndarray  # bool over owned: a face particle whose power is spread
    watch_ptr: np.ndarray  # CSR over owned particles: the local particles ...
    watch_col: np.ndarray  # ... within 2h of each face particle (its shares' rows)
    scale: np.ndarray  # over owned face particles: sum_i V_i g_ic / A_c (1 if exact)

    def intact(self, alive) -> np.ndarray:
        """Bool over owned: face particles whose shares' rows are all alive (``alive``
        over the local particles, ghosts current)."""
        dead = np.zeros(self.watch_ptr.shape[0] - 1, dtype=np.bool_)
        lost = ~alive[self.watch_col]
        if lost.any():
            owner = np.repeat(np.arange(dead.shape[0]), np.diff(self.watch_ptr))
            dead[owner[lost]] = True
        return self.face & ~dead & alive[: dead.shape[0]]

    def deposit(self, power, n_owned) -> np.ndarray:
        """The power (W) each owned row takes of ``power`` (over the local particles,
        ghosts current: the spread face particles' power, 0 elsewhere)."""
        return np.bincount(self.rows, weights=self.share * power[self.cols],
                           minlength=n_owned)


def explicit_images(positions, volume, n_owned, op, lo, hi, axis=2, side=1, active=None):
    """The weights each owned row near the face ``x_axis = hi[axis]`` (``side = 1``) or
    ``lo[axis]`` (``side = -1``) of the mirrored box ``[lo, hi]`` gives the images in that
    face: ``(rows, sources, weights, depth, on_face)``, a row per image point (``sources``
    the local index of the particle imaged), ``depth`` and ``on_face`` over the local
    particles. ``op`` is the assembled operator: its schemes, kernel, blend, fallback and
    surface rows are reassembled over the cloud with these images explicit (local)."""
    positions = np.ascontiguousarray(positions, dtype=np.float64)
    radius = SUPPORT_FACTOR * op.h
    face_at = hi[axis] if side > 0 else lo[axis]
    depth = side * (face_at - positions[:, axis])
    on_face = np.abs(depth) < FACE_TOLERANCE * op.dx
    sources = np.flatnonzero(~on_face & (depth < radius))
    rows = depth[:n_owned] < radius
    if active is not None:
        rows &= active
    images = positions[sources].copy()
    images[:, axis] = 2.0 * face_at - images[:, axis]
    box = [np.array(lo, dtype=np.float64), np.array(hi, dtype=np.float64)]
    box[side > 0][axis] = np.inf if side > 0 else -np.inf  # the face's images are explicit
    # a face particle's image is itself: its doubled volume stands for it
    vol = np.where(on_face, 2.0 * volume, volume)
    i, j, w = image_weights(positions, vol, n_owned, op, images, sources, rows, tuple(box))
    return i, j, w, depth, on_face


def image_weights(positions, volume, n_owned, op, images, sources, rows, mirror=None):
    """``(rows, sources, weights)``: the weight each owned row in ``rows`` (bool) gives each
    image point (``images[k]`` of the local particle ``sources[k]``, with its volume), its
    scheme reassembled over the local particles and the images (``mirror``: the faces that
    still reflect, or None)."""
    from psph.numerics.operator import assemble_operator

    n_local = positions.shape[0]
    cloud = np.concatenate([positions, images])
    vol = np.concatenate([volume, volume[sources]])
    neighbors = _neighbours(cloud, n_owned, np.flatnonzero(rows), SUPPORT_FACTOR * op.h)
    blend = (op.blend_scheme, op.blend) if op.blend > 0.0 else None
    # the cross pairs of rows of two sets share the pair scheme's weight (coupling "pairs"):
    # an image point takes its source's set, so a row weighs it as the operator weighs the
    # source (the averaged conductances are the rows' own weights near the face)
    pairs = op.coupling == "pairs" and op.column_set is not None
    sets = (np.concatenate([op.column_set[:n_local], op.column_set[sources]]) if pairs
            else np.zeros(cloud.shape[0], dtype=np.int8))
    explicit = assemble_operator(
        cloud, vol, neighbors, op.scheme, op.kernel, op.h, op.dx, active_rows=rows,
        cond_limit=op.cond_limit, surface_rows=op.surface, surface_scheme=op.surface_scheme,
        mirror=mirror, blend=blend, coupling_rule="pairs" if pairs else "rows",
        column_set=sets)
    slots, row_of = explicit.entries()
    w = explicit.weights()[slots]
    col = explicit.col[slots].astype(np.int64)
    image = col >= n_local
    return row_of[image].astype(np.int64), sources[col[image] - n_local], w[image]


def build(positions, volume, n_owned, op, halo, lo, hi, area, active=None, axis=2) -> FaceSpread:
    """The spread of the face ``x_axis = hi[axis]`` of the mirrored box ``[lo, hi]``
    (collective): ``op`` is the assembled operator, ``area`` the face area of each owned
    face particle (m^2; the normalisation's reference, reported as
    :attr:`FaceSpread.scale`)."""
    positions = np.ascontiguousarray(positions, dtype=np.float64)
    n_local = positions.shape[0]
    radius = SUPPORT_FACTOR * op.h
    row, source, w, depth, on_face = explicit_images(positions, volume, n_owned, op, lo, hi,
                                                     axis, 1, active)
    top = _column_tops(positions, on_face, op.dx, lo, axis)
    face_of = top(positions[source])
    keep = face_of >= 0
    i = row[keep]
    c = face_of[keep]
    g = w[keep] * 2.0 * depth[source][keep]
    key, inverse = np.unique(i * n_local + c, return_inverse=True)
    g = np.bincount(inverse, weights=g)
    i, c = key // n_local, key % n_local
    heat = np.bincount(c, weights=volume[i] * g, minlength=n_local)
    halo.accumulate(heat)  # the owners' totals over every rank's rows
    halo.update(heat)
    face = on_face[:n_owned] & (heat[:n_owned] > 0.0)
    share = np.where(heat[c] > 0.0, volume[i] * g / np.where(heat[c] > 0.0, heat[c], 1.0), 0.0)
    watch_ptr, watch_col = _watch(positions, n_owned, face, radius)
    scale = np.ones(n_owned)
    scale[face] = heat[:n_owned][face] / area[face]
    return FaceSpread(rows=i, cols=c, share=share, gain=g, face=face, watch_ptr=watch_ptr,
                      watch_col=watch_col, scale=scale)


def _neighbours(cloud, n_rows, rows, radius) -> NeighborList:
    """Neighbour lists of ``rows`` (the others empty) over ``cloud``, pairs closer than the
    search's own cut (:data:`psph.numerics.neighbours.PAIR_MARGIN`)."""
    tree = cKDTree(cloud)
    found = tree.query_ball_point(cloud[rows], radius * (1.0 - PAIR_MARGIN))
    lists = [np.sort(np.asarray([j for j in f if j != r], dtype=np.int64))
             for r, f in zip(rows, found)]
    counts = np.zeros(n_rows, dtype=np.int64)
    counts[rows] = [len(x) for x in lists]
    ptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    col = (np.concatenate(lists) if lists else np.zeros(0, np.int64)).astype(np.int32)
    return NeighborList(ptr, col, float(radius))


def _column_tops(positions, on_face, dx, lo, axis):
    """``top(points)``: the local face particle over each point's lattice column (-1: none
    here)."""
    across = [a for a in range(3) if a != axis]
    cells = np.rint((positions[:, across] - np.asarray(lo)[across]) / dx).astype(np.int64)
    first = cells.min(axis=0)
    shape = cells.max(axis=0) - first + 1
    grid = np.full(int(np.prod(shape)), -1, dtype=np.int64)
    face = np.flatnonzero(on_face)
    rel = cells[face] - first
    grid[rel[:, 0] + shape[0] * rel[:, 1]] = face

    def top(points):
        rel = np.rint((points[:, across] - np.asarray(lo)[across]) / dx).astype(np.int64) - first
        inside = np.all((rel >= 0) & (rel < shape), axis=1)
        out = np.full(points.shape[0], -1, dtype=np.int64)
        out[inside] = grid[rel[inside, 0] + shape[0] * rel[inside, 1]]
        return out

    return top


def _watch(positions, n_owned, face, radius):
    """CSR over the owned particles: for each spread face particle, itself and the local
    particles within ``radius`` of it (empty for the others)."""
    owned_face = np.flatnonzero(face)
    tree = cKDTree(positions)
    found = tree.query_ball_point(positions[owned_face], radius) if owned_face.size else []
    counts = np.zeros(n_owned, dtype=np.int64)
    counts[owned_face] = [len(f) for f in found]
    ptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    col = (np.concatenate([np.asarray(f, np.int64) for f in found]) if len(found)
           else np.zeros(0, np.int64))
    return ptr, col
