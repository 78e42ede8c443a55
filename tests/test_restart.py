"""Checkpoints survive SIGKILL, and a restart is bitwise identical to an unbroken run.

Given the 27k laser case with checkpoints every 100 steps, when the running mpirun job
is killed with SIGKILL partway through and restarted with ``--restart``, then the final
fields and the whole diagnostics series (all but the wall time) equal those of an
uninterrupted run on the same two ranks, bit for bit.
"""

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from psph.studies.launch import mpi_env

ROOT = Path(__file__).resolve().parent.parent
ENV = mpi_env()
ARGS = ["--set", "numerics.chi=0.02", "--set", "output.checkpoint_every=100",
        "--set", "output.interval=30e-6"]


JOBS = []


def psph(*args, **kw):
    cmd = ["mpirun", "-n", "2", sys.executable, "-m", "psph", *args]
    job = subprocess.Popen(cmd, cwd=ROOT, env=ENV, stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True, start_new_session=True, **kw)
    JOBS.append(job)
    return job


def kill_job(job, out):
    """SIGKILL an mpirun job and its ranks: Open MPI gives each rank its own process
    group, and orphaned ranks would go on (their shared-memory halo still works),
    writing into ``out`` while the restart reads it."""
    os.killpg(job.pid, signal.SIGKILL)
    job.wait(timeout=60)
    deadline = time.time() + 60
    while time.time() < deadline:
        subprocess.run(["pkill", "-9", "-f", str(out)], capture_output=True)
        if subprocess.run(["pgrep", "-f", str(out)], capture_output=True).returncode:
            return  # none left
        time.sleep(0.1)
    raise RuntimeError(f"the ranks writing into {out} did not die")


@pytest.fixture(autouse=True)
def no_job_left_behind():
    """A test that fails or times out must not leave its ranks running."""
    yield
    while JOBS:
        job = JOBS.pop()
        if job.poll() is None:
            kill_job(job, job.args[job.args.index("--out") + 1] if "--out" in job.args
                     else job.args[-1])  # every process that names this run's directory


def rows(path):
    with open(path) as f:
        return [{k: v for k, v in r.items() if k != "wall_time"} for r in csv.DictReader(f)]


@pytest.mark.slow
def test_restart_after_sigkill_is_bitwise_identical(tmp_path):
    reference = psph("laser_27k", "--out", str(tmp_path / "ref"), *ARGS)
    assert reference.wait(timeout=600) == 0, reference.stderr.read()

    broken = tmp_path / "broken"
    job = psph("laser_27k", "--out", str(broken), *ARGS)
    latest = broken / "checkpoints" / "latest"
    deadline = time.time() + 300
    while not latest.exists() and time.time() < deadline and job.poll() is None:
        time.sleep(0.005)
    assert job.poll() is None, "the run ended before it could be killed"
    time.sleep(0.05)  # somewhere past the checkpoint, maybe inside the next one
    kill_job(job, broken)
    assert not (broken / "summary.json").exists()
    killed_at = len(rows(broken / "diagnostics.csv"))

    again = psph("--restart", str(broken))
    out, err = again.communicate(timeout=600)
    assert again.returncode == 0, err
    a, b = np.load(tmp_path / "ref" / "fields.npz"), np.load(broken / "fields.npz")
    for key in a.files:
        np.testing.assert_array_equal(a[key], b[key])
    ref_rows, new_rows = rows(tmp_path / "ref" / "diagnostics.csv"), rows(broken / "diagnostics.csv")
    assert len(ref_rows) == len(new_rows) > killed_at >= 100
    assert ref_rows == new_rows
    ref_xdmf = (tmp_path / "ref" / "fields.xdmf").read_text()
    assert (broken / "fields.xdmf").read_text().count("<Grid Name=") == ref_xdmf.count("<Grid Name=")


def checkpointed(cfg, solo, case, sim, tmp_path):
    """``(case, simulation)`` of ``cfg`` restored from a checkpoint of ``sim`` (in process)."""
    from psph.io import checkpoint
    from psph.config.scene import to_data
    from psph.studies.verification import simulation

    path = checkpoint.write_checkpoint(tmp_path, solo, sim.step_index,
                                       checkpoint.components(sim, case, []),
                                       {"scene": to_data(cfg)})
    again, restored = simulation(cfg, solo)
    checkpoint.restore(path, solo, checkpoint.components(restored, again, []),
                       checkpoint.read_state(path))
    again.after_restore(restored)
    return again, restored


