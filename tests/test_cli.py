"""The command line and the scene files: runs, validation and bad input."""

import json
import pathlib
import subprocess
import sys

import pytest

from psph.config import scene
from psph.studies.launch import mpi_env

ROOT = pathlib.Path(__file__).resolve().parent.parent
ENV = mpi_env()


def psph(*args, ranks=None, timeout=300):
    cmd = [sys.executable, "-m", "psph", *args]
    if ranks:
        cmd = ["mpirun", "-n", str(ranks)] + cmd
    return subprocess.run(cmd, cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=timeout)


def test_scene_runs_from_the_command_line_with_overrides(tmp_path):
    out = tmp_path / "r.json"
    proc = psph("gaussian_pulse", "--scheme", "bsh", "--dx", "1", "--arrangement",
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
        (["--dx", "-1"], "lattice.dx = -1.0 must be a positive number"),
        (["--scheme", "SPH"], "numerics.scheme = 'SPH' is not known (did you mean 'BSH'?); "
                              "choose one of 'BSH', 'PSE', 'RKPM', 'CSPM', 'ICSPM', 'FMFS'"),
        (["--kernel", "gauss"], "numerics.kernel = 'gauss' is not known; choose one of "
                                "'cubic_spline', 'wendland_quintic'"),
        (["--set", "time.tf=0.05"], "time.tf = 0.05 must be after time.t0 = 0.1"),
        (["--arrangement", "random"], "lattice.arrangement = 'random' is not known; choose one "
                                      "of 'regular', 'jittered'"),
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


# --- the laser scene (case "sheet") ---------------------------------------------------
@pytest.mark.parametrize(
    "args, message",
    [
        (["--set", "effects.laser.powr=50"],
         "unknown key effects.laser.powr (did you mean 'power'?)"),
        (["--set", "effects.lazer.power=50"],
         "unknown effect [effects.lazer] (did you mean 'laser'?)"),
        (["--set", "domian.dx=5e-6"], "unknown section [domian] (did you mean 'domain'?)"),
        (["--set", "material.density='steel'"],
         "material.density = 'steel' must be of type float, not str"),
        (["--set", "numerics.accept_unstable=1"],
         "numerics.accept_unstable = 1 must be of type bool, not int"),
        (["--set", "material.density=0"], "material.density = 0.0 must be a positive number"),
        (["--set", "material.conductivity=-20"],
         "material.conductivity = -20.0 must be a positive number"),
        (["--set", "effects.laser.beam_radius=0"],
         "effects.laser.beam_radius = 0.0 must be a positive number"),
        (["--set", "material.initial_temperature=-5"],
         "material.initial_temperature = -5.0 K is not a temperature: it must be above 0 K"),
        (["--set", "effects.radiation.ambient=-1"],
         "effects.radiation.ambient = -1.0 K is not a temperature"),
        (["--dx", "3e-6"], "domain.dx = 3e-06 does not divide the box side x"),
        (["--scheme", "SPH"], "numerics.scheme = 'SPH' is not known (did you mean 'BSH'?); "
                              "choose one of 'BSH', 'PSE', 'RKPM', 'CSPM', 'ICSPM', 'FMFS'"),
        (["--set", "numerics.surface_scheme='RKPN'"], "numerics.surface_scheme = 'RKPN' is not known"),
        (["--kernel", "gauss"], "numerics.kernel = 'gauss' is not known; choose one of "
                                "'cubic_spline', 'wendland_quintic'"),
        (["--set", "effects.laser.start=100e-6", "--set", "effects.laser.end=50e-6"],
         "effects.laser.end = 5e-05 s must be after effects.laser.start = 0.0001 s"),
        (["--set", "effects.laser.profile='flat'"],
         "effects.laser.profile = 'flat' is not known; choose one of 'as_printed', 'normalised'"),
        (["--chi", "2.0"], "numerics.chi = 2.0 is above the stability limit chi <= "),
        (["--out", "/proc/psph-out"], "output.dir = '/proc/psph-out' cannot be written"),
        (["--out", "README.md/out"], "output.dir = 'README.md/out' cannot be created"),
        (["--set", "parallel.slab_axis=2"], "parallel.slab_axis = 2 is not known; choose one of 0, 1"),
        (["--set", "numerics.h_over_dx=0.4"], "numerics.h_over_dx = 0.4 gives a support 2h of at most dx"),
        (["--set", "effects.laser.offset_x=nan"], "effects.laser.offset_x = nan must be a finite number"),
        (["--set", "effects.laser.offset_y=150e-6"], "put the beam axis off the top face"),
        (["--set", "time.end=100.0", "--set", "effects.laser.end=100.0"], "time.end = 100.0 s needs"),
    ],
)
def test_bad_laser_scene_gives_one_message_and_status_2(args, message, tmp_path):
    scene_file = tmp_path / "laser.toml"
    scene_file.write_text((ROOT / "psph" / "scenes" / "laser_27k.toml").read_text().replace(
        'dir = "out/laser_27k"', f'dir = "{tmp_path / "out"}"'))
    proc = psph(str(scene_file), *args)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert message in proc.stderr
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert not (tmp_path / "out").exists()  # no partial output


def test_missing_required_values(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('schema_version = 1\ncase = "sheet"\n[domain]\nlx = 1e-4\n')
    proc = psph(str(bad), "--check")
    assert proc.returncode == 2 and "missing required key domain.dx (a float)" in proc.stderr
    bad.write_text('case = "sheet"\n[domain]\ndx = 5e-6\n')
    proc = psph(str(bad), "--check")
    assert proc.returncode == 2 and "missing required key schema_version" in proc.stderr


def test_bad_laser_scene_exits_2_on_every_rank_at_once(tmp_path):
    proc = psph("laser_27k", "--chi", "2.0", "--out", str(tmp_path / "o"), ranks=2, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.count("psph: error: ") == 1 and "Traceback" not in proc.stderr
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
def test_laser_scene_check_and_run_with_output(tmp_path):
    proc = psph("laser_27k", "--check")
    assert proc.returncode == 0 and "valid sheet scene; 26691 particles" in proc.stdout
    out = tmp_path / "o"
    proc = psph("laser_27k", "--scheme", "PSE", "--set", "time.end=20e-6", "--out", str(out),
                ranks=2, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "removed volume" in proc.stdout and "energy: absorbed" in proc.stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["ranks"] == 2 and summary["steps"] == 18
    rows = (out / "diagnostics.csv").read_text().splitlines()
    assert len(rows) == 1 + summary["steps"] and rows[0].startswith("step,time,removed_volume_pct")


def test_default_run_without_arguments(tmp_path):
    """``python -m psph`` alone runs the seed's laser case at 27k and prints a summary."""
    cmd = [sys.executable, "-m", "psph"]
    proc = subprocess.run(cmd, cwd=tmp_path, env=ENV, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("laser_27k: FMFS inside, PSE on surfaces")
    assert "particles 26691, steps 129" in proc.stdout
    assert (tmp_path / "out" / "laser_27k" / "summary.json").exists()


@pytest.mark.slow
def test_check_and_watchdog_under_mpirun(tmp_path):
    """The failure and validation paths are collective too: no rank may hang."""
    proc = psph("laser_27k", "--check", ranks=2, timeout=120)
    assert proc.returncode == 0 and "valid sheet scene; 26691 particles" in proc.stdout
    out = tmp_path / "o"
    proc = psph("laser_27k", "--out", str(out), "--set", "watchdog.max_temperature=400.0",
                ranks=2, timeout=120)
    assert proc.returncode == 3
    assert proc.stderr.count("psph: error: watchdog: step 1 ") == 1
    assert "Traceback" not in proc.stderr
    failure = json.loads((out / "failure.json").read_text())
    assert failure["step"] == 1 and failure["summary"]["ranks"] == 2
    assert (out / "fields_at_failure.npz").exists() and not (out / "summary.json").exists()


def test_overrides_can_complete_a_scene(tmp_path):
    scene_file = tmp_path / "partial.toml"
    scene_file.write_text('schema_version = 1\ncase = "sheet"\n[domain]\nlx = 20e-6\n'
                          'ly = 20e-6\nlz = 20e-6\n')
    proc = psph(str(scene_file), "--check", "--set", "domain.dx=5e-6")
    assert proc.returncode == 0, proc.stderr
    assert "valid sheet scene; 125 particles" in proc.stdout


def test_restart_without_a_checkpoint_is_bad_input(tmp_path):
    proc = psph("--restart", str(tmp_path))
    assert proc.returncode == 2 and "no complete checkpoint there" in proc.stderr
