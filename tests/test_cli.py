"""The command line and the scene files: runs, validation and bad input."""

import json
import os
import pathlib
import subprocess
import sys

import pytest

from psph import scene

ROOT = pathlib.Path(__file__).resolve().parent.parent
ENV = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
       "OMPI_MCA_rmaps_base_oversubscribe": "1"}


def psph(*args, ranks=None, timeout=300):
    cmd = [sys.executable, "-m", "psph", *args]
    if ranks:
        cmd = ["mpirun", "-n", str(ranks)] + cmd
    return subprocess.run(cmd, cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=timeout)


def test_scene_runs_from_the_command_line_with_overrides(tmp_path):
    out = tmp_path / "r.json"
    proc = psph("run/gaussian_pulse.toml", "--scheme", "bsh", "--dx", "1", "--arrangement",
                "regular", "--kernel", "cubic_spline", "--h-over-dx", "1.25", "--integrator",
                "euler", "--chi", "0.1", "--json", str(out))
    assert proc.returncode == 0, proc.stderr
    r = json.loads(out.read_text())
    assert (r["scheme"], r["kernel"], r["h_over_dx"], r["dx"], r["arrangement"], r["integrator"]) == (
        "BSH", "cubic_spline", 1.25, 1.0, "regular", "euler")
    assert r["particles"] == 11**3 and r["steps"] == 2  # dt = 0.1 * 1^2 / 1
    assert "L2 error" in proc.stdout


def test_list_and_check():
    proc = psph("--list")
    assert proc.returncode == 0 and "gaussian_pulse" in proc.stdout
    proc = psph("gaussian_pulse", "--check")
    assert proc.returncode == 0 and "valid gaussian_pulse scene" in proc.stdout


@pytest.mark.parametrize(
    "args, message",
    [
        (["--set", "lattice.dxx=0.5"], "unknown key lattice.dxx (did you mean 'dx'?)"),
        (["--set", "numeric.scheme=BSH"], "unknown section [numeric] (did you mean 'numerics'?)"),
        (["--set", "lattice.dx='big'"], "lattice.dx = 'big' must be of type float"),
        (["--dx", "0.3"], "dx = 0.3 does not divide the box side x"),
        (["--dx", "-1"], "dx must be positive"),
        (["--scheme", "SPH"], "unknown scheme 'SPH'; choose one of BSH, PSE, RKPM, CSPM, ICSPM, FMFS"),
        (["--kernel", "gauss"], "unknown kernel 'gauss'; choose one of cubic_spline, wendland_quintic"),
        (["--set", "time.tf=0.05"], "tf = 0.05 must be after t0 = 0.1"),
        (["--arrangement", "random"], "unknown arrangement 'random'; choose one of regular, jittered"),
    ],
)
def test_bad_input_gives_one_message_and_status_2(args, message):
    proc = psph("gaussian_pulse", "--check", *args)
    assert proc.returncode == 2
    assert message in proc.stderr
    assert "Traceback" not in proc.stderr


def test_bad_input_exits_2_on_every_rank_at_once():
    proc = psph("gaussian_pulse", "--scheme", "SPH", ranks=2, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.count("psph: error: ") == 1
    assert "Traceback" not in proc.stderr


def test_unknown_scene_is_named():
    with pytest.raises(scene.SceneError, match="gaussian_puls'.*did you mean 'gaussian_pulse'"):
        scene.load("gaussian_puls")
