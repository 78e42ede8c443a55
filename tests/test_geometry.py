"""Workpieces from mesh files and primitives (:mod:`psph.geometry`).

The inside test against exact answers (an aligned box, a rotated box, a sphere), the
surface checks, the sampled areas and normals against the mesh's, the labels of a part
against the box's, a box read as a mesh against the box, and the example part drilled.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from psph.geometry import labels
from psph.geometry import mesh as meshes
from psph.geometry.primitives import Part, box_corners, icosphere
from psph.geometry.solid import Solid
from psph.numerics.lattice import Lattice

ROOT = Path(__file__).resolve().parent.parent
BLADE = ROOT / "examples" / "parts" / "drill_blade.toml"


def _solid(corners, rotate=()):
    return Solid._placed(np.asarray(corners, float), (), rotate, (), False, "test")


def test_an_aligned_box_mesh_holds_exactly_the_box_lattice():
    """Columns and nodes exactly on the faces, edges and corners are inside (a closed
    set), as on the box lattice: 21 x 41 x 31 nodes, the lattice shifted by one node."""
    dx = 5e-6
    solid = _solid(box_corners((0, 0, 0), (100e-6, 200e-6, 150e-6)))
    lattice = solid.lattice(dx)
    assert lattice.counts == (23, 43, 33)
    mask = solid.mask(lattice).reshape(33, 43, 23)
    expected = np.zeros_like(mask)
    expected[1:-1, 1:-1, 1:-1] = True
    assert np.array_equal(mask, expected)


def test_a_rotated_box_mesh_matches_the_rotated_box_primitive():
    """The ray crossings of a tilted mesh and the exact inside test of the same tilted
    box agree on every node (no node lies within round-off of a tilted face)."""
    lo, hi = (0.0, 0.0, 0.0), (61e-6, 43e-6, 37e-6)
    rotate = (25.0, -10.0, 40.0)
    mesh = _solid(box_corners(lo, hi), rotate)
    primitive = Solid.from_parts((Part("box", lo=lo, hi=hi),), rotate)
    lattice = Lattice(tuple(np.full(3, -40e-6)), tuple(np.full(3, 100e-6)), 2e-6)
    a, b = mesh.mask(lattice), primitive.mask(lattice)
    assert a.sum() > 10_000 and np.array_equal(a, b)
    # the volume of the nodes inside against the box's, to the staircase's surface error
    assert abs(a.sum() * 8e-18 / (61 * 43 * 37e-18) - 1) < 0.02


def test_an_icosphere_holds_the_nodes_of_the_sphere_it_approximates():
    """Every node farther than the facets' sagitta from the sphere is classified as
    the exact sphere classifies it."""
    points, tri = icosphere(4)
    radius = 30e-6
    solid = _solid(radius * points[tri])
    lattice = solid.lattice(1e-6)
    mask = solid.mask(lattice)
    nx, ny, nz = lattice.counts
    g = np.arange(lattice.size)
    xyz = np.asarray(lattice.lo) + np.stack([g % nx, (g // nx) % ny, g // (nx * ny)], 1) * 1e-6
    r = np.linalg.norm(xyz, axis=1)
    sagitta = radius * (1 - np.cos(np.arcsin(np.linalg.norm(points[tri[0, 0]] - points[tri[0, 1]]) / 2))) * 1.5
    clear = np.abs(r - radius) > sagitta
    assert np.array_equal(mask[clear], (r <= radius)[clear])
    assert 0 < np.count_nonzero(~clear) < 0.1 * mask.sum()


def test_inverted_normals_are_flipped_and_reported():
    corners = box_corners((0, 0, 0), (1, 2, 3))[:, ::-1]
    s = meshes.closed_surface(corners.reshape(-1, 3), np.arange(36).reshape(-1, 3))
    assert s.flipped and s.volume == pytest.approx(6.0, rel=1e-14)
    assert not meshes.closed_surface(corners.reshape(-1, 3)[::-1].copy(),
                                     np.arange(36).reshape(-1, 3)).flipped


def test_a_float32_binary_stl_gives_the_ascii_file_s_particles(tmp_path):
    import meshio

    from psph.geometry.mesh import closed_surface

    corners = box_corners((0.0, 0.0, 0.0), (0.0613, 0.0431, 0.0377))  # mm
    surface = closed_surface(corners.reshape(-1, 3), np.arange(36).reshape(-1, 3))
    for binary in (False, True):
        meshio.write_points_cells(tmp_path / f"b{binary}.stl", surface.points,
                                  [("triangle", surface.triangles)], binary=binary)
    a = Solid.from_mesh(tmp_path / "bFalse.stl", "mm", (20.0, 0.0, 0.0))
    b = Solid.from_mesh(tmp_path / "bTrue.stl", "mm", (20.0, 0.0, 0.0))
    lattice = a.lattice(2e-6)
    assert np.abs(b.corners - a.corners).max() < 1e-11  # float32 noise, m
    assert np.array_equal(a.mask(lattice), b.mask(lattice))


def test_sampled_areas_add_up_to_the_mesh():
    """The blade (curved, tilted): every bit of the surface finds a particle, every
    boundary particle gets some of it, and the areas add up to the mesh's to round-off."""
    from psph.config import scene

    cfg = scene.load(str(BLADE)).config
    solid = cfg.domain.solid()
    lattice = cfg.domain.lattice()
    gid, area, normal, lost = solid.surface(lattice, solid.mask(lattice))
    assert lost == 0.0 and np.all(area > 0)
    assert area.sum() == pytest.approx(solid.area(), rel=1e-12)


