"""Where the memory of a run goes: the resident set of every rank through the set-up and
the first steps, and the arrays that stay (issue 13, section 3).

    source run/env.sh
    mpirun -n 2 .venv/bin/python benchmarks/memory_profile.py                # laser_1600k, 1 minute
    mpirun -n 2 .venv/bin/python benchmarks/memory_profile.py laser_203k --steps 20

A thread samples each rank's resident set (``/proc/self/statm``) every 20 ms; the set-up
stages (:mod:`psph.stepping.discretisation`) and the steps are marked as they end, with the largest
resident set since the previous mark. After the steps, the arrays the run keeps are
listed by owner (the operator's, the particles', the integrator's, ...) from their
``nbytes``. Writes ``docs/results/memory_profile.csv`` (stages) and
``docs/results/memory_arrays.csv`` (arrays), both overwritten (a profile, not a
history); the docs builder (``python -m psph.studies.pages``) puts them on ``docs/performance.md``.
"""

from __future__ import annotations

import argparse
import os
import pathlib
import threading
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]

from psph.studies.results import machine, write_rows

STAGE_FIELDS = ("scene", "particles", "rank", "stage", "seconds", "rss_gb", "peak_gb",
                "date", "cpu")
ARRAY_FIELDS = ("scene", "particles", "owner", "array", "bytes_per_particle", "mb_rank0",
                "date", "cpu")
STAGES = ("distribute_lattice", "build_neighbor_list", "assemble_operator", "average",
          "share_template")


def rss() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


class Sampler:
    """The largest resident set between marks (a daemon thread)."""

    def __init__(self):
        self.t0 = time.perf_counter()
        self.high = rss()
        self.marks = []
        self.running = True
        threading.Thread(target=self._run, daemon=True).start()

    def _run(self):
        while self.running:
            self.high = max(self.high, rss())
            time.sleep(0.02)

    def mark(self, stage):
        now = rss()
        self.marks.append((stage, time.perf_counter() - self.t0, now, max(self.high, now)))
        self.high = now


def instrument(sampler):
    """Mark the end of each set-up stage (wrapping the functions :mod:`psph.stepping.discretisation` calls)."""
    from psph.stepping import discretisation as setup
    from psph.numerics import spectrum

    for name in STAGES:
        f = getattr(setup, name)

        def wrapped(*a, _f=f, _name=name, **k):
            out = _f(*a, **k)
            sampler.mark(_name)
            return out

        setattr(setup, name, wrapped)
    f = spectrum.stable_chi

    def stable(*a, **k):
        out = f(*a, **k)
        sampler.mark("stable_chi")
        return out

    setup.spectrum.stable_chi = stable


def arrays_of(case, sim) -> list[tuple[str, str, int]]:
    """``(owner, array, bytes on this rank)`` of the numpy arrays a run keeps."""
    out = []
    owners = {"operator": sim.operator, "particles": sim.particles, "simulation": sim,
              "integrator": sim.integrator, "halo": sim.halo, "case": case}
    for effect in sim.effects:
        owners[f"effect {effect.name}"] = effect
    for owner, obj in owners.items():
        for name, value in vars(obj).items():
            if isinstance(value, np.ndarray):
                out.append((owner, name, value.nbytes))
            elif isinstance(value, dict):
                size = sum(v.nbytes for v in value.values() if isinstance(v, np.ndarray))
                if size:
                    out.append((owner, name, size))
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene", nargs="?", default="laser_1600k")
    parser.add_argument("--steps", type=int, default=6)
    parser.add_argument("--set", action="append", default=[])
    args = parser.parse_args()
    sampler = Sampler()
    import psph
    from psph.cases import base
    from psph.parallel import world

    sampler.mark("imports")
    comm = world()
    instrument(sampler)
    scene = psph.load(args.scene, ['output.dir=""', *args.set])
    case, sim = base.prepare(scene.config, comm)
    sampler.mark("prepared")
    for _ in range(args.steps):
        sim.step()
    sampler.mark(f"{args.steps} steps")
    sampler.running = False
    particles = comm.sum(sim.particles.n_owned)
    marks = comm.gather(sampler.marks)
    arrays = comm.gather(arrays_of(case, sim))
    if not comm.is_root:
        return
    stage_rows = [{"scene": args.scene, "particles": particles, "rank": r, "stage": s,
                   "seconds": t, "rss_gb": now / 1e9, "peak_gb": high / 1e9, **machine()}
                  for r, rank_marks in enumerate(marks) for s, t, now, high in rank_marks]
    totals = {}
    for rank_arrays in arrays:
        for owner, name, size in rank_arrays:
            totals[(owner, name)] = totals.get((owner, name), 0) + size
    array_rows = [{"scene": args.scene, "particles": particles, "owner": owner, "array": name,
                   "bytes_per_particle": size / particles,
                   "mb_rank0": next((s for o, n, s in arrays[0] if (o, n) == (owner, name)),
                                    0) / 1e6, **machine()}
                  for (owner, name), size in sorted(totals.items(), key=lambda kv: -kv[1])
                  if size / particles >= 0.5]
    results = ROOT / "docs" / "results"
    write_rows(results / "memory_profile.csv", STAGE_FIELDS, stage_rows)
    write_rows(results / "memory_arrays.csv", ARRAY_FIELDS, array_rows)
    peak = sum(max(m[3] for m in rank_marks) for rank_marks in marks)
    print(f"{args.scene}: {particles} particles, peak {peak / 1e9:.3f} GB over all ranks, "
          f"{peak / particles:.0f} B a particle")
    for r in stage_rows:
        print(f"  rank {r['rank']} {r['stage']:22s} {r['seconds']:7.2f} s  rss "
              f"{r['rss_gb']:.3f} GB  peak since the last mark {r['peak_gb']:.3f} GB")
    for r in array_rows:
        print(f"  {r['owner']:24s} {r['array']:18s} {r['bytes_per_particle']:8.1f} B a particle")


if __name__ == "__main__":
    main()
