"""Growing modes of the odd images at a held face (issue 22): every scheme and kernel.

    .venv/bin/python studies/held_spectra.py      # about a minute

A box of 9 x 9 x 12 nodes with mirror walls, its top layer held: the operator over the
free rows, with the even images the mirror folds in, and with the held face's odd images
(``2 w_ij'`` taken off column ``j`` of each row near the face,
:func:`psph.numerics.face_images.explicit_images`; the affine part does not enter the
spectrum). Each scheme in every row, with its shipped stabilising blend, both kernels, h = 1.25 and
1.5 dx; every eigenvalue (dense: 891 free rows). Writes ``docs/results/held_spectra.csv``:
the largest real part over the spectral radius, even and odd.

And a long run of each odd operator: the box at 1 over a face held at 0 (the deviation
from the held value: the images' affine part is then 0), Euler at 0.9 of its stable step
(the least ``-2 Re(lambda) / |lambda|^2`` over the eigenvalues), to five
diffusion times of the box's depth (``5 L^2 / alpha``, hundreds of steps): the largest
``|theta|`` over the run (1 at the start: no growth) and at the end (the slowest mode's
decay, ``exp(-(pi / 2L)^2 t)`` = 5e-6 in the continuum).
"""

from __future__ import annotations

import argparse
import csv
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]
KERNELS = ("cubic_spline", "wendland_quintic")
H = (1.25, 1.5)


DEPTH = 11.0  # the box's depth below the held face, in spacings (12 layers)


def long_run(matrix, diffusion_times=5.0) -> dict:
    """Euler on ``theta' = A theta`` from 1 at 0.9 of the stable step to
    ``diffusion_times`` ``L^2 / alpha`` (``alpha = 1`` in lattice units)."""
    import numpy as np

    values = np.linalg.eigvals(matrix)
    dt = 0.9 * float(np.min(-2.0 * values.real / np.abs(values) ** 2))  # |1 + dt lam| < 1
    steps = int(np.ceil(diffusion_times * DEPTH**2 / dt))
    theta = np.ones(matrix.shape[0])
    largest = 1.0
    for _ in range(steps):
        theta = theta + dt * (matrix @ theta)
        largest = max(largest, float(np.abs(theta).max()))
    return {"long_steps": steps, "long_max": largest, "long_end": float(np.abs(theta).max())}


def main():
    from psph.numerics.schemes import SCHEMES
    from psph.studies.spectra import held_operators, rightmost_dense

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--csv", default=str(ROOT / "docs/results/held_spectra.csv"))
    args = p.parse_args()
    rows = []
    for kernel in KERNELS:
        for h in H:
            for scheme in SCHEMES:
                even, odd = held_operators(scheme, kernel, h)
                rows.append({"kernel": kernel, "h_over_dx": h, "scheme": scheme,
                             "even_max_re": rightmost_dense(even), "odd_max_re": rightmost_dense(odd),
                             **long_run(odd)})
                r = rows[-1]
                print(f"{kernel:17s} {h:5.2f} {scheme:6s} even {r['even_max_re']:+.2e} "
                      f"odd {r['odd_max_re']:+.2e} long run: {r['long_steps']} steps, max "
                      f"{r['long_max']:.6f}, end {r['long_end']:.2e}", flush=True)
    with open(args.csv, "w", newline="") as f:
        out = csv.DictWriter(f, fieldnames=list(rows[0]))
        out.writeheader()
        out.writerows(rows)


if __name__ == "__main__":
    main()
