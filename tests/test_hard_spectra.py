"""No growing modes on the hard clouds (issue 5, item 3).

Given the hard clouds of the issue, when every shipped scheme is assembled with its
shipped treatment, then no eigenvalue of the operator (ARPACK, rightmost) has a real
part above 1e-8 of its spectral radius. The clouds:

- the Gaussian-pulse cloud jittered by +-0.25 dx, outer layer fixed (so one-sided
  supports next to it), for every scheme, both kernels and h/dx in {1, 1.25, 1.5}
  (a cloud and seed that were not used to size the FMFS blend);
- the laser sheet with the cubic spline at h = 1.5 dx after material has been removed
  (rows cut by the hole), with mirror and with one-sided walls;
- the regular lattice, every scheme, both kernels and h/dx in {1, 1.25, 1.5} (one-sided
  rows at the fixed layer; the lattice PSE blend).

And, so that the clouds are shown to be hard and each fix to be needed: without any
treatment CSPM and ICSPM grow on the jittered cloud; without the FMFS blend CSPM, ICSPM
and RKPM grow in the bulk; without PSE on the one-sided rows CSPM and ICSPM with
h = 1.5 dx grow.
"""

import numpy as np
import pytest

from psph.config.pulse import GaussianPulse
from psph.numerics.coupling import AVERAGE_GROWS
from psph.numerics.kernels import KERNELS as _KERNELS
from psph.parallel import world
from psph.numerics.schemes import SCHEMES
from psph.studies.spectra import pulse_matrix, rightmost
from psph.studies.verification import config, only, simulation

SELF = world().split(world().rank)
ROUND_OFF = 1e-8
KERNELS = tuple(_KERNELS)
# (rightmost: no ARPACK convergence raises, so a test cannot pass on a partial answer)


def pulse_operator(scheme, kernel, h_over_dx, boundary_rows="PSE", stabilise=True,
                   half_width=2.0, seed=777, arrangement="jittered"):
    """The Gaussian-pulse operator, as its case assembles it, on its cloud (jittered by
    default), restricted to the updated rows (the fixed layer is a Dirichlet boundary)."""
    cfg = GaussianPulse.of(scheme=scheme, kernel=kernel, h_over_dx=h_over_dx, dx=0.25,
                           half_width=half_width, seed=seed, arrangement=arrangement,
                           boundary_rows=boundary_rows, stabilise=stabilise)
    return pulse_matrix(cfg, SELF)[0]


@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("h_over_dx", (1.0, 1.25, 1.5))
@pytest.mark.parametrize("scheme", SCHEMES)
def test_no_growing_mode_on_the_jittered_pulse_cloud(scheme, kernel, h_over_dx):
    assert rightmost(pulse_operator(scheme, kernel, h_over_dx)) <= ROUND_OFF


@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("scheme", ("CSPM", "ICSPM"))
def test_the_jittered_cloud_is_hard_without_the_treatments(scheme, kernel):
    raw = pulse_operator(scheme, kernel, 1.5, boundary_rows="scheme", stabilise=False)
    assert rightmost(raw) > 1e-2


@pytest.mark.parametrize("scheme, kernel, h_over_dx, threshold", [
    ("CSPM", "cubic_spline", 1.0, 1e-2), ("ICSPM", "wendland_quintic", 1.25, 1e-2),
    ("RKPM", "cubic_spline", 1.5, 1e-4)])
def test_without_the_blend_the_jittered_cloud_grows(scheme, kernel, h_over_dx, threshold):
    """With PSE on the one-sided rows (CSPM, ICSPM) or none needed (RKPM), only the
    blend stands between these operators and a growing mode."""
    assert rightmost(pulse_operator(scheme, kernel, h_over_dx, stabilise=False)) > threshold


@pytest.mark.parametrize("arrangement", ("jittered", "regular"))
@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("scheme", ("CSPM", "ICSPM"))
def test_without_pse_on_the_one_sided_rows_the_wide_support_grows(scheme, kernel, arrangement):
    """On the lattice too: the rows that a face cuts are what the sheet's one-sided walls
    give PSE."""
    a = pulse_operator(scheme, kernel, 1.5, boundary_rows="scheme", arrangement=arrangement)
    assert rightmost(a) > 1e-4


def sheet_after_removal(*overrides):
    """A small laser sheet stepped until material has been removed; its operator over
    the live rows."""
    cfg = config("laser_27k", "domain.lx=60e-6", "domain.ly=60e-6", "domain.lz=40e-6",
                 "time.end=40e-6", *overrides)
    _, sim = simulation(only(cfg, laser=True, removal=True), SELF)
    n = sim.particles.n_owned
    for _ in range(sim.steps):
        sim.step()
    live = np.flatnonzero(sim.operator.end > sim.operator.ptr[:-1])
    assert live.size < n  # material was removed, rows were cut
    return sim.operator.matrix()[live][:, live]


