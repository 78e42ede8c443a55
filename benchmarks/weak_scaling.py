"""Weak- and strong-scaling estimate for slabs, from costs measured on this machine.

    source run/env.sh
    mpirun -n 2 .venv/bin/python benchmarks/weak_scaling.py [--scene laser_203k]

Measures, with 2 ranks on the 2 cores (each core sharing the memory bandwidth, as on a
full cluster node):

- the compute cost ``c`` per owned particle and step of the laser loop (the loop's
  time less the time spent in halo exchanges and collectives, per rank, from the
  communicator's own timers);
- the halo exchange between two ranks as ``alpha + beta * bytes`` (a least-squares fit
  over messages of 1k to 128k doubles), and the latency of the step's small collective;

then models one step of a rank holding a slab of ``N / P`` particles of a lattice whose
slab-axis planes hold ``A`` particles, with ghost layers ``g`` planes deep (``2h/dx``
rounded up):

    T(P) = c N / P + m (alpha + beta 8 g A) + k alpha_c ceil(log2 P)

(``m`` = 2 exchanges a step, both neighbours, of the field; the removal's label halo is
1 byte a ghost and is counted in the same ``m``; ``k`` = 2 collectives a step). It
prints strong scaling of the 203k, 672k and 1.6M scenes and weak scaling at a fixed
number of particles per rank (the sheet growing along the slab axis, and growing in all
three directions), with the rank count at which the halo costs as much as the compute,
and the largest rank count slabs allow (one slab at least ``g`` planes thick). Between
nodes ``alpha`` and ``beta`` are the network's: ``--alpha-us`` and ``--beta-gbs`` set
them (defaults: the values measured here, shared memory).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import psph
from psph.geometry.labels import REMOVED
from psph.parallel import world
from psph.studies.results import append_rows, machine
from psph.studies.scaling import strong_table, weak_table

def exchange_fit(comm, sizes=(1024, 4096, 16384, 65536, 131072), repeats=400):
    """``(alpha, beta)`` of a two-way exchange of ``n`` doubles, seconds and s/byte."""
    peer = 1 - comm.rank
    times = []
    for n in sizes:
        a, b = np.random.rand(n), np.empty(n)
        comm.exchange({peer: a}, {peer: b})
        comm.barrier()
        t0 = time.perf_counter()
        for _ in range(repeats):
            comm.exchange({peer: a}, {peer: b})
        times.append((time.perf_counter() - t0) / repeats)
    nbytes = 8.0 * np.array(sizes)
    beta, alpha = np.polyfit(nbytes, times, 1)
    return max(alpha, 0.0), beta


def collective_latency(comm, repeats=2000):
    x = np.zeros(14)
    comm.sum_and_max(x[:9], x[9:])
    comm.barrier()
    t0 = time.perf_counter()
    for _ in range(repeats):
        comm.sum_and_max(x[:9], x[9:])
    return (time.perf_counter() - t0) / repeats


BEAM_WORK = ("removal", "refresh", "laser")
"""Timers of the work that happens only where the beam is (the hole and its rim)."""


def compute_cost(comm, scene):
    """Measure the loop: ``c`` (seconds per owned particle and step of the work spread
    over the whole sheet, less the halo and collectives), ``w`` (seconds per step of the
    work done only around the beam, summed over ranks), the width along the slab axis
    of the zone that work lies in (the removed particles' extent, plus the support on
    each side), the sheet's length along it, and the step count."""
    cfg = psph.load(scene, ['output.dir=""']).config
    case, sim = psph.prepare(cfg, comm)
    comm.barrier()
    comm.timers.clear()  # psph's own timers of the halo exchanges and the collectives
    t0 = time.perf_counter()
    for _ in range(sim.steps):
        sim.step()
    loop = time.perf_counter() - t0
    spent = comm.timers["halo"] + comm.timers["reductions"]
    beam = sum(sim.timers[k] for k in BEAM_WORK)
    n = sim.particles.n_owned
    c = comm.max((loop - spent - beam) / sim.steps / n)
    w = comm.sum(beam) / sim.steps
    axis = cfg.parallel.slab_axis
    y = sim.particles.positions[:n][case.label[:n] == REMOVED, axis]
    lo = comm.min(float(y.min()) if y.size else np.inf)
    hi = comm.max(float(y.max()) if y.size else -np.inf)
    lat = case.lattice
    zone = (hi - lo) + 2 * 2 * sim.operator.h if hi >= lo else 0.0
    return c, w, zone, lat.hi[axis] - lat.lo[axis], sim.steps, loop


