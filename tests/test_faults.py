"""Faults end every rank, cleanly, and lose nothing (issue 21 §1).

Each test runs ``mpirun -n 2`` and checks what a user sees: every rank ends within
30 s of the start (so within 30 s of the fault), with the exit status of the fault,
one ``psph: error:`` line and no traceback; no ``.tmp`` is left; ``latest`` names a
complete checkpoint, and ``--restart`` from it, once there is space, ends where an
unbroken run ends, bit for bit.

- a full disk injected at every write site (``PSPH_TEST_ENOSPC``, :mod:`psph.io.disk`),
  on one rank and on all;
- a real full disk, on small tmpfs mounts (skipped, with the reason, where mounting is
  not allowed);
- a fault on one rank alone inside ``psph.run``: an observer that raises, a collective
  HDF5 write that fails half way (``tests/probes/probe_fault_in_run.py``);
- ``kill -9`` of one rank.
"""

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
ENV = mpi_env(PYTHONPATH=str(ROOT))  # (the probe is a script: it imports this checkout)
BOUND = 30.0
SMALL = ["--set", "domain.lx=20e-6", "--set", "domain.ly=40e-6", "--set", "domain.lz=20e-6",
         "--set", "time.end=10e-6", "--set", "effects.laser.end=10e-6"]
WRITES = ["--set", "output.interval=2e-6", "--set", "output.checkpoint_every=4"]
BOX = ["--set", "time.end=10e-6", "--set", "effects.laser.end=10e-6"]  # laser_27k, 9 steps


def mpirun(*args, env=None, script=None):
    """``(status, stdout, stderr, seconds)`` of ``mpirun -n 2 python -m psph ARGS``."""
    tail = [str(script)] if script else ["-m", "psph"]
    start = time.perf_counter()
    proc = subprocess.run(["mpirun", "-n", "2", sys.executable, *tail, *args], cwd=ROOT,
                          env={**ENV, **(env or {})}, capture_output=True, text=True,
                          timeout=180)
    return proc.returncode, proc.stdout, proc.stderr, time.perf_counter() - start


def assert_clean_end(code, err, seconds, status, *names):
    """The run ended within the bound, with ``status``, one error line naming
    ``names``, no traceback."""
    lines = [line for line in err.splitlines() if line.startswith("psph: error: ")]
    print(f"ended after {seconds:.1f} s with status {code}")  # (shown with pytest -s)
    assert code == status, err
    assert seconds < BOUND, f"ended after {seconds:.1f} s"
    assert len(lines) == 1, err
    assert "Traceback" not in err, err
    # nothing else but the run's opening disk line: no notice of mpirun's after it
    # (run/env.sh and mpi_env set OMPI_MCA_orte_execute_quiet)
    others = [line for line in err.splitlines()
              if line.strip() and line not in lines and ": disk: " not in line]
    assert others == [], err
    for name in names:
        assert name in lines[0], lines[0]
    return lines[0]


def tmp_files(out: Path) -> list:
    return [str(p) for p in out.rglob("*") if p.name.endswith(".tmp")] if out.exists() else []


def latest(out: Path) -> str | None:
    pointer = out / "checkpoints" / "latest"
    if not pointer.exists():
        return None
    name = pointer.read_text().strip()
    step = out / "checkpoints" / name
    assert (step / "state.json").is_file() and (step / "rank_0.npz").is_file() \
        and (step / "rank_1.npz").is_file(), f"{name} is not complete"
    return name


def assert_same_fields(a: Path, b: Path):
    with np.load(a / "fields.npz") as x, np.load(b / "fields.npz") as y:
        assert sorted(x.files) == sorted(y.files)
        for key in x.files:
            np.testing.assert_array_equal(x[key], y[key])


# --- a full disk at every write site, injected ------------------------------------------
SITES = [  # (PSPH_TEST_ENOSPC, the rank the line names, the file it names, latest)
    ("output", 0, "", None),
    ("diagnostics:3", 0, "diagnostics.csv", None),
    ("snapshot@1", 1, "step_000000.h5", None),
    ("snapshot", 0, "step_000000.h5", None),
    ("snapshot:6@1", 1, "step_000006.h5", "step_000004"),
    ("snapshot:6", 0, "step_000006.h5", "step_000004"),
    ("xdmf:2", 0, "fields.xdmf", None),
    ("checkpoint:8@1", 1, "rank_1.npz", "step_000004"),
    ("checkpoint:8", 0, "rank_0.npz", "step_000004"),
    ("state:8", 0, "state.json", "step_000004"),
    ("fields", 0, "fields.npz", "step_000008"),
    ("summary", 0, "summary.json", "step_000008"),
]