@pytest.mark.parametrize("walls", ("mirror", "one_sided"))
@pytest.mark.parametrize("scheme", SCHEMES)
def test_no_growing_mode_next_to_removed_material(scheme, walls):
    volumes = "cell" if walls == "mirror" else "full"
    a = sheet_after_removal(f"numerics.scheme={scheme}", "numerics.kernel=cubic_spline",
                            "numerics.h_over_dx=1.5", f"numerics.walls={walls}",
                            f"numerics.volumes={volumes}")
    assert rightmost(a) <= ROUND_OFF


@pytest.mark.parametrize("scheme", ("BSH", "PSE"))
def test_bsh_and_pse_rows_cut_by_the_hole_need_no_treatment(scheme):
    a = sheet_after_removal(f"numerics.scheme={scheme}", f"numerics.surface_scheme={scheme}",
                            "numerics.truncated_rows=scheme", "numerics.kernel=cubic_spline",
                            "numerics.h_over_dx=1.5")
    assert rightmost(a) <= ROUND_OFF


@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("h_over_dx", (1.0, 1.25, 1.5))
@pytest.mark.parametrize("scheme", SCHEMES)
def test_no_growing_mode_on_the_regular_lattice(scheme, kernel, h_over_dx):
    """The lattice's one-sided rows and its bulk (the PSE blend for the cubic spline at
    1.25 and 1.5 dx), with the exact one-sided band of ``near_faces``."""
    a = pulse_operator(scheme, kernel, h_over_dx, arrangement="regular")
    assert rightmost(a) <= ROUND_OFF


def intact_sheet(*overrides):
    """The operator of a 60 um cube of the laser sheet, before any removal."""
    cfg = config("laser_27k", "domain.lx=60e-6", "domain.ly=60e-6", "domain.lz=60e-6",
                 *overrides)
    return simulation(only(cfg), SELF)[1].operator.matrix()


@pytest.mark.parametrize("walls", ("mirror", "one_sided"))
@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("h_over_dx", (1.0, 1.25, 1.5))
@pytest.mark.parametrize("scheme", ("FMFS", "BSH"))
def test_no_growing_mode_with_the_pair_coupling(scheme, h_over_dx, kernel, walls):
    volumes = "cell" if walls == "mirror" else "full"
    a = intact_sheet(f"numerics.scheme={scheme}", f"numerics.kernel={kernel}",
                     f"numerics.h_over_dx={h_over_dx}", f"numerics.walls={walls}",
                     f"numerics.volumes={volumes}", "numerics.coupling=pairs")
    assert rightmost(a) <= ROUND_OFF  # measured at most 1.7e-16


@pytest.mark.parametrize("scheme", ("RKPM", "CSPM", "ICSPM"))
def test_the_pair_coupling_would_grow_the_corrected_schemes(scheme):
    """Why ``coupling = "auto"`` averages these schemes' conductances instead: measured
    +3.2e-3 (RKPM) and +5.6e-3 (CSPM, ICSPM) of the spectral radius with the pairs, none
    with the averaged conductances or each row its own weights."""
    args = (f"numerics.scheme={scheme}", "numerics.kernel=cubic_spline",
            "numerics.h_over_dx=1.5")
    assert rightmost(intact_sheet(*args, "numerics.coupling=pairs")) > 1e-3
    assert rightmost(intact_sheet(*args, "numerics.coupling=rows")) <= ROUND_OFF


@pytest.mark.parametrize("walls", ("mirror", "one_sided"))
@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("h_over_dx", (1.0, 1.25, 1.5))
@pytest.mark.parametrize("scheme", ("RKPM", "CSPM", "ICSPM"))
def test_no_growing_mode_with_the_averaged_conductances(scheme, h_over_dx, kernel, walls):
    volumes = "cell" if walls == "mirror" else "full"
    a = intact_sheet(f"numerics.scheme={scheme}", f"numerics.kernel={kernel}",
                     f"numerics.h_over_dx={h_over_dx}", f"numerics.walls={walls}",
                     f"numerics.volumes={volumes}", "numerics.coupling=average")
    if (scheme, kernel, h_over_dx, walls) in AVERAGE_GROWS:  # measured 2.7e-2
        assert rightmost(a) > 1e-2
        a = intact_sheet(f"numerics.scheme={scheme}", f"numerics.kernel={kernel}",
                         f"numerics.h_over_dx={h_over_dx}", f"numerics.walls={walls}",
                         f"numerics.volumes={volumes}")  # "auto": each row its own weights
    assert rightmost(a) <= ROUND_OFF
