"""The conduction of one step of a laser scene against its memory traffic at the triad
bandwidth, measured in the same run (issue 13 section 3).

The scene is set up as it runs (``psph.prepare``: template rows, the pair coupling, the
halo); then, with every rank in step, the conduction of one step (the halo exchange and
one operator product, what the run's ``conduction`` timer holds for Euler) is timed,
median over ``--repeats``, and so is a STREAM-like triad ``a = b + s c`` on every rank at
once. The traffic the product needs at the least, per rank:

- nothing a nonzero of a stencil row (``psph.numerics.stencil_rows``: a template row swept at
  fixed index offsets), 4 bytes (the column) a nonzero of another template row, whose
  weights stay in cache, and 12 (column and weight) a nonzero of any other row;
- 8 (the result) a row, and 8 + 8 + 8 (its index, start and stop in the packed copy of
  those rows' columns) and 1 (template flag) more a row that is not a stencil row;
- 8 a local particle (the field, read once);
- the halo: 8 a ghost, sent and received.

The bound is that traffic over the triad bandwidth (24 bytes an element, STREAM's
convention); the ratio ``time / bound`` is at least about 1 for a product limited by
memory traffic. The sweep of the stencil rows and the CSR product of the other rows are
also timed apart (``sweep_ms``, ``rows_ms``), and ``csr_bound_ms`` is the bound of the
traffic that the same rows need without the sweep (every template row's columns read:
the least traffic before the stencil rows).

What the product costs without waiting for memory (``floor_ms``) is measured too: the same
kernels, on the same rows, over windows small enough to stay in each core's L2 cache
(:data:`SWEEP_WINDOW` rows of the sweep, :data:`ROWS_WINDOW` of the other rows, at three
places each), called again and again (the least of five times of 40 calls); their time a
row (sweep) and a nonzero (the other rows), over every row of the rank, is the time the
product takes where every byte is already in cache. Where it is close to the conduction and above the bound, the product is
limited by its instructions, not by its memory traffic.

    source run/env.sh
    mpirun -n 2 .venv/bin/python benchmarks/bench_conduction.py [--scene laser_1600k]

Appends to ``docs/results/bench_conduction.csv`` (the docs builder (``python -m psph.studies.pages``)).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import psph
from psph.parallel import world
from bench_operator import timed, triad  # benchmarks/, this script's own folder
from psph.studies.results import append_rows, machine
from psph.numerics.csr import product
from psph.numerics.stencil_rows import sweep

SWEEP_WINDOW = 1024
"""Rows of the sweep timed in cache (the field it reads: about 37 lattice lines of them)."""

ROWS_WINDOW = 256
"""Other rows timed in cache (about 20 000 nonzeros: 240 KB of columns and weights)."""

CSV = Path(__file__).resolve().parent.parent / "docs" / "results" / "bench_conduction.csv"
FIELDS = ["date", "cpu", "scene", "ranks", "particles", "nnz", "template_nnz",
          "traffic_mb", "conduction_ms", "triad_gbs", "bound_ms", "ratio", "repeats", "stencil_nnz",
          "sweep_ms", "rows_ms", "csr_bound_ms", "floor_ms", "floor_sweep_ms",
          "floor_rows_ms"]


def traffic(op, particles, halo, swept=None) -> int:
    """The least bytes one product and halo exchange of this rank move (``swept``: the
    stencil rows, by default the operator's; none: every row by its columns)."""
    lengths = op.end - op.ptr[:-1]
    swept = op.stencil.flags if swept is None else swept
    template = int(lengths[op.uses_template & ~swept].sum())
    own = int(lengths[~op.uses_template].sum())
    ghosts = particles.n_local - particles.n_owned
    others = int(np.count_nonzero(~swept))
    rows = (8 * op.n_rows + 25 * others if others < op.n_rows
            else 25 * op.n_rows)  # no stencil rows: start, end, flag and result a row
    return (4 * template + 12 * own + rows + 8 * particles.n_local + 16 * ghosts,
            int(lengths[op.uses_template].sum()), int(lengths[swept].sum()))


def in_cache(op, x, out, scale, calls=40):
    """This rank's product time with every byte in cache (see the module docstring): the
    sweep's time a row and the other rows' time a nonzero, each the median of three
    windows, over all its rows: ``(sweep, other rows)``."""
    st = op.stencil
    st.others(op, x, out, scale)  # packs the other rows
    t = op.template

    def per_call(f):  # this rank's own clock: the ranks' windows may differ in number
        f()  # the least of five: a floor, which a busy neighbour on the machine can only raise
        times = []
        for _ in range(5):
            start = time.perf_counter()
            for _ in range(calls):
                f()
            times.append(time.perf_counter() - start)
        return min(times) / calls

    swept = 0.0
    if st.hi > st.lo:
        width = min(SWEEP_WINDOW, st.hi - st.lo)
        each = []
        for q in (1, 2, 3):
            a = st.lo + (st.hi - st.lo - width) * q // 4
            each.append(per_call(lambda: sweep(a, a + width, st.off, t, x, out, scale,
                                               st.acc)) / width)
        swept = float(np.median(each)) * (st.hi - st.lo)
    if st.rest is None:  # no stencil rows: every row by the operator's arrays
        rows, col = st.every, op.col.view(np.uint32)
        starts, stops = op.ptr[rows], op.end[rows]
    else:
        rows, starts, stops, col = st.rest
    lengths = stops - starts  # one a row of rows, as starts and stops are
    each = []
    for q in (1, 2, 3):
        p = max(0, (rows.size - ROWS_WINDOW) * q // 4)
        s = slice(p, p + ROWS_WINDOW)
        nnz = int(lengths[s].sum())
        if nnz:
            each.append(per_call(lambda: product(rows[s], starts[s], stops[s], col, op.vptr,
                                                 op.val, op.uses_template, t, x, out, scale)) / nnz)
    total = int(lengths.sum())
    others = float(np.median(each)) * total if each else 0.0
    return swept, others


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scene", default="laser_1600k")
    p.add_argument("--repeats", type=int, default=30)
    p.add_argument("--triad-mib", type=float, default=256.0, help="size of each triad array")
    args = p.parse_args()
    comm = world()
    case, sim = psph.prepare(psph.load(args.scene, ['output.dir=""']), comm)
    op, particles, halo = sim.operator, sim.particles, sim.halo
    field = sim.field.copy()
    out = np.zeros(particles.n_owned)

    def conduction():
        halo.update(field)
        op.apply(field, out, sim.alpha)

    conduction()
    t_conduction = timed(comm, conduction, args.repeats)
    st = op.stencil
    t_sweep = timed(comm, lambda: st.swept(op, field, out, sim.alpha), args.repeats)
    t_rows = timed(comm, lambda: st.others(op, field, out, sim.alpha), args.repeats)
    comm.barrier()
    floors = in_cache(op, field, out, sim.alpha)
    floor = comm.max(sum(floors))
    floor_sweep, floor_rows = comm.max(floors[0]), comm.max(floors[1])
    n = int(args.triad_mib * 2**20 / 8)
    a, b, c = np.zeros(n), np.random.random(n), np.random.random(n)
    triad(a, b, c, 3.0)
    t_triad = timed(comm, lambda: triad(a, b, c, 3.0), 10)
    mine, template, swept = traffic(op, particles, halo)
    per_rank = comm.allgather(mine)
    csr_per_rank = comm.allgather(traffic(op, particles, halo, np.zeros(op.n_rows, bool))[0])
    triad_gbs = comm.sum(24 * n) / t_triad / 1e9
    # every rank streams at once: the busiest rank's bytes at its share of the bandwidth
    bound = max(per_rank) / (triad_gbs * 1e9 / comm.size)
    csr_bound = max(csr_per_rank) / (triad_gbs * 1e9 / comm.size)
    row = {**machine(), "scene": args.scene, "ranks": comm.size,
           "particles": comm.sum(particles.n_owned), "nnz": comm.sum(op.nnz),
           "template_nnz": comm.sum(template),
           "stencil_nnz": comm.sum(swept), "traffic_mb": round(sum(per_rank) / 1e6, 1),
           "conduction_ms": round(t_conduction * 1e3, 3), "triad_gbs": round(triad_gbs, 2),
           "bound_ms": round(bound * 1e3, 3), "ratio": round(t_conduction / bound, 3),
           "repeats": args.repeats, "sweep_ms": round(t_sweep * 1e3, 3),
           "rows_ms": round(t_rows * 1e3, 3), "csr_bound_ms": round(csr_bound * 1e3, 3),
           "floor_ms": round(floor * 1e3, 3), "floor_sweep_ms": round(floor_sweep * 1e3, 3),
           "floor_rows_ms": round(floor_rows * 1e3, 3)}
    if comm.is_root:
        print(f"{args.scene}: {row['particles']:,} particles, {row['nnz']:,} nonzeros "
              f"({row['template_nnz'] / row['nnz']:.0%} in template rows, "
              f"{row['stencil_nnz'] / row['nnz']:.0%} swept), {comm.size} rank(s)")
        print(f"  conduction of one step: {row['conduction_ms']:.2f} ms (median of "
              f"{args.repeats}); least traffic {row['traffic_mb']:.0f} MB")
        print(f"  triad {triad_gbs:.2f} GB/s (all ranks at once): bound {row['bound_ms']:.2f} "
              f"ms; ratio {row['ratio']:.2f} (bar: at most 1.5)")
        print(f"  sweep of the stencil rows {row['sweep_ms']:.2f} ms, the other rows "
              f"{row['rows_ms']:.2f} ms; without the sweep the bound would be "
              f"{row['csr_bound_ms']:.2f} ms")
        print(f"  in cache (no wait for memory) the same product takes {row['floor_ms']:.2f} "
              f"ms (sweep {row['floor_sweep_ms']:.2f}, other rows {row['floor_rows_ms']:.2f}): "
              f"the conduction is {t_conduction / floor:.2f} times that, the bound "
              f"{bound / floor:.2f} times")
        append_rows(CSV, FIELDS, [row])


if __name__ == "__main__":
    main()