def test_sampled_normals_of_a_sphere_are_radial():
    """Each boundary particle's normal against the radial direction at the particle:
    median 0.0054 rad, largest 0.016 rad measured (R = 20 dx)."""
    solid = Solid.from_parts((Part("sphere", centre=(0.0, 0.0, 0.0), radius=50e-6),))
    lattice = solid.lattice(2.5e-6)
    gid, area, normal, lost = solid.surface(lattice, solid.mask(lattice))
    xyz = np.asarray(lattice.lo) + lattice.indices(gid) * lattice.dx
    radial = xyz / np.linalg.norm(xyz, axis=1)[:, None]
    angle = np.arccos(np.clip((normal * radial).sum(1), -1.0, 1.0))
    assert np.median(angle) < 0.015 and angle.max() < 0.05
    assert lost == 0.0 and area.sum() == pytest.approx(solid.area(), rel=1e-12)


def test_a_box_with_a_hole_has_the_nodes_and_area_of_its_parts():
    """A difference of primitives: the particles are the box's nodes outside the open
    cylinder (its wall's nodes stay; the through-hole's ends are open), and the surface
    is the box's minus the hole's two discs plus the hole's wall: to 3e-4, as the
    samples cut by the rim (pieces of about dx^2/8) are kept or dropped whole
    (measured 1.5e-4)."""
    box = Part("box", lo=(0, 0, 0), hi=(100e-6, 200e-6, 150e-6))
    hole = Part("cylinder", operation="difference", centre=(50e-6, 100e-6, 75e-6),
                radius=20e-6, height=150e-6)
    solid = Solid.from_parts((box, hole))
    lattice = solid.lattice(5e-6)
    mask = solid.mask(lattice)
    xyz = np.asarray(lattice.lo) + lattice.indices(np.arange(lattice.size)) * 5e-6
    in_box = np.all((xyz > -1e-12) & (xyz < np.array([100e-6, 200e-6, 150e-6]) + 1e-12), 1)
    r2 = (xyz[:, 0] - 50e-6) ** 2 + (xyz[:, 1] - 100e-6) ** 2
    assert np.array_equal(mask, in_box & (r2 >= (20e-6) ** 2 * (1 - 1e-9)))
    _, area, _, lost = solid.surface(lattice, mask)
    exact = 2 * (100 * 200 + 100 * 150 + 200 * 150) - 2 * np.pi * 400 + 2 * np.pi * 20 * 150
    assert lost == 0.0 and area.sum() * 1e12 == pytest.approx(exact, rel=3e-4)


def test_a_part_s_labels_are_the_box_s_for_a_box():
    """Boundary particles are WALL, those on top of their columns SURFACE: for an aligned
    box part, exactly the box's initial labels."""
    from psph.geometry.workpiece import Part as Workpiece

    solid = Solid.from_parts((Part("box", lo=(0, 0, 0), hi=(40e-6, 30e-6, 20e-6)),))
    lattice = solid.lattice(5e-6)
    part = Workpiece(solid, lattice)
    gid = np.flatnonzero(part.mask)
    ijk = lattice.indices(gid)
    assert np.array_equal(part.labels(ijk), labels.initial_labels(ijk - 1, (9, 7, 5)))


