"""Rightmost eigenvalues of assembled operators (ARPACK), for the growing-mode analyses
of ``studies/hard_spectra.py`` and ``tests/test_hard_spectra.py``.

An operator ``L`` grows a mode whatever the time step when an eigenvalue has a positive
real part; :func:`rightmost` gives the largest real part relative to the spectral
radius, so round-off sits near 1e-12 and a real growing mode well above 1e-8.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse.linalg import ArpackNoConvergence, eigs

from psph.cases.gaussian_pulse import assemble


def spectral_radius(matrix) -> float:
    """``max |lambda|`` (ARPACK, "LM")."""
    return float(np.abs(eigs(matrix, k=2, which="LM", return_eigenvectors=False,
                             tol=1e-6)).max())


def rightmost(matrix, tol=1e-9, partial=False, vectors=False):
    """The largest real part of an eigenvalue of ``matrix`` over its spectral radius.

    No convergence raises ``ArpackNoConvergence`` (a test must not pass on a partial
    answer) unless ``partial``, which takes what converged. With ``vectors``, returns
    ``(ratio, eigenvector of that eigenvalue)``.
    """
    rho = spectral_radius(matrix)
    try:
        if vectors:
            values, modes = eigs(matrix, k=3, which="LR", tol=tol, maxiter=50000)
        else:
            values = eigs(matrix, k=3, which="LR", tol=tol, maxiter=50000,
                          return_eigenvectors=False)
    except ArpackNoConvergence as exc:
        if not partial:
            raise
        values, modes = exc.eigenvalues, exc.eigenvectors
    top = int(np.argmax(values.real))
    ratio = float(values.real[top]) / rho
    return (ratio, modes[:, top]) if vectors else ratio


def pulse_matrix(config, comm):
    """The Gaussian-pulse operator of ``config``, as its case assembles it, restricted to
    the updated rows (the fixed layer is a Dirichlet boundary): ``(matrix, rows,
    particles, operator)`` on one rank."""
    particles, _, op = assemble(config, comm)
    keep = np.flatnonzero(~particles.on_face[: particles.n_owned])
    return op.matrix()[keep][:, keep], keep, particles, op


def held_operators(scheme, kernel, h_over_dx, n=(9, 9, 12)):
    """``(even, odd)``: the free rows' operator with the mirror's even images, and with
    the held top face's odd images (dense)."""
    from psph.numerics import face_images
    from psph.numerics.lattice import Lattice
    from psph.numerics.neighbours import build_neighbor_list
    from psph.numerics.operator import assemble_operator
    from psph.numerics.schemes.stability import blend_for

    lattice = Lattice((0.0, 0.0, 0.0), tuple(float(k - 1) for k in n), 1.0)
    pos, gid, _ = lattice.generate()
    h = h_over_dx
    nl = build_neighbor_list(pos, len(pos), 2.0 * h, gid, lattice)
    vol = lattice.cell_volumes(gid)
    op = assemble_operator(pos, vol, nl, scheme, kernel, h, 1.0,
                           mirror=(lattice.lo, lattice.hi), blend=blend_for(scheme, kernel, h,
                                                                           "lattice"))
    matrix = op.matrix().toarray()[:, : len(pos)]
    free = np.flatnonzero(pos[:, 2] < lattice.hi[2] - 1e-9)
    i, j, w, _, _ = face_images.explicit_images(pos, vol, len(pos), op, lattice.lo,
                                                lattice.hi, axis=2, side=1)
    odd = matrix.copy()
    np.add.at(odd, (i, j), -2.0 * w)
    return matrix[np.ix_(free, free)], odd[np.ix_(free, free)]


def rightmost_dense(matrix) -> float:
    """The largest real part of an eigenvalue over the spectral radius (every eigenvalue)."""
    values = np.linalg.eigvals(matrix)
    return float(values.real.max() / np.abs(values).max())
