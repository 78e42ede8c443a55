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

ROOT = Path(__file__).resolve().parent.parent
ENV = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
       "OMPI_MCA_rmaps_base_oversubscribe": "1", "NUMBA_NUM_THREADS": "1"}
ARGS = ["--set", "numerics.chi=0.02", "--set", "output.checkpoint_every=100",
        "--set", "output.interval=30e-6"]


def psph(*args, **kw):
    cmd = ["mpirun", "-n", "2", sys.executable, "-m", "psph", *args]
    return subprocess.Popen(cmd, cwd=ROOT, env=ENV, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True, **kw)


def rows(path):
    with open(path) as f:
        return [{k: v for k, v in r.items() if k != "wall_time"} for r in csv.DictReader(f)]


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
    os.killpg(job.pid, signal.SIGKILL)
    job.wait(timeout=60)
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


def test_a_restored_operator_equals_the_unbroken_one_with_one_sided_walls(tmp_path):
    """In process: the rows that a restore rebuilds get the same scheme as in the unbroken
    run, including the one-sided wall rows of CSPM (surface scheme) next to the hole."""
    from psph import labels
    from psph.io import checkpoint
    from psph.parallel import world
    from psph.scene import to_data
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
    path = checkpoint.write_checkpoint(tmp_path, solo, unbroken.step_index,
                                       checkpoint.components(unbroken, case, []),
                                       {"scene": to_data(cfg)})
    again, restored = simulation(cfg, solo)
    checkpoint.restore(path, solo, checkpoint.components(restored, again, []),
                       checkpoint.read_state(path))
    again.after_restore(restored)
    np.testing.assert_array_equal(case.label, again.label)
    a, b = unbroken.operator, restored.operator
    np.testing.assert_array_equal(a.surface, b.surface)
    scale = abs(a.matrix()).max()
    assert abs(a.matrix() - b.matrix()).max() <= 1e-12 * scale
