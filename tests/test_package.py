"""psph is a real package: a wheel carries the built-in scenes, and a non-editable install
runs them from any directory.

Given a wheel built with ``pip wheel --no-deps .``, then it contains every built-in
scene; and when it is installed into a new virtual environment (its dependencies taken
from this one's site-packages, which holds no psph of its own), then ``psph --list`` and
``psph laser_27k --check`` work from an empty directory, with the installed psph, not
the checkout's.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import venv
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SCENES = sorted(p.name for p in (ROOT / "psph" / "scenes").glob("*.toml"))


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    """``pip wheel --no-deps .`` on a copy of the checkout's package files (a build
    writes ``build/`` and ``*.egg-info`` where it runs)."""
    src = tmp_path_factory.mktemp("src")
    shutil.copytree(ROOT / "psph", src / "psph",
                    ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    out = tmp_path_factory.mktemp("wheel")
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps",
                           "--no-build-isolation", "-q", "-w", str(out), "."], cwd=src,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    (path,) = out.glob("psph-*.whl")
    return path


def test_the_wheel_contains_the_built_in_scenes(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    assert len(SCENES) >= 6
    assert {f"psph/scenes/{s}" for s in SCENES} <= set(names)
    materials = sorted(p.name for p in (ROOT / "psph" / "materials").glob("*.toml"))
    assert len(materials) >= 2 and {f"psph/materials/{m}" for m in materials} <= set(names)
    assert "psph/config/sheet.py" in names and "psph/physics/effects/base.py" in names
    assert not any(n.startswith(("tests/", "run/", "benchmarks/", "studies/", "tools/", "examples/")) for n in names)


def test_an_installed_psph_runs_its_scenes_from_any_directory(wheel, tmp_path):
    env_dir = tmp_path / "env"
    venv.create(env_dir, with_pip=False)
    python = env_dir / "bin" / "python"
    site = Path(subprocess.run([str(python), "-c", "import sysconfig; "
                                "print(sysconfig.get_paths()['purelib'])"],
                               capture_output=True, text=True, check=True).stdout.strip())
    # the dependencies, from this environment (a path line: its own .pth files, the
    # editable psph among them, are not read)
    (site / "dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    proc = subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install",
                           "--no-deps", "-q", str(wheel)], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    empty = tmp_path / "empty"
    empty.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    where = subprocess.run([str(python), "-c", "import psph; print(psph.__file__)"],
                           cwd=empty, env=env, capture_output=True, text=True, check=True)
    assert where.stdout.strip().startswith(str(env_dir))
    psph = env_dir / "bin" / "psph"
    listed = subprocess.run([str(psph), "--list"], cwd=empty, env=env, capture_output=True,
                            text=True, timeout=120)
    assert listed.returncode == 0, listed.stderr
    for scene in SCENES:
        assert scene.removesuffix(".toml") in listed.stdout
    assert str(env_dir) in listed.stdout  # the scenes are the installed package's own
    checked = subprocess.run([str(psph), "laser_27k", "--check"], cwd=empty, env=env,
                             capture_output=True, text=True, timeout=300)
    assert checked.returncode == 0, checked.stderr
    assert "valid sheet scene; 26691 particles" in checked.stdout
    assert list(empty.iterdir()) == []  # --check writes nothing
