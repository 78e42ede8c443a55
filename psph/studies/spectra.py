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
