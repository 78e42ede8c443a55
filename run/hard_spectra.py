"""Rightmost eigenvalues of the assembled operators on the hard clouds, and where their
modes live.

    .venv/bin/python run/hard_spectra.py [--half-width 1.5] [--jitter 0.25]

The Gaussian-pulse cloud (dx = 0.25 on [-a, a]^3, the outer layer held fixed, so the
rows next to it have one-sided supports), jittered by +-0.25 dx, for every scheme,
kernel and h/dx in {1, 1.25, 1.5}. For each operator (restricted to the updated rows:
the fixed layer is a Dirichlet boundary) it prints the spectral radius (ARPACK, "LM"),
the largest real part of any eigenvalue relative to it ("LR"; a positive value is a
mode that grows whatever the time step), and for a growing mode where its largest
components sit: the median distance of its 10 largest entries from the box face, in dx.
"""

from __future__ import annotations

import argparse

import numpy as np
from scipy.sparse.linalg import ArpackNoConvergence, eigs

from psph.lattice import Lattice
from psph.neighbors import build_neighbor_list
from psph.operator import assemble_operator
from psph.schemes import SCHEMES

DX = 0.25


def analyse(scheme, kernel, h_over_dx, half_width, jitter):
    lattice = Lattice((-half_width,) * 3, (half_width,) * 3, DX, jitter=jitter, seed=12345)
    pos, gid, face = lattice.generate()
    h = h_over_dx * DX
    nl = build_neighbor_list(pos, len(pos), 2 * h, gid)
    op = assemble_operator(pos, np.full(len(pos), DX**3), nl, scheme, kernel, h, DX,
                           active_rows=~face)
    keep = np.flatnonzero(~face)
    a = op.matrix()[keep][:, keep]  # the fixed layer is a Dirichlet boundary
    rho = float(np.abs(eigs(a, k=2, which="LM", return_eigenvectors=False, tol=1e-6)).max())
    try:
        values, vectors = eigs(a, k=3, which="LR", tol=1e-8, maxiter=50000)
    except ArpackNoConvergence as exc:
        values, vectors = exc.eigenvalues, exc.eigenvectors
    top = int(np.argmax(values.real))
    where = None
    if values.real[top] > 1e-8 * rho:
        mode = np.abs(vectors[:, top])
        biggest = keep[np.argsort(mode)[-10:]]
        depth = (half_width - np.abs(pos[biggest]).max(axis=1)) / DX
        where = float(np.median(depth))
    return rho, float(values.real[top]) / rho, where, int(op.fallback.sum())


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--half-width", type=float, default=1.5)
    p.add_argument("--jitter", type=float, default=0.25)
    args = p.parse_args()
    print(f"cloud [-{args.half_width}, {args.half_width}]^3, dx = {DX}, jitter "
          f"+-{args.jitter} dx, outer layer fixed")
    print("| kernel | h/dx | scheme | spectral radius | max Re(lambda) / radius | "
          "growing mode: depth of its 10 largest entries (dx) | fallback rows |")
    print("|---|---|---|---|---|---|---|")
    for kernel in ("cubic_spline", "wendland_quintic"):
        for h_over_dx in (1.0, 1.25, 1.5):
            for scheme in SCHEMES:
                rho, right, where, fallback = analyse(scheme, kernel, h_over_dx,
                                                      args.half_width, args.jitter)
                depth = "-" if where is None else f"{where:.2f}"
                print(f"| {kernel} | {h_over_dx} | {scheme} | {rho:.4g} | {right:+.2e} | "
                      f"{depth} | {fallback} |", flush=True)


if __name__ == "__main__":
    main()