@pytest.fixture(scope="module")
def unbroken(tmp_path_factory):
    """The small scene's run without a fault (the reference of the restarts)."""
    out = tmp_path_factory.mktemp("unbroken") / "out"
    code, _, err, _ = mpirun("laser_27k", "--out", str(out), *SMALL, *WRITES)
    assert code == 0, err
    return out


@pytest.mark.parametrize("spec, rank, name, last", SITES, ids=[s[0] for s in SITES])
def test_a_full_disk_at_each_write_site_ends_every_rank_with_one_line(tmp_path, spec, rank,
                                                                      name, last):
    out = tmp_path / "out"
    code, _, err, seconds = mpirun("laser_27k", "--out", str(out), *SMALL, *WRITES,
                                   env={"PSPH_TEST_ENOSPC": spec})
    line = assert_clean_end(code, err, seconds, 4, f"rank {rank}: ", "No space left on device"
                            if not spec.startswith("snapshot") else "no room", "free there")
    assert str(out) in line and name in line  # the path
    assert tmp_files(out) == []
    assert latest(out) == last
    assert not (out / "summary.json").exists()
    if spec.startswith("snapshot") and last is None:  # the first snapshot was never started
        assert not list(out.glob("fields/*.h5"))


@pytest.mark.parametrize("spec", ["snapshot:6@1"])
def test_the_restart_after_a_full_disk_ends_where_the_unbroken_run_ends(tmp_path, unbroken,
                                                                        spec):
    """(After a checkpoint and after the final fields: on a real full disk, below.)"""
    out = tmp_path / "out"
    code, _, err, _ = mpirun("laser_27k", "--out", str(out), *SMALL, *WRITES,
                             env={"PSPH_TEST_ENOSPC": spec})
    assert code == 4, err
    code, _, err, _ = mpirun("--restart", str(out))  # the disk has room again
    assert code == 0, err
    assert_same_fields(unbroken, out)
    assert (out / "diagnostics.csv").read_text().count("\n") == \
        (unbroken / "diagnostics.csv").read_text().count("\n")
    assert sorted(p.name for p in (out / "fields").glob("*.h5")) == \
        sorted(p.name for p in (unbroken / "fields").glob("*.h5"))


# --- a real full disk --------------------------------------------------------------------
@pytest.fixture
def small_disk(tmp_path):
    """``mount(size)``: a tmpfs of ``size`` at a fresh directory; unmounted afterwards."""
    mounted = []

    def mount(size, options=""):
        where = tmp_path / f"disk{len(mounted)}"
        where.mkdir()
        proc = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}{options}", "tmpfs",
                               str(where)], capture_output=True, text=True)
        if proc.returncode:
            pytest.skip(f"cannot mount a tmpfs here (needs root and mount rights): "
                        f"{proc.stderr.strip()}")
        mounted.append(where)
        return where

    yield mount
    for where in mounted:
        subprocess.run(["umount", "-l", str(where)], capture_output=True)


def remount(where, size):
    subprocess.run(["mount", "-o", f"remount,size={size}", str(where)], check=True)


def test_a_run_that_cannot_fit_is_refused_before_the_first_step(small_disk):
    disk = small_disk("3m")
    out = disk / "out"
    code, _, err, seconds = mpirun("laser_27k", "--out", str(out), *BOX,
                                   "--set", "output.interval=2e-6")
    line = assert_clean_end(code, err, seconds, 2, "6 snapshots of", "output.check_disk = false",
                            "is free there")
    assert "needs about" in line
    assert list(disk.iterdir()) == []  # nothing written, not even the directory


def test_an_output_that_cannot_be_written_is_refused(small_disk):
    disk = small_disk("1m", ",ro")
    code, _, err, seconds = mpirun("laser_27k", "--out", str(disk / "out"), *BOX)
    assert_clean_end(code, err, seconds, 2, "cannot be written")


@pytest.mark.parametrize("size, name", [("1m", "step_000000.h5"), ("3m", "step_000002.h5")],
                         ids=["first_snapshot", "later_snapshot"])
def test_a_real_full_disk_at_a_snapshot_ends_every_rank(small_disk, size, name):
    disk = small_disk(size)
    out = disk / "out"
    code, _, err, seconds = mpirun("laser_27k", "--out", str(out), *BOX, "--set",
                                   "output.interval=2e-6", "--set", "output.check_disk=false")
    line = assert_clean_end(code, err, seconds, 4, str(out / "fields" / name), "no room",
                            "free there")
    assert "rank 0: " in line or "rank 1: " in line
    assert not (out / "fields" / name).exists()  # never started
    assert tmp_files(out) == []


