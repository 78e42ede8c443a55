"""Run under ``mpirun -n 3``: a small sheet whose middle slab (rank 1) melts away
completely, with HDF5 snapshots. Prints one JSON line on rank 0: per snapshot, the live
count of each rank, and whether every snapshot read back matches the run."""

import json
import sys

import numpy as np

import psph
from psph.io.hdf5 import read_snapshot
from psph.geometry.labels import REMOVED
from psph.parallel import world

comm = world()
out = sys.argv[1]
scene = psph.load("laser_27k", [
    "domain.dx=5e-6", "domain.lx=20e-6", "domain.ly=60e-6", "domain.lz=10e-6",
    "effects.laser.power=300.0", "effects.laser.beam_radius=10e-6",
    "effects.laser.profile=normalised", "time.end=20e-6", "effects.laser.end=20e-6",
    "numerics.scheme=PSE", "output.interval=2e-6", f"output.dir={out!r}",
])
result = psph.run(scene, comm, keep_fields=True)
if comm.is_root:
    series = {r["step"]: r for r in result["series"]}
    report = {"snapshots": [], "counts_match": True}
    import glob

    for path in sorted(glob.glob(f"{out}/fields/step_*.h5")):
        snap = read_snapshot(path)
        per_rank = np.bincount(snap["rank"], minlength=comm.size).tolist()
        row = series.get(int(snap["step"]))
        if row is not None:
            live = row["n_interior"] + row["n_wall"] + row["n_surface"]
            report["counts_match"] &= live == int(snap["particles"])
        report["snapshots"].append({"step": int(snap["step"]), "live_per_rank": per_rank,
                                    "removed": int(snap["removed"])})
    last = read_snapshot(sorted(glob.glob(f"{out}/fields/step_*.h5"))[-1])
    f = result["fields"]
    alive = f["label"] != REMOVED
    report["final_matches"] = bool(
        np.array_equal(last["gid"], f["gid"][alive])
        and np.array_equal(last["temperature"], f["temperature"][alive])
        and np.array_equal(last["removed_particles"]["gid"], f["gid"][~alive]))
    print(json.dumps(report))
