"""HDF5 snapshots and the XDMF series: what is written is what was computed.

Given a short laser run with snapshots, when the files are read back, then every
snapshot holds the live particles with their fields, the counts match the diagnostics,
and the XDMF lists every step with its own count. Under ``mpirun -n 3`` a rank whose
slab melts away keeps writing (empty) without a hang.
"""

import glob
import json
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import psph
from psph.io import hdf5
from psph.io.hdf5 import read_snapshot
from psph.geometry.labels import REMOVED
from psph.parallel import world
from psph.studies.launch import mpi_env

ROOT = Path(__file__).resolve().parent.parent


def short_run(tmp_path, comm, *extra):
    scene = psph.load("laser_27k", ["time.end=30e-6", "effects.laser.end=30e-6",
                                    "numerics.scheme=PSE", "output.interval=10e-6", *extra])
    return psph.run(scene, comm, keep_fields=True, out=str(tmp_path))


def test_snapshots_and_xdmf_match_the_run(tmp_path):
    comm = world().split(world().rank)
    result = short_run(tmp_path, comm)
    steps = {r["step"]: r for r in result["series"]}
    paths = sorted(glob.glob(str(tmp_path / "fields" / "step_*.h5")))
    assert len(paths) == 4  # t = 0, 10, 20, 30 us (steps 0, 9, 18, 26), the last not twice
    grids = ET.parse(tmp_path / "fields.xdmf").getroot().find("Domain/Grid").findall("Grid")
    assert len(grids) == len(paths)
    for path, grid in zip(paths, grids):
        snap = read_snapshot(path)
        n = int(grid.find("Topology").get("NumberOfElements"))
        assert n == snap["particles"] == snap["temperature"].size
        assert float(grid.find("Time").get("Value")) == snap["time"]
        if snap["step"] in steps:
            row = steps[snap["step"]]
            assert n == row["n_interior"] + row["n_wall"] + row["n_surface"]
            assert snap["removed"] == row["n_removed"]
    f = result["fields"]
    last = read_snapshot(paths[-1])
    alive = f["label"] != REMOVED
    np.testing.assert_array_equal(last["gid"], f["gid"][alive])
    np.testing.assert_array_equal(last["temperature"], f["temperature"][alive])
    np.testing.assert_array_equal(last["position"], f["position"][alive])
    np.testing.assert_array_equal(last["removed_particles"]["gid"], f["gid"][~alive])
    np.testing.assert_array_equal(last["removed_particles"]["time"], f["removed_time"][~alive])
    assert last["removed"] > 0


def test_large_blocks_are_written_in_several_calls(tmp_path, monkeypatch):
    comm = world().split(world().rank)
    monkeypatch.setattr(hdf5, "MAX_BYTES_PER_CALL", 1000)  # ~40 rows of positions per call
    result = short_run(tmp_path, comm, "time.end=5e-6", "effects.laser.end=5e-6")
    last = read_snapshot(sorted(glob.glob(str(tmp_path / "fields" / "step_*.h5")))[-1])
    alive = result["fields"]["label"] != REMOVED
    np.testing.assert_array_equal(last["position"], result["fields"]["position"][alive])


@pytest.mark.slow
def test_a_rank_whose_slab_melts_away_keeps_writing(tmp_path):
    proc = subprocess.run(
        ["mpirun", "-n", "3", sys.executable, str(ROOT / "tests" / "probes" / "probe_empty_rank.py"),
         str(tmp_path / "o")], capture_output=True, text=True, timeout=300,
        env=mpi_env(), cwd=ROOT)
    assert proc.returncode == 0, proc.stderr[-2000:]
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    emptied = [s for s in report["snapshots"] if s["live_per_rank"][1] == 0]
    assert len(emptied) >= 3  # several snapshots written with rank 1 empty
    assert all(s["live_per_rank"][0] > 0 and s["live_per_rank"][2] > 0 for s in emptied)
    assert report["counts_match"] and report["final_matches"]