@pytest.fixture(scope="module")
def unbroken_box(tmp_path_factory):
    out = tmp_path_factory.mktemp("box") / "out"
    code, _, err, _ = mpirun("laser_27k", "--out", str(out), *BOX, "--set",
                             "output.checkpoint_every=4")
    assert code == 0, err
    return out


@pytest.mark.parametrize("size, name, last", [("1m", "checkpoints/step_000008.tmp/rank_",
                                                "step_000004"),
                                               ("2m", "fields.npz", "step_000008")],
                         ids=["checkpoint", "final_fields"])
def test_a_real_full_disk_keeps_the_last_checkpoint_and_the_restart_is_bitwise(
        small_disk, unbroken_box, size, name, last):
    disk = small_disk(size)
    out = disk / "out"
    code, _, err, seconds = mpirun("laser_27k", "--out", str(out), *BOX, "--set",
                                   "output.checkpoint_every=4", "--set", "output.check_disk=false")
    assert_clean_end(code, err, seconds, 4, str(out / name), "No space left on device",
                     "free there")
    assert tmp_files(out) == []
    assert latest(out) == last
    assert not (out / "summary.json").exists()
    remount(disk, "20m")
    code, _, err, _ = mpirun("--restart", str(out))
    assert code == 0, err
    assert_same_fields(unbroken_box, out)
    assert tmp_files(out) == []


# --- one rank alone ----------------------------------------------------------------------
@pytest.mark.parametrize("kind, status, message", [
    ("observer", 1, "rank 1: RuntimeError: deliberate failure of an observer on rank 1"),
    ("hdf5", 4, "rank 1: cannot write"),
    ("verify", 1, "rank 1: RuntimeError: deliberate failure of a verification case on rank 1"),
])
def test_a_fault_on_one_rank_inside_psph_run_ends_every_rank(tmp_path, kind, status, message):
    """Without the net the other rank would wait forever: in the next step's halo
    exchange (observer), in the collective write (hdf5), in a barrier (``psph verify``)."""
    out = tmp_path / "out"
    code, stdout, err, seconds = mpirun(kind, str(out), script=ROOT / "tests" / "probes" /
                                        "probe_fault_in_run.py")
    assert_clean_end(code, err, seconds, status, message)
    assert "reached the end" not in stdout
    assert tmp_files(out) == [] and not list(out.glob("fields/*.h5"))


def test_kill_9_of_one_rank_ends_mpirun_and_the_restart_is_bitwise(tmp_path):
    args = ["laser_27k", *BOX, "--set", "numerics.chi=0.05", "--set",
            "output.checkpoint_every=10"]
    ref = tmp_path / "ref"
    code, _, err, _ = mpirun(*args[:1], "--out", str(ref), *args[1:])
    assert code == 0, err
    out = tmp_path / "broken"
    job = subprocess.Popen(["mpirun", "-n", "2", sys.executable, "-m", "psph", args[0],
                            "--out", str(out), *args[1:]], cwd=ROOT, env=ENV,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                           start_new_session=True)
    try:
        pointer = out / "checkpoints" / "latest"
        deadline = time.time() + 120
        while not pointer.exists() and time.time() < deadline and job.poll() is None:
            time.sleep(0.005)
        assert job.poll() is None, "the run ended before a rank could be killed"
        ranks = subprocess.run(["pgrep", "-P", str(job.pid)], capture_output=True,
                               text=True).stdout.split()
        assert len(ranks) == 2, ranks
        killed = time.perf_counter()
        os.kill(int(ranks[1]), signal.SIGKILL)
        job.communicate(timeout=BOUND)
        seconds = time.perf_counter() - killed
        print(f"mpirun ended {seconds:.2f} s after the kill")  # (shown with pytest -s)
    finally:
        if job.poll() is None:
            os.killpg(job.pid, signal.SIGKILL)
            job.wait()
    assert job.returncode != 0 and seconds < BOUND
    for pid in ranks:  # the other rank ended too
        assert not Path(f"/proc/{pid}").exists() or \
            "zombie" in Path(f"/proc/{pid}/status").read_text().lower()
    assert not (out / "summary.json").exists()
    code, _, err, _ = mpirun("--restart", str(out))
    assert code == 0, err
    assert_same_fields(ref, out)
    strip = [line.rsplit(",", 1)[0] for line in (ref / "diagnostics.csv").read_text().splitlines()]
    again = [line.rsplit(",", 1)[0] for line in (out / "diagnostics.csv").read_text().splitlines()]
    assert strip == again  # every column but the wall time
