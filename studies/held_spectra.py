"""Growing modes of the odd images at a held face (issue 22): every scheme and kernel.

    .venv/bin/python studies/held_spectra.py      # about a minute

A box of 9 x 9 x 12 nodes with mirror walls, its top layer held: the operator over the
free rows, with the even images the mirror folds in, and with the held face's odd images
(``2 w_ij'`` taken off column ``j`` of each row near the face,
:func:`psph.numerics.face_images.explicit_images`; the affine part does not enter the
spectrum). Each scheme in every row, with its shipped stabilising blend, both kernels, h = 1.25 and
1.5 dx; every eigenvalue (dense: 891 free rows). Writes ``docs/results/held_spectra.csv``:
the largest real part over the spectral radius, even and odd.
"""

from __future__ import annotations

import argparse
import csv
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]
KERNELS = ("cubic_spline", "wendland_quintic")
H = (1.25, 1.5)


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
                             "even_max_re": rightmost_dense(even), "odd_max_re": rightmost_dense(odd)})
                r = rows[-1]
                print(f"{kernel:17s} {h:5.2f} {scheme:6s} even {r['even_max_re']:+.2e} "
                      f"odd {r['odd_max_re']:+.2e}", flush=True)
    with open(args.csv, "w", newline="") as f:
        out = csv.DictWriter(f, fieldnames=list(rows[0]))
        out.writeheader()
        out.writerows(rows)


if __name__ == "__main__":
    main()