@pytest.mark.mpi
def test_snapshots_under_mpi_match_one_rank(tmp_path_factory, comm):
    out = comm.bcast(str(tmp_path_factory.mktemp("mpi_snap")) if comm.is_root else None)
    many = short_run(Path(out) / "many", comm)
    ok = True
    if comm.is_root:
        last = read_snapshot(sorted(glob.glob(f"{out}/many/fields/step_*.h5"))[-1])
        f = many["fields"]
        alive = f["label"] != REMOVED
        ok = (np.array_equal(last["gid"], f["gid"][alive])
              and np.array_equal(last["temperature"], f["temperature"][alive])
              and set(np.unique(last["rank"]).tolist()) == set(range(comm.size)))
    assert comm.all(ok)


def test_vtu_export_round_trips(tmp_path):
    import meshio

    from psph.io.vtu import export_vtu

    comm = world().split(world().rank)
    short_run(tmp_path, comm, "time.end=5e-6", "effects.laser.end=5e-6")
    h5 = sorted(glob.glob(str(tmp_path / "fields" / "step_*.h5")))[-1]
    snap = read_snapshot(h5)
    mesh = meshio.read(export_vtu(h5, tmp_path / "last.vtu"))
    order = np.argsort(mesh.point_data["gid"])
    np.testing.assert_array_equal(mesh.points[order], snap["position"])
    np.testing.assert_array_equal(mesh.point_data["temperature"][order], snap["temperature"])


@pytest.mark.parametrize("colour", ["temperature", "label", "nz"])
def test_render_snapshot_draws_the_cut(tmp_path, colour):
    comm = world().split(world().rank)
    short_run(tmp_path / "o", comm, "time.end=20e-6", "effects.laser.end=20e-6")
    png = tmp_path / f"{colour}.png"
    proc = subprocess.run([sys.executable, str(ROOT / "tools" / "render_snapshot.py"),
                           str(tmp_path / "o"), "--color", colour, "--frames", "3",
                           "--png", str(png)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert png.stat().st_size > 10_000


def test_meshio_reads_every_particle_in_every_snapshot_with_all_particles(tmp_path):
    """meshio's TimeSeriesReader takes the points of the first snapshot for every step.
    By default snapshots lose their removed particles, so later point data no longer
    matches those points; with ``output.all_particles`` every snapshot holds every
    particle in the same order, with a ``live`` mask, and a meshio user gets it right."""
    import meshio

    comm = world().split(world().rank)
    plain = short_run(tmp_path / "plain", comm)
    with meshio.xdmf.TimeSeriesReader(tmp_path / "plain" / "fields.xdmf") as reader:
        points, _ = reader.read_points_cells()
        _, last, _ = reader.read_data(reader.num_steps - 1)
    assert last["temperature"].size < len(points)  # the mismatch the option is for

    result = short_run(tmp_path / "all", comm, "output.all_particles=true")
    series = {r["step"]: r for r in result["series"]}
    f = result["fields"]
    with meshio.xdmf.TimeSeriesReader(tmp_path / "all" / "fields.xdmf") as reader:
        points, _ = reader.read_points_cells()
        assert reader.num_steps == 4 and len(points) == f["gid"].size
        first_gid = None
        for k in range(reader.num_steps):
            t, data, _ = reader.read_data(k)
            assert all(v.shape[0] == len(points) for v in data.values())
            first_gid = data["gid"] if first_gid is None else first_gid
            np.testing.assert_array_equal(data["gid"], first_gid)  # one order throughout
            step = min(series, key=lambda s: abs(series[s]["time"] - t))
            if abs(series[step]["time"] - t) < 1e-15:
                assert int(data["live"].sum()) == len(points) - series[step]["n_removed"]
    order = np.argsort(data["gid"])
    np.testing.assert_array_equal(data["temperature"][order], f["temperature"])
    np.testing.assert_array_equal(data["live"][order] == 1, f["label"] != REMOVED)
    np.testing.assert_array_equal(points[order], f["position"])
    assert plain["summary"]["removed_volume_pct"] == result["summary"]["removed_volume_pct"]
