"""Operator speed: one Laplacian application against the machine's memory bandwidth.

The case of the issue: FMFS weights, Wendland quintic, h = 1.5 dx, on the 203k lattice
(41 x 81 x 61, the seed's laser sheet at dx = 2.5 um). In the same run every rank also
measures a STREAM-like triad ``a = b + s c``, at the same time as the other ranks, so
the two figures share the machine's state.

Bytes moved per application (the model behind "effective GB/s"): 8 (value) + 4 (column)
per nonzero, 8 per row pointer, 8 per row written, and the field read once, 8 per local
particle. The triad counts 24 bytes per element (STREAM's convention). The product is
then timed again with template rows (``LaplacianOperator.use_template``, as the laser
case runs it), where a bulk row streams only its column indices, or, a stencil row
(``psph.numerics.stencil_rows``: at fixed index offsets), is swept without them.

    source run/env.sh
    .venv/bin/python benchmarks/bench_operator.py            # 1 rank
    mpirun -n 2 .venv/bin/python benchmarks/bench_operator.py

Appends its figures, with the machine's CPU model, to ``docs/results/bench_operator.csv``
(the docs builder (``python -m psph.studies.pages``) puts the latest in ``docs/performance.md``).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from numba import njit

from psph.numerics.kernels import SUPPORT_FACTOR
from psph.numerics.lattice import Lattice, centre_row
from psph.numerics.neighbours import build_neighbor_list
from psph.numerics.operator import assemble_operator, share_template
from psph.parallel import distribute_lattice, world
from psph.studies.results import append_rows, machine

CSV = Path(__file__).resolve().parent.parent / "docs" / "results" / "bench_operator.csv"
FIELDS = ["date", "cpu", "ranks", "scheme", "kernel", "h_over_dx", "particles", "nnz",
          "nnz_per_row", "neighbors_s", "weights_s", "apply_ms", "gnnz_per_s",
          "effective_gbs", "triad_gbs", "ratio", "template_rows", "template_ms",
          "template_speedup", "halo_ms", "repeats"]


@njit(cache=True)
def triad(a, b, c, s):
    for i in range(a.shape[0]):
        a[i] = b[i] + s * c[i]


def timed(comm, f, repeats):
    """Median over ``repeats`` of the slowest rank's time for ``f()``, ranks in step."""
    times = []
    for _ in range(repeats):
        comm.barrier()
        t = time.perf_counter()
        f()
        times.append(comm.max(time.perf_counter() - t))
    return float(np.median(times))


def setup(lattice, comm, args, h, dx):
    particles, halo, _ = distribute_lattice(lattice, comm, 1, SUPPORT_FACTOR * h)
    comm.barrier()
    t0 = time.perf_counter()
    neighbors = build_neighbor_list(particles.positions, particles.n_owned, SUPPORT_FACTOR * h,
                                    particles.gid, lattice)
    t1 = time.perf_counter()
    op = assemble_operator(particles.positions, particles.volume, neighbors, args.scheme,
                           args.kernel, h, dx,  # every row, the ghosts' too, is interior
                           column_set=np.zeros(particles.n_local, dtype=np.int8))
    t2 = time.perf_counter()
    return particles, halo, op, comm.max(t1 - t0), comm.max(t2 - t1)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scheme", default="FMFS")
    p.add_argument("--kernel", default="wendland_quintic")
    p.add_argument("--h-over-dx", type=float, default=1.5)
    p.add_argument("--repeats", type=int, default=50)
    p.add_argument("--triad-mib", type=float, default=256.0, help="size of each triad array")
    args = p.parse_args()
    comm = world()
    dx = 2.5e-6
    lattice = Lattice((0, 0, 0), (100e-6, 200e-6, 150e-6), dx)
    h = args.h_over_dx * dx
    # warm the JIT (load from the on-disk cache or compile) on a tiny lattice first
    tiny = Lattice((0, 0, 0), (5 * dx, 5 * dx, 5 * dx), dx)
    setup(tiny, comm, args, h, dx)
    particles, halo, op, t_neighbors, t_weights = setup(lattice, comm, args, h, dx)
    field = np.random.default_rng(comm.rank).random(particles.n_local)
    out = np.zeros(particles.n_owned)
    op.apply(field, out)  # warm-up (and JIT load)
    t_apply = timed(comm, lambda: op.apply(field, out), args.repeats)
    t_halo = timed(comm, lambda: halo.update(field), args.repeats)
    n_owned = particles.n_owned
    regular = share_template(op, centre_row(lattice.indices(particles.gid[:n_owned]),
                                            lattice.counts), comm)
    t_template = timed(comm, lambda: op.apply(field, out), args.repeats)

    n = int(args.triad_mib * 2**20 / 8)
    a, b, c = np.zeros(n), np.random.random(n), np.random.random(n)
    triad(a, b, c, 3.0)
    t_triad = timed(comm, lambda: triad(a, b, c, 3.0), 10)

    nnz = comm.sum(op.nnz)
    bytes_op = comm.sum(12 * op.nnz + 16 * op.n_rows + 8 + 8 * particles.n_local)
    spmv_gbs = bytes_op / t_apply / 1e9
    triad_gbs = comm.sum(24 * n) / t_triad / 1e9
    if comm.is_root:
        print(f"operator: {args.scheme} {args.kernel} h={args.h_over_dx}dx on "
              f"{lattice.size} particles, {comm.size} rank(s), nnz {nnz} "
              f"({nnz / lattice.size:.1f} per row)")
        print(f"  setup after JIT: neighbour lists {t_neighbors:.2f} s, weights {t_weights:.2f} s")
        print(f"  one application: {t_apply * 1e3:.2f} ms (median of {args.repeats}), "
              f"{nnz / t_apply / 1e9:.3f} G nonzeros/s, effective {spmv_gbs:.2f} GB/s")
        print(f"  with template rows ({regular} of {lattice.size} rows share the centre "
              f"row's weights): {t_template * 1e3:.2f} ms, {nnz / t_template / 1e9:.3f} "
              f"G nonzeros/s, {t_apply / t_template:.2f}x faster")
        print(f"  halo exchange:   {t_halo * 1e3:.3f} ms")
        print(f"  triad bandwidth: {triad_gbs:.2f} GB/s ({comm.size} rank(s) at once)")
        print(f"  ratio operator / triad: {spmv_gbs / triad_gbs:.3f}")
        append_rows(CSV, FIELDS, [{
            **machine(), "ranks": comm.size, "scheme": args.scheme, "kernel": args.kernel,
            "h_over_dx": args.h_over_dx, "particles": lattice.size, "nnz": nnz,
            "nnz_per_row": round(nnz / lattice.size, 2), "neighbors_s": round(t_neighbors, 3),
            "weights_s": round(t_weights, 3), "apply_ms": round(t_apply * 1e3, 3),
            "gnnz_per_s": round(nnz / t_apply / 1e9, 3), "effective_gbs": round(spmv_gbs, 2),
            "triad_gbs": round(triad_gbs, 2), "ratio": round(spmv_gbs / triad_gbs, 3),
            "template_rows": regular, "template_ms": round(t_template * 1e3, 3),
            "template_speedup": round(t_apply / t_template, 3),
            "halo_ms": round(t_halo * 1e3, 4), "repeats": args.repeats}])


if __name__ == "__main__":
    main()