def test_a_box_read_as_a_mesh_cools_like_the_box(tmp_path, comm):
    """The same box, as the box domain and as an STL part, its surface held cold: the
    same particles, held layer and rows, so the same temperatures to round-off (the
    positions differ by an ulp; measured 2e-16 relative)."""
    import meshio

    from psph.config import scene
    from psph.cases import base
    from psph.config.effects.fixed_temperature import FixedTemperatureParams
    from psph.studies.verification import only

    corners = box_corners((0, 0, 0), (0.05, 0.04, 0.03))  # mm
    surface = meshes.closed_surface(corners.reshape(-1, 3), np.arange(36).reshape(-1, 3))
    meshio.write_points_cells(tmp_path / "box.stl", surface.points,
                              [("triangle", surface.triangles)])
    common = ["numerics.walls='one_sided'", "numerics.volumes='full'", "time.end=2e-6",
              "material.initial_temperature=1300.0", 'output.dir=""',
              "numerics.truncated_rows='scheme'", "domain.dx=5e-6"]
    box = scene.load("laser_27k", common + ["domain.lx=50e-6", "domain.ly=40e-6",
                                            "domain.lz=30e-6"]).config
    part = replace(box, domain=replace(box.domain, lx=100e-6, ly=200e-6, lz=150e-6,
                                       mesh=str(tmp_path / "box.stl"), units="mm"))
    held = FixedTemperatureParams(surface=300.0)
    a = base.run(only(box, fixed_temperature=held), comm, keep_fields=True)["fields"]
    b = base.run(only(part, fixed_temperature=held), comm, keep_fields=True)["fields"]
    order = np.lexsort(np.round(b["position"] / 5e-6).T)
    assert np.abs(b["position"][order] - a["position"][np.lexsort(np.round(a["position"] / 5e-6).T)]).max() < 1e-18
    ta = a["temperature"][np.lexsort(np.round(a["position"] / 5e-6).T)]
    tb = b["temperature"][order]
    assert ta.min() < 1000.0  # it cooled
    assert np.abs(ta - tb).max() <= 1e-12 * 1300.0


def test_the_example_part_is_drilled_with_its_energy_closed(comm):
    """The blade, tilted 20 degrees, under the seed's beam: the hole goes through, the
    beam is absorbed on the tilted face, and the ledger closes to round-off (measured
    1.9e-16)."""
    from psph.config import scene
    from psph.cases import base

    cfg = scene.load(str(BLADE), ["time.end=40e-6", "effects.laser.end=40e-6",
                                  'output.dir=""']).config
    s = base.run(cfg, comm)["summary"]
    assert s["workpiece"]["unsampled_area"] == 0.0 and not s["workpiece"]["flipped"]
    assert s["full_penetration"] and s["labels"]["removed"] > 500
    assert s["energy"]["relative_residual"] < 1e-13


@pytest.mark.parametrize("path", sorted((ROOT / "examples" / "parts").glob("*.toml")),
                         ids=lambda p: p.name)
def test_the_shipped_part_scenes_set_up(path, comm):
    """Every scene under examples/parts/ reads its part and sets up; its particles are the
    part's nodes and its template rows the bulk."""
    from psph.config import scene
    from psph.cases import base

    case, sim = base.prepare(scene.load(str(path), ['output.dir=""']).config, comm)
    assert comm.sum(sim.particles.n_owned) == int(case.workpiece.mask.sum()) > 20_000
    assert comm.sum(int(sim.operator.uses_template.sum())) > 0.1 * comm.sum(sim.particles.n_owned)


def test_a_face_two_unions_share_counts_once():
    """Two boxes flush side by side: the fold's surface is one 30 x 20 x 10 box's."""
    solid = Solid.from_parts((Part("box", lo=(0, 0, 0), hi=(20e-6, 20e-6, 10e-6)),
                              Part("box", lo=(10e-6, 0, 0), hi=(30e-6, 20e-6, 10e-6))))
    lattice = solid.lattice(1e-6)
    _, area, _, lost = solid.surface(lattice, solid.mask(lattice))
    assert lost == 0.0 and area.sum() == pytest.approx(2200e-12, rel=1e-12)


def test_an_inverted_shell_is_a_cavity_only_inside_another():
    """A shell pointing inward inside a larger one is a cavity (kept); beside it, it is
    an inverted body and refused."""
    outer = box_corners((0, 0, 0), (10, 10, 10))
    inner = box_corners((4, 4, 4), (6, 6, 6))[:, ::-1]
    beside = box_corners((20, 0, 0), (22, 2, 2))[:, ::-1]
    for corners, ok in ((np.concatenate([outer, inner]), True),
                        (np.concatenate([outer, beside]), False)):
        tri = np.arange(corners.shape[0] * 3).reshape(-1, 3)
        if ok:
            s = meshes.closed_surface(corners.reshape(-1, 3), tri)
            assert s.volume == pytest.approx(1000 - 8) and not s.flipped
        else:
            with pytest.raises(ValueError, match="lies inside no other shell"):
                meshes.closed_surface(corners.reshape(-1, 3), tri)


