"""Runs under ``mpirun -n 2`` (marked ``mpi``): rank-count invariance and the halo."""

import numpy as np
import pytest
from pairs import reference_pairs

from psph.cases.gaussian_pulse import GaussianPulse, run
from psph.numerics.lattice import Lattice
from psph.numerics.neighbours import build_neighbor_list
from psph.parallel import distribute_lattice
from psph.numerics.schemes import SCHEMES

pytestmark = pytest.mark.mpi


def compare_with_one_rank(comm, config):
    """Run on all ranks and on each rank alone; compare by global id on rank 0."""
    many = run(config, comm, keep_field=True)
    gid, temp = comm.gather_by_gid(many["gid"], many["temperature"])
    solo = run(config, comm.split(comm.rank), keep_field=True)
    ok = True
    if comm.is_root:
        ok = np.array_equal(gid, solo["gid"]) and (
            np.abs(temp - solo["temperature"]).max() <= 1e-12 * np.abs(solo["temperature"]).max()
        )
        ok = ok and abs(many["L2"] - solo["L2"]) <= 1e-12 * solo["L2"]
    return comm.all(ok)


@pytest.mark.parametrize("scheme", SCHEMES)
def test_every_scheme_matches_one_rank(comm, scheme):
    assert compare_with_one_rank(comm, GaussianPulse.of(scheme=scheme, dx=0.5, arrangement="jittered"))


@pytest.mark.parametrize("axis", [0, 2])
def test_benchmark_matches_one_rank_at_dx_quarter(comm, axis):
    assert compare_with_one_rank(comm, GaussianPulse.of(scheme="FMFS", dx=0.25, slab_axis=axis))


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_every_neighbour_across_the_cut_is_found(comm, axis):
    lat = Lattice((0, 0, 0), (1.0, 0.9, 0.8), 0.1, jitter=0.25, seed=3)
    radius = 0.3
    particles, _, _ = distribute_lattice(lat, comm, axis, radius)
    nl = build_neighbor_list(particles.positions, particles.n_owned, radius, particles.gid, lat)
    mine = {int(particles.gid[i]): sorted(particles.gid[nl.row(i)].tolist())
            for i in range(particles.n_owned)}
    pos, gid, _ = lat.generate()
    keys = sorted(mine)
    ref = reference_pairs(pos, keys, radius)  # gid is the index of generate()
    ok = all(ref[k] == mine[g] for k, g in enumerate(keys))
    owned = comm.sum(particles.n_owned)
    assert comm.all(ok) and owned == lat.size
    assert comm.all(particles.n_ghost > 0)


def test_halo_update_copies_the_owners_values(comm):
    lat = Lattice((0, 0, 0), (1.0, 1.0, 1.0), 0.1, jitter=0.25)
    particles, halo, _ = distribute_lattice(lat, comm, 0, 0.3)
    field = np.full(particles.n_local, np.nan)
    field[: particles.n_owned] = np.sin(particles.gid[: particles.n_owned])
    halo.update(field)
    assert comm.all(np.array_equal(field, np.sin(particles.gid)))


@pytest.mark.parametrize("axis", [0, 1])
def test_laser_case_with_the_beam_on_a_rank_cut_matches_one_rank(comm, axis):
    import psph
    from psph.studies.compare import beam_on_cut, compare_with_one_rank

    config = psph.load("laser_27k", [f"parallel.slab_axis={axis}"]).config
    report = compare_with_one_rank(beam_on_cut(config, comm.size), comm)
    assert report["removed"] > 100
    assert report["same_gid"] and report["same_labels"] and report["same_removal_times"]
    assert report["same_label_counts_every_step"]
    assert report["max_relative_temperature_difference"] <= 1e-12


