"""The beam as rays on the lattice (psph.physics.rays): the trace alone, on lattices built
here (the scene's wiring is issue 23's next step).

Given a flat slab, a bundle at normal or inclined incidence deposits ``A(theta)`` of what
it emits, every ray hits once, and the ledger closes to round-off. Given a V-groove of 90
degrees carved in it, a vertical ray away from the apex reflects off both walls (two
hits) and the groove keeps ``1 - (1 - A)^2`` of it.
"""

import math

import numpy as np
import pytest

from psph.geometry import labels
from psph.numerics.lattice import Lattice
from psph.physics import rays
from psph.physics.normals import VoidNormals
from psph.physics.optics import fresnel_absorptivity

N = (81, 41, 21)  # nodes; dx = 1, the box [0, 80] x [0, 40] x [0, 20]
LO, HI = np.zeros(3), np.array([80.0, 40.0, 20.0])


def slab(carved=None):
    """``(solid, index, normals)`` of the box with ``carved`` (bool over the nodes) removed;
    the normals from the void's colour function (h = 1.5 dx)."""
    X, Y, Z = np.meshgrid(*(np.arange(n) for n in N), indexing="ij")
    ijk = np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1)
    gone = np.zeros(ijk.shape[0], dtype=np.bool_) if carved is None else carved(X, Y, Z).ravel()
    label = np.where(gone, labels.REMOVED, labels.INTERIOR).astype(np.int8)
    rows = np.flatnonzero(~gone)
    out = VoidNormals(Lattice((0.0, 0.0, 0.0), tuple(HI), 1.0), ijk, 1.5, "wendland_quintic",
                      False, mirrored=True)(label, rows)
    normals = np.full((ijk.shape[0], 3), np.nan)
    known = out[:, 3] > 0.0
    normals[rows[known]] = out[known, :3]
    solid = (~gone).reshape(N).astype(np.uint8)
    return solid, np.arange(ijk.shape[0]).reshape(N), normals


def run(bundle, solid, index, normals, fresnel=True, absorptivity=0.4, reflections=3):
    deposit = np.zeros(index.size)
    hits = np.zeros(bundle.power.size, dtype=np.int64)
    ledger = rays.trace(bundle.origins, bundle.direction, bundle.power, solid, index, normals,
                        LO, HI, 1.0, absorptivity, 3.0, 4.0, fresnel, reflections, 1e-9,
                        deposit, hits)
    return dict(zip(rays.LEDGER, ledger)), deposit, hits


@pytest.mark.parametrize("degrees", [0.0, 30.0, 45.0, 60.0])
def test_a_flat_face_absorbs_fresnels_share_at_any_incidence(degrees):
    """The face's exact normal, one hit a ray: absorbed / emitted = A(theta) to round-off
    (2e-15 measured), the Gaussian's rays carry ``pi r_b^2 I_0 / 2``, and the ledger
    closes (4e-15 measured)."""
    solid, index, normals = slab()
    th = math.radians(degrees)
    bundle = rays.gaussian_bundle((math.sin(th), 0.0, -math.cos(th)), (40.0, 20.0, 20.0),
                                  5.0, 1.0, 0.5, 21.0)
    ledger, deposit, hits = run(bundle, solid, index, normals)
    emitted = ledger["emitted"]
    assert emitted == pytest.approx(math.pi * 25.0 / 2.0, rel=1e-7)  # erf(3 sqrt 2)^2
    assert np.all(hits == 1)
    exact = fresnel_absorptivity(math.cos(th), 3.0, 4.0)
    assert abs(ledger["absorbed"] / emitted - exact) < 1e-13
    assert abs(emitted - ledger["absorbed"] - ledger["escaped"] - ledger["cut_off"]) \
        < 1e-14 * emitted
    assert deposit.sum() == pytest.approx(ledger["absorbed"], rel=1e-14)
    # the footprint on the face stretches by 1 / cos(theta) along x
    top = index[:, :, -1].ravel()
    x = np.repeat(np.arange(N[0]), N[1]).astype(float)
    w = deposit[top] / deposit[top].sum()
    spread = math.sqrt(np.sum(w * (x - np.sum(w * x)) ** 2))
    y = np.tile(np.arange(N[1]), N[0]).astype(float)
    across = math.sqrt(np.sum(w * (y - np.sum(w * y)) ** 2))
    assert spread / across == pytest.approx(1.0 / math.cos(th), rel=2e-2)


def test_a_v_groove_reflects_a_vertical_ray_off_both_walls():
    """Walls at 45 degrees: a vertical ray meets one at 45 degrees, goes across, meets the
    other and leaves upwards: two hits, ``1 - (1 - A)^2`` of it kept with a constant A.
    Rays within 3 dx of the apex or of the rims (where the smoothed normals round the
    edges off, and a ray there takes 1 or 3 hits) are left out."""
    solid, index, normals = slab(lambda X, Y, Z: Z > 5 + np.abs(X - 40))
    xs = np.concatenate([np.arange(28.25, 37.0, 0.5), np.arange(43.25, 52.0, 0.5)])
    origins = np.stack([xs, np.full_like(xs, 20.0), np.full_like(xs, 21.0)], axis=1)
    bundle = rays.Bundle(origins, np.array([0.0, 0.0, -1.0]), np.ones(xs.size))
    ledger, deposit, hits = run(bundle, solid, index, normals, fresnel=False, reflections=10)
    assert np.all(hits == 2)
    assert ledger["absorbed"] == pytest.approx(xs.size * (1.0 - 0.6**2), rel=1e-13)
    assert ledger["escaped"] == pytest.approx(xs.size * 0.6**2, rel=1e-13)


def test_a_ray_stops_after_its_reflections_and_books_the_rest_as_cut_off():
    solid, index, normals = slab(lambda X, Y, Z: Z > 5 + np.abs(X - 40))
    origins = np.array([[30.25, 20.0, 21.0]])
    bundle = rays.Bundle(origins, np.array([0.0, 0.0, -1.0]), np.ones(1))
    ledger, _, hits = run(bundle, solid, index, normals, fresnel=False, reflections=0)
    assert hits[0] == 1
    assert ledger["absorbed"] == pytest.approx(0.4) and ledger["cut_off"] == pytest.approx(0.6)
    assert ledger["escaped"] == 0.0