def test_the_vertical_edges_of_a_diamond_are_kept():
    """A box turned 45 degrees about z, its vertical edges on lattice columns: the rays
    beside each edge find it (eight offsets), as the exact test does."""
    lo, hi = (0.0, 0.0, 0.0), (10 * 2**0.5 * 1e-6, 10 * 2**0.5 * 1e-6, 6e-6)
    centre = 0.5 * np.array(hi)
    mesh = _solid(box_corners(lo, hi) - centre, (0.0, 0.0, 45.0))
    primitive = Solid.from_parts((Part("box", lo=tuple(-centre), hi=tuple(centre)),),
                                 (0.0, 0.0, 45.0))
    lattice = Lattice((-12e-6, -12e-6, -5e-6), (12e-6, 12e-6, 5e-6), 1e-6)
    a, b = mesh.mask(lattice), primitive.mask(lattice)
    xyz = np.asarray(lattice.lo) + lattice.indices(np.arange(lattice.size)) * 1e-6
    corner = np.isclose(np.abs(xyz[:, 0]) + np.abs(xyz[:, 1]), 10e-6) & (
        np.isclose(xyz[:, 0], 0.0, atol=1e-12) | np.isclose(xyz[:, 1], 0.0, atol=1e-12)) & (
        np.abs(xyz[:, 2]) <= 3e-6 + 1e-12)
    assert corner.sum() == 4 * 7 and a[corner].all() and np.array_equal(a, b)


def test_a_mesh_given_with_set_is_found_from_the_working_directory(tmp_path, monkeypatch):
    import shutil

    from psph.config import scene

    shutil.copy(ROOT / "examples" / "parts" / "blade.stl", tmp_path / "part.stl")
    monkeypatch.chdir(tmp_path)
    cfg = scene.load("laser_27k", ["domain.mesh='part.stl'", "domain.units='mm'",
                                   "domain.lx=100e-6", "numerics.walls='one_sided'",
                                   "numerics.volumes='full'", "domain.dx=4e-6"]).config
    assert cfg.domain.mesh == str(tmp_path / "part.stl")


def test_a_ring_without_a_beam_reports_a_finite_removed_volume(comm):
    """The beam's axis misses a ring: the report's cylinder takes the part's height."""
    from psph.cases import base
    from psph.config.effects.fixed_temperature import FixedTemperatureParams
    from psph.studies.curved import sphere_config
    from psph.studies.verification import only

    cfg = sphere_config(2.5e-6, "particles")
    ring = (Part("cylinder", centre=(0.0, 0.0, 0.0), radius=30e-6, height=20e-6),
            Part("cylinder", operation="difference", centre=(0.0, 0.0, 0.0), radius=12e-6,
                 height=20e-6))
    cfg = replace(cfg, domain=replace(cfg.domain, parts=ring), time=replace(cfg.time, end=2e-6))
    s = base.run(only(cfg, fixed_temperature=FixedTemperatureParams(surface=300.0)),
                 comm)["summary"]
    assert s["removed_volume_pct"] == 0.0 and s["particles"] > 1000


def test_the_memory_estimate_counts_a_part_s_busiest_slab():
    """A sphere on 3 ranks: the middle slab holds more than a third; the estimate's
    count per slab (owned and ghost planes) is the exact count of its planes."""
    from psph.numerics import memory
    from psph.parallel.decomposition import SlabDecomposition

    solid = Solid.from_parts((Part("sphere", centre=(0.0, 0.0, 0.0), radius=30e-6),))
    lattice = solid.lattice(2e-6)
    nx, ny, nz = lattice.counts
    mask = solid.mask(lattice).reshape(nz, ny, nx)
    per_plane = mask.sum(axis=(0, 2))  # along y
    slabs = SlabDecomposition.for_lattice(lattice, 3, 1)
    ghost = 3  # 2h / dx at h = 1.5 dx
    exact = max(int(mask[:, max(0, b - ghost):e + ghost].sum())
                for b, e in zip(slabs.plane_begin, slabs.plane_end))
    assert memory.slab_particles(lattice, 3, 1, 1.5, per_plane) == exact > mask.sum() / 3 * 1.3


def test_overlapping_shells_are_refused_and_touching_ones_joined():
    """Shells that overlap have internal faces (their areas would be wrong): refused.
    Shells that only touch fill as their union."""
    lattice = Lattice((-2e-6,) * 3, (12e-6,) * 3, 1e-6)
    lower = box_corners((0, 0, 0), (10e-6, 10e-6, 5e-6))
    touching = _solid(np.concatenate([lower, box_corners((0, 0, 5e-6), (10e-6, 10e-6, 10e-6))]))
    assert touching.mask(lattice).sum() == 11**3
    overlapping = _solid(np.concatenate([box_corners((0, 0, 0), (10e-6, 10e-6, 6e-6)),
                                         box_corners((0, 0, 4e-6), (10e-6, 10e-6, 10e-6))]))
    with pytest.raises(ValueError, match="its shells overlap"):
        overlapping.mask(lattice)
