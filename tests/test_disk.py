"""The disk a run needs, said before the loop; writes agreed on by every rank; the abort
net's messages and statuses (issue 21 §1). The runs under ``mpirun`` as a user sees
them are in ``tests/test_faults.py``; here the pieces, in process (the tests marked
``mpi`` run in the ``mpirun -n 2`` suite)."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

import psph
from psph.errors import OutputError, SetupError
from psph.io import disk
from psph.parallel import abort
from psph.studies.launch import mpi_env

ROOT = Path(__file__).resolve().parent.parent
ENV = mpi_env(PYTHONPATH=str(ROOT))  # the subprocesses are worlds of one
SMALL = ["domain.lx=20e-6", "domain.ly=40e-6", "domain.lz=20e-6", "time.end=10e-6",
         "effects.laser.end=10e-6"]
WRITES = ["output.interval=2e-6", "output.checkpoint_every=4"]
UNITS = {"B": 1, "kB": 1e3, "MB": 1e6, "GB": 1e9}


def psph_cli(*args, env=None):
    return subprocess.run([sys.executable, "-m", "psph", *args], cwd=ROOT, capture_output=True,
                          text=True, env={**ENV, **(env or {})}, timeout=300)


def stated(line: str) -> dict:
    """``what -> (count, bytes each)`` of a ``disk:`` line."""
    found = re.findall(r"(\d+) ([a-z ]+?)s? of ([\d.]+) (B|kB|MB|GB)", line)
    return {what: (int(n), float(x) * UNITS[u]) for n, what, x, u in found}


def test_the_disk_a_run_needs_is_stated_before_and_matches_what_it_writes(tmp_path):
    out = tmp_path / "out"
    sets = [a for s in ["time.end=10e-6", "effects.laser.end=10e-6", *WRITES]
            for a in ("--set", s)]
    check = psph_cli("laser_27k", "--check", "--out", str(out), *sets)
    assert check.returncode == 0, check.stderr
    line = next(x for x in check.stdout.splitlines() if ": disk: " in x)
    assert not out.exists()  # --check writes nothing
    run = psph_cli("laser_27k", "--out", str(out), *sets)
    assert run.returncode == 0, run.stderr
    opening = run.stderr.splitlines()[0]  # (stdout is the result alone)
    assert ": disk: " in opening and "free there" in opening
    need = stated(opening)
    assert need == stated(line)
    snapshots = sorted(out.glob("fields/*.h5"))
    assert need["snapshot"][0] == len(snapshots) == 6
    assert need["checkpoint"][0] == 2  # at steps 4 and 8 of 9
    for what, files in (("snapshot", snapshots[:1]), ("fields file", [out / "fields.npz"]),
                        ("checkpoint", list((out / "checkpoints").glob("step_*/*")))):
        written = sum(f.stat().st_size for f in files)
        assert 0.9 * need[what][1] < written <= 1.1 * need[what][1], (what, written, need)


def test_a_run_too_big_for_the_disk_is_refused_unless_told_otherwise(tmp_path, monkeypatch):
    """check_need in process, with a disk that has 1 MB free."""
    from psph.parallel import world

    solo = world().split(world().rank)
    monkeypatch.setattr(disk, "free_bytes", lambda path: 10**6)
    items = [disk.Item("snapshot", 6, 1_460_000), disk.Item("checkpoint", 2, 720_000, at_once=2)]
    with pytest.raises(SetupError, match=r"needs about 10.2 MB \(6 snapshots of 1.46 MB, 2 "
                                         r"checkpoints of 720 kB\) and 1 MB is free there.*"
                                         r"output.check_disk = false"):
        disk.check_need(solo, tmp_path, items)
    line = disk.check_need(solo, tmp_path, items, check=False)
    assert line.startswith("disk: 6 snapshots of 1.46 MB, 2 checkpoints") and "1 MB free" in line
    assert disk.Item("checkpoint", 5, 10, at_once=2).describe() == \
        "5 checkpoints of 10 B (2 on disk at once)"
    assert disk.Item("checkpoint", 5, 10, at_once=2).peak == 20


def test_the_fault_hook_names_sites_ranks_and_steps(monkeypatch):
    monkeypatch.setenv(disk.FAULT_VARIABLE, "snapshot:4@1, summary")
    assert disk.injected("summary", 0) and disk.injected("summary", 1)
    assert disk.injected("snapshot", 1, step=4) and disk.injected("snapshot", 1, step=9)
    assert not disk.injected("snapshot", 1, step=3) and not disk.injected("snapshot", 0, step=4)
    assert not disk.injected("fields", 0) and not disk.injected(None, 0)
    monkeypatch.delenv(disk.FAULT_VARIABLE)
    assert not disk.injected("summary", 0)


def test_the_net_says_what_went_wrong_in_one_line():
    assert abort.exit_code(SetupError("x")) == 2 and abort.exit_code(OutputError("x")) == 4
    assert abort.exit_code(psph.errors.WatchdogError("x")) == 3
    assert abort.exit_code(MemoryError()) == 2 and abort.exit_code(KeyError("k")) == 1
    assert abort.cause(KeyError("k")) == "KeyError: 'k'"
    assert abort.cause(OutputError("rank 0: cannot\nwrite")) == "rank 0: cannot write"
    assert abort.cause(MemoryError()).startswith("out of memory; use a coarser dx")


def test_a_fault_in_a_serial_run_is_one_line_and_a_traceback_only_when_asked(tmp_path):
    """One rank: a bug (here a failing observer, planted through a wrapper) prints one
    line and exits 1; ``--debug`` or ``PSPH_DEBUG=1`` adds the traceback."""
    code = ("import sys, psph.cases.base as b, psph.__main__ as m\n"
            "def broken(sim, observers):\n"
            "    raise ZeroDivisionError('deliberate')\n"
            "b.run_loop = broken\n"
            "sys.exit(m.main(sys.argv[1:]))\n")
    args = ["laser_27k", *[a for s in SMALL for a in ("--set", s)]]
    for extra, env, traceback in (([], {}, False), (["--debug"], {}, True),
                                  ([], {"PSPH_DEBUG": "1"}, True)):
        proc = subprocess.run([sys.executable, "-c", code, *args, *extra], cwd=ROOT,
                              capture_output=True, text=True, env={**ENV, **env}, timeout=300)
        assert proc.returncode == 1
        lines = [x for x in proc.stderr.splitlines() if x.startswith("psph: error: ")]
        assert lines == ["psph: error: ZeroDivisionError: deliberate"], proc.stderr
        assert ("Traceback" in proc.stderr) == traceback


# --- under mpirun -n 2, in process -------------------------------------------------------
def shared_dir(comm, tmp_path) -> Path:
    return Path(comm.bcast(str(tmp_path) if comm.is_root else None))


CASES = [("output", 0), ("diagnostics:2", 0), ("snapshot@0", 0), ("snapshot@1", 1),
         ("snapshot:4", 0), ("xdmf", 0), ("checkpoint@0", 0), ("checkpoint:8@1", 1),
         ("checkpoint", 0), ("state:8", 0), ("fields", 0), ("summary", 0)]


@pytest.mark.mpi
@pytest.mark.parametrize("spec, rank", CASES, ids=[c[0] for c in CASES])
def test_a_full_disk_in_psph_run_raises_the_same_error_on_every_rank(comm, tmp_path,
                                                                     monkeypatch, spec, rank):
    out = shared_dir(comm, tmp_path) / "out"
    monkeypatch.setenv(disk.FAULT_VARIABLE, spec)
    scene = psph.load("laser_27k", SMALL + WRITES)
    message = None
    try:
        psph.run(scene, comm=comm, out=str(out))
    except OutputError as exc:
        message = str(exc)
    messages = comm.allgather(message)
    assert messages[0] is not None and len(set(messages)) == 1, messages
    assert messages[0].startswith(f"rank {rank}: ") and str(out) in messages[0]
    assert comm.bcast([str(p) for p in out.rglob("*.tmp")] if comm.is_root else None) == []
    assert not (out / "summary.json").exists()


@pytest.mark.mpi
def test_a_fault_of_root_only_writes_on_another_rank_changes_nothing(comm, tmp_path,
                                                                     monkeypatch):
    """``summary@1``: rank 1 writes no summary, so nothing fails."""
    out = shared_dir(comm, tmp_path) / "out"
    monkeypatch.setenv(disk.FAULT_VARIABLE, "summary@1,fields@1,output@1")
    result = psph.run(psph.load("laser_27k", SMALL), comm=comm, out=str(out))
    assert result["summary"]["removed_volume_pct"] >= 0 and (out / "summary.json").exists()


class Raises:
    def __init__(self, error):
        self.error = error

    def after_step(self, sim, row):
        if sim.step_index == 2:
            raise self.error


@pytest.mark.mpi
@pytest.mark.parametrize("net", [True, False], ids=["net", "no_net"])
def test_an_error_every_rank_raises_in_psph_run_is_raised_on_every_rank(comm, net):
    scene = psph.load("laser_27k", SMALL)
    with pytest.raises(LookupError, match="deliberate, on every rank"):
        psph.run(scene, comm=comm, observers=[Raises(LookupError("deliberate, on every rank"))],
                 abort_on_error=net)
    assert comm.sum(1) == comm.size  # and every rank goes on
