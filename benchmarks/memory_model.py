"""Measure the peak memory of laser runs and fit the model of :mod:`psph.numerics.memory`.

    source run/env.sh
    .venv/bin/python benchmarks/memory_model.py [--quick]     # about 3 minutes

Runs each scene for three steps in a fresh ``mpirun`` (the peak resident set is a
process's high-water mark), on 1 and 2 ranks, at several ``h/dx``, and reads every
rank's peak from the run summary. Fits ``peak = base + n_local (a + b neighbours)`` per
rank by least squares (``n_local``: the busiest rank's particles, owned and ghost, as
:func:`psph.numerics.memory.slab_particles` counts them), prints the fit against the shipped
coefficients, and appends every measurement, with the machine's CPU model, to
``docs/results/memory_model.csv`` (the docs builder (``python -m psph.studies.pages``) puts it in
``docs/performance.md``).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from psph.numerics import memory
from psph.config.scene import load
from psph.studies.launch import mpi_env
from psph.studies.results import append_rows, machine

ROOT = Path(__file__).resolve().parent.parent
CSV = ROOT / "docs" / "results" / "memory_model.csv"
FIELDS = ["date", "cpu", "scene", "h_over_dx", "ranks", "particles", "n_local_busiest",
          "neighbours", "peak_gb_busiest", "estimate_gb", "ratio"]
GRID = [("laser_27k", 1.0), ("laser_27k", 1.5), ("laser_203k", 1.0), ("laser_203k", 1.25),
        ("laser_203k", 1.5), ("laser_672k", 1.5)]


def measure(scene, h, ranks):
    cfg = load(scene, [f"numerics.h_over_dx={h}"]).config
    steps_end = 3.5 * 0.25 * cfg.domain.dx**2 / cfg.material.diffusivity
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "s.json"
        cmd = ["mpirun", "-n", str(ranks), sys.executable, "-m", "psph", scene,
               "--set", f"numerics.h_over_dx={h}", "--set", 'output.dir=""',
               "--set", f"time.end={steps_end!r}", "--set", f"effects.laser.end={steps_end!r}",
               "--set", "numerics.auto_chi=true", "--json", str(out)]
        subprocess.run(cmd, check=True, capture_output=True, cwd=ROOT, env=mpi_env())
        s = json.loads(out.read_text())
    lattice = cfg.domain.lattice()
    n_local = memory.slab_particles(lattice, ranks, cfg.parallel.slab_axis, h)
    peak = max(s["memory"]["peak_rss_gb"]) * 1e9
    est = memory.estimate(lattice, cfg.numerics, ranks, cfg.parallel.slab_axis)
    return {"scene": scene, "h_over_dx": h, "ranks": ranks, "particles": s["particles"],
            "n_local_busiest": n_local, "neighbours": round(memory.neighbours(h), 1),
            "peak_gb_busiest": round(peak / 1e9, 4), "estimate_gb": round(est / 1e9, 4),
            "ratio": round(est / peak, 3)}


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="27k and 203k only")
    args = p.parse_args()
    grid = [g for g in GRID if not (args.quick and g[0] == "laser_672k")]
    rows = []
    for scene, h in grid:
        for ranks in (1, 2):
            row = measure(scene, h, ranks)
            rows.append(row)
            print(f"{scene:11s} h={h:<5} ranks={ranks}: peak {row['peak_gb_busiest']:.3f} GB, "
                  f"estimate {row['estimate_gb']:.3f} GB (x{row['ratio']:.2f})", flush=True)
    n = np.array([r["n_local_busiest"] for r in rows], dtype=float)
    nb = np.array([memory.neighbours(r["h_over_dx"]) for r in rows])
    peak = np.array([r["peak_gb_busiest"] * 1e9 for r in rows])
    a = np.stack([np.ones_like(n), n, n * nb], axis=1)
    (base, per_particle, per_neighbour), *_ = np.linalg.lstsq(a, peak, rcond=None)
    print(f"fit: base {base / 1e9:.3f} GB, {per_particle:.0f} B a particle, "
          f"{per_neighbour:.1f} B a neighbour (shipped: {memory.PROCESS_BASE / 1e9:.2f} GB, "
          f"{memory.PER_PARTICLE:.0f}, {memory.PER_NEIGHBOUR:.1f}); estimate / peak from "
          f"{min(r['ratio'] for r in rows):.2f} to {max(r['ratio'] for r in rows):.2f}")
    append_rows(CSV, FIELDS, [{**machine(), **r} for r in rows])


if __name__ == "__main__":
    main()