def test_a_restored_operator_equals_the_unbroken_one_with_one_sided_walls(tmp_path):
    """In process: the rows that a restore rebuilds get the same scheme as in the unbroken
    run, including the one-sided wall rows of CSPM (surface scheme) next to the hole."""
    from psph.geometry import labels
    from psph.parallel import world
    from psph.studies.verification import config, only, simulation

    solo = world().split(world().rank)
    cfg = only(config("laser_27k", "domain.lx=60e-6", "domain.ly=60e-6", "domain.lz=40e-6",
                      "time.end=40e-6", "numerics.scheme=CSPM", "numerics.kernel=cubic_spline",
                      "numerics.h_over_dx=1.5", "numerics.walls=one_sided",
                      "numerics.volumes=full", "numerics.truncated_rows=scheme"),
               laser=True, removal=True)
    case, unbroken = simulation(cfg, solo)
    for _ in range(unbroken.steps):
        unbroken.step()
    assert (case.label == labels.REMOVED).any()  # material was removed
    again, restored = checkpointed(cfg, solo, case, unbroken, tmp_path)
    np.testing.assert_array_equal(case.label, again.label)
    a, b = unbroken.operator, restored.operator
    np.testing.assert_array_equal(a.surface, b.surface)
    scale = abs(a.matrix()).max()
    assert abs(a.matrix() - b.matrix()).max() <= 1e-12 * scale


def test_a_checkpoint_that_one_rank_cannot_read_stops_every_rank(tmp_path):
    """The ranks agree on a checkpoint before restoring from it (restoring exchanges
    halos): with one rank's file gone, every rank exits with status 2, none hangs."""
    out = tmp_path / "o"
    small = ["--set", "domain.lx=20e-6", "--set", "domain.ly=40e-6", "--set", "domain.lz=20e-6",
             "--set", "time.end=10e-6", "--set", "effects.laser.end=10e-6",
             "--set", "output.checkpoint_every=4"]
    first = psph("laser_27k", "--out", str(out), *small)
    assert first.wait(timeout=300) == 0, first.stderr.read()
    latest = out / "checkpoints" / (out / "checkpoints" / "latest").read_text().strip()
    (latest / "rank_1.npz").unlink()
    start = time.time()
    again = psph("--restart", str(out))
    _, err = again.communicate(timeout=120)
    assert again.returncode == 2 and time.time() - start < 30
    assert err.count("psph: error: ") == 1 and "cannot be read on rank 1" in err


@pytest.mark.parametrize("scheme", ["FMFS", "RKPM"])
def test_a_restart_of_the_drilling_physics_is_bitwise(tmp_path, scheme):
    """In process: the pair coupling's re-coupled rows (FMFS) or the averaged
    conductances (RKPM), the enthalpy and the vaporisation model's passed-on excess come
    back from a checkpoint bit for bit."""
    from psph.geometry import labels
    from psph.parallel import world
    from psph.studies.verification import config, simulation

    solo = world().split(world().rank)
    cfg = config("drilling", "domain.lx=60e-6", "domain.ly=60e-6", "domain.lz=40e-6",
                 "time.end=120e-6", "effects.laser.end=120e-6", f"numerics.scheme={scheme}")
    case, unbroken = simulation(cfg, solo)
    half = unbroken.steps // 2
    for _ in range(half):
        unbroken.step()
    assert (case.label == labels.REMOVED).any()  # material was removed before the checkpoint
    again, restored = checkpointed(cfg, solo, case, unbroken, tmp_path)
    for sim in (unbroken, restored):
        while sim.step_index < sim.steps:
            sim.step()
    np.testing.assert_array_equal(case.label, again.label)
    np.testing.assert_array_equal(unbroken.field, restored.field)
    a, b = unbroken.operator, restored.operator
    assert abs(a.matrix() - b.matrix()).max() == 0.0
    assert unbroken.context.ledger.as_dict() == restored.context.ledger.as_dict()


def mpirun(n, *args):
    cmd = ["mpirun", "-n", str(n), sys.executable, "-m", "psph", *args]
    job = subprocess.Popen(cmd, cwd=ROOT, env=ENV, stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True, start_new_session=True)
    JOBS.append(job)
    out, err = job.communicate(timeout=600)
    return job.returncode, out, err


BLADE = str(ROOT / "examples" / "parts" / "drill_blade.toml")


@pytest.mark.parametrize("scene, end, every, ranks", [
    ("laser_27k", "100e-6", 50, 1), ("laser_27k", "100e-6", 50, 3), (BLADE, "36e-6", 30, 3)],
    ids=["box-1", "box-3", "mesh_part-3"])
