"""Rightmost eigenvalues of the assembled operators on the hard clouds, with and
without psph's treatments, and where the growing modes live.

    .venv/bin/python studies/hard_spectra.py [--half-width 1.5] [--jitter-seed 12345]

The Gaussian-pulse cloud (dx = 0.25 on [-a, a]^3, jittered by +-0.25 dx, the outer layer
held fixed, so the rows next to it have one-sided supports), for every scheme, kernel
and h/dx in {1, 1.25, 1.5}, assembled as the case assembles it
(:func:`psph.cases.gaussian_pulse.assemble`) twice: *raw* (``boundary_rows = "scheme"``,
``stabilise = false``) and *shipped* (the defaults: PSE on the one-sided rows of RKPM,
CSPM and ICSPM; the FMFS blend on jittered clouds). For each operator, restricted to
the updated rows (the fixed layer is a Dirichlet boundary), it prints the spectral
radius (ARPACK, "LM"), the largest real part of any eigenvalue relative to it ("LR"; a
positive value is a mode that grows whatever the time step), and for a raw growing
mode where its largest components sit: the median distance of its 10 largest entries
from the box face, in dx. ``--half-width 5`` is the benchmark's own cloud (68,921
particles, about 3 s an operator). ``--csv FILE`` also writes every operator's figures;
``docs/results/hard_spectra.csv`` (the table of ``docs/numerics.md``, through the docs
builder) is ``--half-width 5 --csv docs/results/hard_spectra.csv``.
"""

from __future__ import annotations

import argparse

import numpy as np

from psph.config.pulse import GaussianPulse
from psph.parallel import world
from psph.numerics.schemes import SCHEMES
from psph.studies.results import write_rows
from psph.studies.spectra import pulse_matrix, rightmost, spectral_radius

FIELDS = ["kernel", "h_over_dx", "scheme", "raw_max_re", "raw_depth_dx", "shipped_max_re",
          "one_sided_rows", "blend", "blend_scheme"]

SELF = world().split(world().rank)


def analyse(scheme, kernel, h_over_dx, half_width, seed, treated):
    cfg = GaussianPulse.of(scheme=scheme, kernel=kernel, h_over_dx=h_over_dx, dx=0.25,
                           half_width=half_width, seed=seed,
                           boundary_rows="PSE" if treated else "scheme", stabilise=treated)
    a, keep, particles, op = pulse_matrix(cfg, SELF)
    rho = spectral_radius(a)
    ratio, mode = rightmost(a, tol=1e-8, partial=True, vectors=True)
    where = None
    if ratio > 1e-8:
        biggest = keep[np.argsort(np.abs(mode))[-10:]]
        depth = (half_width - np.abs(particles.positions[biggest]).max(axis=1)) / cfg.lattice.dx
        where = float(np.median(depth))
    return rho, ratio, where, op


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--half-width", type=float, default=1.5)
    p.add_argument("--jitter-seed", type=int, default=12345)
    p.add_argument("--csv", help="write every operator's figures to this CSV")
    args = p.parse_args()
    print(f"cloud [-{args.half_width}, {args.half_width}]^3, dx = 0.25, jitter +-0.25 dx "
          f"(seed {args.jitter_seed}), outer layer fixed")
    print("| kernel | h/dx | scheme | raw: max Re(lambda) / radius | raw: depth of the mode (dx) "
          "| shipped: max Re(lambda) / radius | shipped treatment |")
    print("|---|---|---|---|---|---|---|")
    rows = []
    for kernel in ("cubic_spline", "wendland_quintic"):
        for h_over_dx in (1.0, 1.25, 1.5):
            for scheme in SCHEMES:
                _, raw, where, _ = analyse(scheme, kernel, h_over_dx, args.half_width,
                                           args.jitter_seed, treated=False)
                _, fixed, _, op = analyse(scheme, kernel, h_over_dx, args.half_width,
                                          args.jitter_seed, treated=True)
                what = []
                if op.surface.any():
                    what.append(f"PSE on {int(op.surface.sum())} one-sided rows")
                if op.blend:
                    what.append(f"{op.blend:g} {op.blend_scheme}")
                depth = "-" if where is None else f"{where:.2f}"
                print(f"| {kernel} | {h_over_dx} | {scheme} | {raw:+.2e} | {depth} | "
                      f"{fixed:+.2e} | {', '.join(what) or 'none'} |", flush=True)
                rows.append({"kernel": kernel, "h_over_dx": h_over_dx, "scheme": scheme,
                             "raw_max_re": raw, "raw_depth_dx": "" if where is None else where,
                             "shipped_max_re": fixed,
                             "one_sided_rows": int(op.surface.sum()) if op.surface.any() else 0,
                             "blend": op.blend or 0, "blend_scheme": op.blend_scheme
                             if op.blend else ""})
    if args.csv:
        write_rows(args.csv, FIELDS, rows)


if __name__ == "__main__":
    main()