@pytest.mark.parametrize("model", ["melt", "vaporisation"])
def test_removal_models_with_the_beam_on_a_rank_cut_match_one_rank(comm, model):
    """The excess enthalpy of a removed particle goes to neighbours on other ranks too."""
    import psph
    from psph.studies.compare import beam_on_cut, compare_with_one_rank

    config = psph.load("laser_27k", [
        "material.solidus_temperature=1658", "material.liquidus_temperature=1723",
        "material.latent_heat_fusion=2.7e5", "material.boiling_temperature=3090",
        "material.latent_heat_vaporisation=7.45e6", "effects.enthalpy.latent_heat=true",
        f"effects.removal.model={model}", "time.end=80e-6"]).config
    report = compare_with_one_rank(beam_on_cut(config, comm.size), comm)
    assert report["removed"] > 30
    assert report["same_gid"] and report["same_labels"] and report["same_removal_times"]
    assert report["same_label_counts_every_step"]
    # the shares are summed in another order across the cut: round-off only
    assert report["max_relative_temperature_difference"] <= 1e-12


@pytest.mark.parametrize("excess, cut_flux", [("down", "particle"), ("neighbours", "particle"),
                                              ("down", "spread")])
def test_flux_images_and_the_front_on_a_rank_cut_match_one_rank(comm, excess, cut_flux):
    """The top face's flux shares reach rows on the other rank, so do the cut face's
    (``cut_flux = "spread"``: the absorbers' planes go through the halo, their totals come
    back), and the front's cascade flags go through the halo: the same run as on one
    rank."""
    import psph
    from psph.studies.compare import beam_on_cut, compare_with_one_rank

    config = psph.load("laser_27k", [
        "material.solidus_temperature=1658", "material.liquidus_temperature=1723",
        "material.latent_heat_fusion=2.7e5", "effects.enthalpy.latent_heat=true",
        "effects.removal.model=melt", "numerics.surface_flux=images",
        f"effects.removal.excess={excess}", "effects.laser.power=400", "time.end=40e-6",
        f"numerics.cut_flux={cut_flux}",
        "effects.laser.end=40e-6"]).config
    report = compare_with_one_rank(beam_on_cut(config, comm.size), comm)
    assert report["removed"] > 30
    assert report["same_gid"] and report["same_labels"]
    # the cascade places a removal within its step from the fields: round-off of the step
    assert report["max_removal_time_difference"] <= 1e-12 * config.time.end
    assert report["same_label_counts_every_step"]
    # the shares are summed in another order across the cut: round-off only
    assert report["max_relative_temperature_difference"] <= 1e-12


@pytest.mark.parametrize("scheme, axis", [("RKPM", 0), ("CSPM", 1)])
def test_averaged_conductances_across_the_cut_match_one_rank(comm, scheme, axis):
    """The pairs with a ghost take their mean conductance from the ghost's owner, also
    as the hole opens rows on both sides of the cut."""
    import psph
    from psph.studies.compare import beam_on_cut, compare_with_one_rank

    config = psph.load("laser_27k", [f"parallel.slab_axis={axis}", f"numerics.scheme={scheme}",
                                     "time.end=60e-6"]).config
    assert config.numerics.coupling == "auto"  # "average" for the corrected schemes
    report = compare_with_one_rank(beam_on_cut(config, comm.size), comm)
    assert report["removed"] > 100
    assert report["same_gid"] and report["same_labels"] and report["same_removal_times"]
    assert report["same_label_counts_every_step"]
    # bitwise: the averaged operator is the same bits on any rank count, and each
    # particle's update reads only its own row
    assert report["max_relative_temperature_difference"] == 0.0


def test_a_mesh_part_drilled_on_the_cut_matches_one_rank(comm):
    """The tilted blade from its STL file, the beam on the cut: the part's mask, labels,
    sampled areas and normals, template and one-sided rows are the same on any rank
    count, so the run is bitwise."""
    from pathlib import Path

    import psph
    from psph.studies.compare import beam_on_cut, compare_with_one_rank

    scene = Path(__file__).resolve().parent.parent / "examples" / "parts" / "drill_blade.toml"
    config = psph.load(str(scene), ["time.end=40e-6", "effects.laser.end=40e-6"]).config
    report = compare_with_one_rank(beam_on_cut(config, comm.size), comm)
    assert report["removed"] > 500
    assert report["same_gid"] and report["same_labels"] and report["same_removal_times"]
    assert report["same_label_counts_every_step"]
    assert report["max_relative_temperature_difference"] == 0.0


