"""ParaView itself reads the XDMF series: every time step, with the diagnostics' counts.

Needs ``pvbatch`` and ``xvfb-run`` (Debian: paraview, python3-paraview, xvfb, xauth;
``run/test.sh`` installs them); skipped where they are missing.
"""

import shutil
import subprocess
from pathlib import Path

import pytest

import psph
from psph.parallel import world

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.skipif(not (shutil.which("pvbatch") and shutil.which("xvfb-run")),
                    reason="ParaView (pvbatch) or xvfb-run is not installed")
def test_paraview_opens_the_series_and_counts_match(tmp_path):
    scene = psph.load("laser_27k", ["time.end=40e-6", "effects.laser.end=40e-6",
                                    "numerics.scheme=PSE", "output.interval=10e-6"])
    psph.run(scene, world().split(world().rank), out=str(tmp_path / "o"))
    png = tmp_path / "last.png"
    for attempt in range(3):  # xvfb-run may hand over a display before Xvfb accepts on it
        proc = subprocess.run(["xvfb-run", "-a", "pvbatch",
                               str(ROOT / "tools" / "paraview_check.py"), str(tmp_path / "o"),
                               str(png)], capture_output=True, text=True, timeout=300)
        if "bad X server connection" not in proc.stderr + proc.stdout:
            break  # seen once in a loaded test run: the reading had passed, the window failed
    assert proc.returncode == 0, proc.stdout + proc.stderr
    lines = [l for l in proc.stdout.splitlines() if l.startswith("t = ")]
    assert len(lines) == 5 and all(l.endswith(" ok") for l in lines)
    assert "5 times, 0 mismatches" in proc.stdout
    assert png.stat().st_size > 10_000