def test_a_run_checkpointed_on_two_ranks_goes_on_on_another_count(tmp_path, scene, end, every,
                                                                  ranks):
    """A job requeued onto other nodes: the checkpoint of a 2-rank run, continued on 1 or
    3 ranks, ends where the unbroken 2-rank run ends, for the box and for a part read
    from a mesh (whose particles that removal reached keep the void's normals). The
    fields are bitwise identical (every particle's update reads only its own row); the
    global sums of the series (stored energy, removed volume) add over ranks in another
    order: 1e-12 there (measured 3e-16 relative)."""
    import shutil

    ref = tmp_path / "ref"
    code, _, err = mpirun(2, scene, "--out", str(ref), "--set", f"time.end={end}",
                          "--set", f"output.checkpoint_every={every}", "--set",
                          "output.interval=0.0")
    assert code == 0, err
    assert (ref / "checkpoints" / "latest").read_text().strip() == f"step_{every:06d}"
    again = tmp_path / "again"
    shutil.copytree(ref, again)
    for name in ("summary.json", "fields.npz"):
        (again / name).unlink()
    code, _, err = mpirun(ranks, "--restart", str(again))
    assert code == 0, err
    a, b = np.load(ref / "fields.npz"), np.load(again / "fields.npz")
    np.testing.assert_array_equal(a["gid"], b["gid"])
    np.testing.assert_array_equal(a["label"], b["label"])
    np.testing.assert_array_equal(a["removed_time"], b["removed_time"])
    assert np.isfinite(a["removed_time"]).sum() > 100
    np.testing.assert_array_equal(a["temperature"], b["temperature"])
    ref_rows, new_rows = rows(ref / "diagnostics.csv"), rows(again / "diagnostics.csv")
    assert len(ref_rows) == len(new_rows) > every + 10
    assert int(ref_rows[every - 1]["n_removed"]) > 20  # removed before the checkpoint
    for r, q in zip(ref_rows, new_rows):
        for key in r:
            if "residual" in key:  # round-off itself: 2e-15 against 2.2e-15
                continue
            assert float(q[key]) == pytest.approx(float(r[key]), rel=1e-12, abs=1e-300), key


def test_a_checkpoint_of_another_scene_is_refused(tmp_path):
    """The checkpoint's files hold other particles than its scene (a run's checkpoint
    copied over another's): exit 2 and one line, on every rank count."""
    import json
    import shutil

    small, big = tmp_path / "small", tmp_path / "big"
    for out, lx in ((small, "60e-6"), (big, "100e-6")):
        code, _, err = mpirun(2, "laser_27k", "--out", str(out), "--set", f"domain.lx={lx}",
                              "--set", "time.end=10e-6", "--set", "output.checkpoint_every=4")
        assert code == 0, err
    name = (big / "checkpoints" / "latest").read_text().strip()
    target = big / "checkpoints" / name
    for f in target.glob("rank_*.npz"):  # the big scene's state.json, the small run's data
        shutil.copy(small / "checkpoints" / (small / "checkpoints" / "latest").read_text().strip()
                    / f.name, f)
    state = json.loads((target / "state.json").read_text())
    state["particles"] = None  # an old checkpoint without the count: the ids catch it
    (target / "state.json").write_text(json.dumps(state))
    for ranks in (1, 2):
        code, _, err = mpirun(ranks, "--restart", str(big))
        assert code == 2, err
        assert err.count("psph: error: ") == 1 and "not this scene's checkpoint" in err


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # meshio's STL sniffing
def test_a_checkpoint_of_a_changed_mesh_is_refused(tmp_path):
    """The part's mesh file was edited after the checkpoint (here: scaled by 1 + 1e-9,
    the same particles): the checkpoint's part is not this part, exit 2 and one line."""
    import shutil

    import meshio

    for name in ("drill_blade.toml", "blade.stl"):
        shutil.copy(ROOT / "examples" / "parts" / name, tmp_path / name)
    out = tmp_path / "out"
    code, _, err = mpirun(2, str(tmp_path / "drill_blade.toml"), "--out", str(out), "--set",
                          "time.end=8e-6", "--set", "output.checkpoint_every=5", "--set",
                          "output.interval=0.0")
    assert code == 0, err
    mesh = meshio.read(tmp_path / "blade.stl")
    meshio.write_points_cells(tmp_path / "blade.stl", mesh.points * (1 + 1e-9), mesh.cells)
    code, _, err = mpirun(2, "--restart", str(out))
    lines = [line for line in err.splitlines() if line.startswith("psph: error: ")]
    assert code == 2 and len(lines) == 1 and "written for another part" in lines[0], err
