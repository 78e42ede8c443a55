"""The averaged conductances (``numerics.coupling = "average"``, psph/numerics/coupling.py) as an
operator invariant, their choice by ``"auto"``, and their exchange on three ranks (a
middle rank with two peers, whose ghost blocks do not start at the first ghost)."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from psph.numerics import coupling
from psph.config.sheet import SheetNumerics
from psph.parallel import world
from psph.studies.launch import mpi_env
from psph.studies.verification import config, only, simulation

SELF = world().split(world().rank)
ROOT = Path(__file__).resolve().parent.parent


def pairs(op, volume, values):
    """``(row, column, V_row * values)`` of every used slot."""
    slots, rows = op.entries()
    cols = op.col[slots].astype(np.int64)
    return rows, cols, volume[rows] * values[slots]


@pytest.mark.parametrize("scheme, walls", [("RKPM", "mirror"), ("CSPM", "one_sided")])
def test_every_pair_holds_the_mean_of_its_rows_own_conductances(scheme, walls):
    """After the hole has opened (rows rebuilt and averaged many times), every pair's
    conductance is the same bits from both rows and equals the mean of the two rows'
    own conductances (template off: the template snaps the bulk rows to the centre
    row's weights, symmetric to ~1e-14 only)."""
    volumes = "cell" if walls == "mirror" else "full"
    cfg = only(config("laser_27k", "domain.lx=60e-6", "domain.ly=60e-6", "domain.lz=40e-6",
                      "time.end=60e-6", f"numerics.scheme={scheme}",
                      f"numerics.walls={walls}", f"numerics.volumes={volumes}",
                      "numerics.template=false"), laser=True, removal=True)
    case, sim = simulation(cfg, SELF)
    for _ in range(sim.steps):
        sim.step()
    op, volume = sim.operator, sim.particles.volume
    assert op.coupling == "average" and int(np.sum(case.label == 3)) > 30  # removed
    rows, cols, g = pairs(op, volume, op.weights())
    _, _, own = pairs(op, volume, op.own)
    key = rows * op.n_rows + cols
    order = np.argsort(key)
    reverse = np.searchsorted(key[order], cols * op.n_rows + rows)
    assert np.array_equal(key[order][reverse], cols * op.n_rows + rows)  # every reverse
    partner = order[reverse]
    np.testing.assert_array_equal(g, g[partner])  # bitwise symmetric
    # V_i (G / V_i) gives G back to an ulp (the volumes are dx^3 times powers of two)
    np.testing.assert_allclose(g, 0.5 * (own + own[partner]), rtol=2.3e-16, atol=0)


def test_auto_averages_the_corrected_schemes_except_where_that_grows():
    def num(**kw):
        return SheetNumerics(**kw)

    assert coupling.resolve("auto", num(scheme="FMFS")) == "pairs"
    for scheme in ("RKPM", "CSPM", "ICSPM"):
        assert coupling.resolve("auto", num(scheme=scheme)) == "average"
    grows = num(scheme="RKPM", kernel="cubic_spline", h_over_dx=1.25, walls="one_sided",
                volumes="full")
    assert (grows.scheme, grows.kernel, grows.h_over_dx, grows.walls) in coupling.AVERAGE_GROWS
    assert coupling.resolve("auto", grows) == "rows"
    assert "grows a mode" in coupling.growth_warning("average", grows)
    assert coupling.growth_warning("auto", grows) is None


THREE_RANKS = """
import psph
from psph.parallel import world
from psph.studies.compare import beam_on_cut, compare_with_one_rank
comm = world()
cfg = psph.load("laser_27k", ["numerics.scheme={scheme}", "time.end=60e-6"]).config
report = compare_with_one_rank(beam_on_cut(cfg, comm.size), comm)
if comm.is_root:
    print(report["removed"], report["same_labels"], report["same_removal_times"],
          report["max_relative_temperature_difference"])
"""


def test_three_ranks_match_one_rank_bitwise():
    """The middle rank has two peers: each pair with a ghost finds its slot through the
    right block."""
    env = mpi_env()
    out = subprocess.run(["mpirun", "-n", "3", sys.executable, "-c",
                          THREE_RANKS.format(scheme="ICSPM")], cwd=ROOT, env=env,
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    removed, labels, times, difference = out.stdout.split()
    assert int(removed) > 100 and labels == times == "True"
    assert float(difference) == 0.0  # each particle's update reads only its own row
