"""The cluster job scripts: valid bash, existing scenes, and a command that works."""

import re
import subprocess
from pathlib import Path

import pytest

from psph.studies.launch import mpi_env

ROOT = Path(__file__).resolve().parent.parent
SCRIPTS = sorted((ROOT / "slurm").glob("*.sbatch"))
ENV = mpi_env(RANKS=2)
ENV.pop("SLURM_JOB_ID", None)


@pytest.mark.parametrize("script", SCRIPTS + [ROOT / "slurm" / "run_scene.sh"],
                         ids=lambda p: p.name)
def test_scripts_are_valid_bash(script):
    assert subprocess.run(["bash", "-n", str(script)]).returncode == 0


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_job_scripts_run_existing_scenes_with_checkpoints_and_requeue(script):
    text = script.read_text()
    scene = re.search(r"run_scene\.sh (\S+) ", text).group(1)
    assert (ROOT / "psph" / "scenes" / f"{scene}.toml").exists()
    assert "#SBATCH --requeue" in text and "checkpoint_every" in text
    assert "--ntasks" in text and "--time" in text


@pytest.mark.slow
def test_run_scene_runs_and_restarts_a_tiny_scene(tmp_path):
    out = tmp_path / "o"
    cmd = ["bash", str(ROOT / "slurm" / "run_scene.sh"), "laser_27k", str(out),
           "--set", "domain.lx=20e-6", "--set", "domain.ly=20e-6", "--set", "domain.lz=20e-6",
           "--set", "time.end=10e-6", "--set", "effects.laser.end=10e-6",
           "--set", "output.checkpoint_every=4"]
    first = subprocess.run(cmd, cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=300)
    assert first.returncode == 0, first.stderr
    assert (out / "summary.json").exists() and (out / "checkpoints" / "latest").exists()
    again = subprocess.run(cmd, cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    assert "[psph] restarting from" in again.stdout
