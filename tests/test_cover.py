"""What a part covers of the beam columns and of the cells (psph.geometry.cover).

Given a sphere or a cylinder of primitives on its bounding lattice, its centre off the
lattice, when each beam column takes the area of the part's shadow in its square and each
boundary cell the part's volume in it, then the columns add up to the exact shadow and
the cells to the exact volume, to the sampling's error, with nothing on a column or cell
that has no particle.
"""

import math

import numpy as np
import pytest

from psph.config import scene as scenes
from psph.geometry import workpiece
from psph.geometry.primitives import Part
from psph.geometry.solid import Solid

DX = 1.0


def placed(part):
    solid = Solid.from_parts([part])
    lattice = solid.lattice(DX)
    return workpiece.Part(solid, lattice)


@pytest.mark.parametrize("r", [5.0, 8.0])
def test_the_columns_carry_a_sphere_s_shadow_and_the_cells_its_volume(r):
    w = placed(Part("sphere", centre=(0.31, 0.17, 0.43), radius=r))
    nx, ny, nz = w.counts
    gid = np.flatnonzero(w.mask)
    cover = w._cover
    # measured: 1.1e-4 (r = 5) and 7.7e-6 (r = 8) of pi r^2, the 32 x 32 rays' sampling of
    # the rim (the bar for a part's absorbed power is 2e-3)
    assert cover.sum() == pytest.approx(math.pi * r * r, rel=3e-4)
    # nothing on a column without a particle (its share went to a neighbour's column)
    assert np.all(cover[w.column_tops < 0] == 0.0) and np.all(cover[w.column_tops >= 0] > 0)
    assert np.array_equal(w.column_area(gid), cover[gid % (nx * ny)])
    vol = w.own_volumes()
    # measured 5.0e-5 (r = 8) to 1.1e-4 (r = 5): 12^3 points a boundary cell
    assert vol.sum() == pytest.approx(4.0 / 3.0 * math.pi * r**3, rel=3e-4)
    assert np.all(vol[~w.mask] == 0.0) and np.all(vol[w.mask] > 0.0)


def test_a_cylinder_across_the_beam_casts_a_rectangle():
    r, length = 8.0, 32.0
    w = placed(Part("cylinder", centre=(0.31, 0.17, 0.43), radius=r, height=length, axis="x"))
    assert w._cover.sum() == pytest.approx(2 * r * length, rel=1e-12)


def test_own_volumes_need_a_part_of_primitives():
    with pytest.raises(ValueError, match="volumes = 'own' is for a part"):
        scenes.load("laser_27k", ["numerics.volumes=own", "numerics.walls=one_sided"])