CONSTANTS = ["date", "cpu", "scene", "steps", "loop_s", "c_ns", "w_ms", "zone_um",
             "length_um", "alpha_us", "beta_gbs", "collective_us"]
CSV = Path(__file__).resolve().parent.parent / "docs" / "results" / "weak_scaling.csv"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="laser_203k")
    ap.add_argument("--alpha-us", type=float, help="network latency (default: measured)")
    ap.add_argument("--beta-gbs", type=float, help="network bandwidth (default: measured)")
    ap.add_argument("--per-rank", type=int, default=100_000, help="weak scaling: particles a rank")
    args = ap.parse_args()
    comm = world()
    if comm.size != 2:
        raise SystemExit("run with mpirun -n 2")
    alpha, beta = exchange_fit(comm)
    alpha_c = collective_latency(comm)
    c, w, zone, length, steps, loop = compute_cost(comm, args.scene)
    if not comm.is_root:
        return
    k = {**machine(), "scene": args.scene, "steps": steps, "loop_s": round(loop, 3),
         "c_ns": round(c * 1e9, 2), "w_ms": round(w * 1e3, 3), "zone_um": round(zone * 1e6, 1),
         "length_um": round(length * 1e6, 1), "alpha_us": round(alpha * 1e6, 2),
         "beta_gbs": round(1e-9 / beta, 2), "collective_us": round(alpha_c * 1e6, 2)}
    if args.alpha_us is None and args.beta_gbs is None:  # measured: keep it for the docs
        append_rows(CSV, CONSTANTS, [k])
    if args.alpha_us is not None:
        k["alpha_us"] = args.alpha_us
    if args.beta_gbs is not None:
        k["beta_gbs"] = args.beta_gbs
    print(f"measured on 2 ranks ({args.scene}, {steps} steps, loop {loop:.2f} s): work over "
          f"the whole sheet c = {k['c_ns']:.1f} ns per particle-step; work around the beam "
          f"({', '.join(BEAM_WORK)}) w = {k['w_ms']:.2f} ms a step, in a zone "
          f"{k['zone_um']:.0f} um wide of the {k['length_um']:.0f} um along the slab axis; "
          f"exchange alpha = {k['alpha_us']:.1f} us, beta = {k['beta_gbs']:.2f} GB/s; "
          f"collective {k['collective_us']:.1f} us")
    print("\nStrong scaling (model), the beam's zone split over the slabs it spans")
    print("| scene | particles | ranks | spread work (ms) | beam work, busiest rank (ms) | "
          "halo + collectives (ms) | step (ms) | speedup | efficiency |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in strong_table(k):
        print(f"| {r['scene']} | {r['particles']:,} | {r['ranks']} | {r['spread_ms']:.2f} | "
              f"{r['beam_ms']:.2f} | {r['halo_ms']:.3f} | {r['step_ms']:.2f} | "
              f"{r['speedup']:.1f} | {r['efficiency']:.2f} |")
    print(f"\nWeak scaling (model), {args.per_rank:,} particles a rank")
    print("| ranks | along the slab axis: halo share | efficiency | all three directions: "
          "halo share | efficiency | slab thickness (planes) |")
    print("|---|---|---|---|---|---|")
    for r in weak_table(k, args.per_rank):
        print(f"| {r['ranks']} | {r['along_share']:.3f} | {r['along_efficiency']:.2f} | "
              f"{r['iso_share']:.3f} | {r['iso_efficiency']:.2f} | {r['thickness']:.1f} |")


if __name__ == "__main__":
    main()