def test_a_blow_up_on_one_rank_stops_every_rank_with_the_same_message(comm):
    """The watchdog's flag travels in the step's one sum: every rank raises, none hangs,
    and every rank reports the same particle."""
    import psph
    from psph.errors import WatchdogError

    config = psph.load("laser_27k", ["numerics.chi=2.0", "numerics.accept_unstable=true",
                                     "numerics.scheme=PSE", 'output.dir=""']).config
    with pytest.raises(WatchdogError) as info:
        psph.run(config, comm)
    messages = comm.allgather(str(info.value))
    assert all(m == messages[0] for m in messages) and "particle gid" in messages[0]


def test_the_stable_step_does_not_depend_on_the_rank_count(comm):
    """The power method starts from a hash of the global ids: 2 ranks give 1 rank's
    estimate to round-off (the sums over ranks are split differently)."""
    import psph

    config = psph.load("laser_27k", ['output.dir=""']).config
    many = psph.prepare(config, comm)[1].stability
    solo = psph.prepare(config, comm.split(comm.rank))[1].stability
    assert abs(many["power_estimate"] - solo["power_estimate"]) <= 1e-10 * solo["power_estimate"]
    assert many["gershgorin_bound"] == solo["gershgorin_bound"]


def test_a_pulse_step_above_the_limit_is_refused_on_every_rank(comm):
    """The limit is a collective figure: every rank raises the same message, none hangs;
    and with auto_chi every rank runs at the same lowered chi as one rank does."""
    from psph.cases.gaussian_pulse import GaussianPulse, run
    from psph.errors import UnstableStep

    with pytest.raises(UnstableStep) as refused:
        run(GaussianPulse.of(dx=1.0, chi=5.0), comm)
    messages = comm.allgather(str(refused.value))
    assert len(set(messages)) == 1
    many = run(GaussianPulse.of(dx=1.0, chi=5.0, auto_chi=True), comm)
    solo = run(GaussianPulse.of(dx=1.0, chi=5.0, auto_chi=True), comm.split(comm.rank))
    assert many["stability"]["chi"] == solo["stability"]["chi"]
    assert abs(many["L2"] - solo["L2"]) <= 1e-12 * solo["L2"]


@pytest.mark.parametrize("method", ["labels", "void"])
def test_cone_normals_do_not_depend_on_the_rank_count(comm, method):
    """The carved cone's wall normals on 2 ranks are one rank's, bit for bit: the ghosts
    see the SURFACE labels their owners opened (once they did not, and the labels'
    colour function tilted the normals next to the cut)."""
    from psph.studies.verification import cone_normals

    many = np.sort(np.concatenate(comm.gather(cone_normals(comm, 45.0, method=method)["n_z"])
                                  or [np.zeros(0)]))
    solo = np.sort(cone_normals(comm.split(comm.rank), 45.0, method=method)["n_z"])
    assert comm.all(not comm.is_root or np.array_equal(many, solo))


def test_a_sphere_under_the_beam_across_the_cut_matches_one_rank(comm):
    """The sphere's pooled shares (every rank's rows, one pool) and its rows' feet on the
    exact surface: the run on 2 ranks is one rank's, and its power is the beam's."""
    from psph.studies import curved
    from psph.studies.compare import compare_with_one_rank

    report = compare_with_one_rank(curved.sphere_beam_config(5e-6), comm)
    assert report["same_gid"] and report["same_labels"]
    # the pool's sum is taken in another order across the cut: round-off only
    assert report["max_relative_temperature_difference"] <= 1e-12
