"""The consistency table of docs/schemes (shared/docs/schemes.md), cell by cell.

Interior particles (at least 2h from every face) of a regular and a jittered
(+-0.25 dx) lattice, h/dx in {1.25, 1.5}, both kernels. "exact" means within 1e-8
relative; "no" means the error is clearly above round-off (> 1e-6); "close" means
within 2% on the regular lattice.

Relative errors: for the quadratic field (Laplacian 12) |lap - 12| / 12; for the
constant and linear fields (Laplacian 0) |lap| / sum_j |w_ij (T_j - T_i)|, i.e. against
the size of the terms that must cancel.
"""

import numpy as np
import pytest

from psph.numerics import kernels
from psph.numerics.lattice import Lattice
from psph.numerics.neighbours import build_neighbor_list
from pairs import reference_list
from psph.numerics.operator import assemble_operator
from psph.numerics.schemes import SCHEMES

EXACT, NO, CLOSE = "exact", "no", "close"
# scheme: (constant, linear jittered, quadratic regular, quadratic jittered)
TABLE = {
    "BSH": (EXACT, NO, CLOSE, NO),
    # psph's PSE is normalised to the regular lattice's discrete second moment
    # (docs/numerics.md): quadratics come out exact there (5e-15 measured)
    "PSE": (EXACT, NO, EXACT, NO),
    "RKPM": (EXACT, EXACT, NO, NO),
    "CSPM": (EXACT, EXACT, EXACT, NO),
    "ICSPM": (EXACT, EXACT, EXACT, EXACT),
    "FMFS": (EXACT, EXACT, EXACT, EXACT),
}
DX = 0.1
HALF = 0.6


def bsh_lattice_deviation(h_over_dx, kernel):
    """BSH's relative Laplacian error for quadratics on the unit lattice, computed
    directly from its discrete second moment: sum_j 2 |W'|/r x_j^2 / 2 - 1."""
    kid = kernels.kernel_id(kernel)
    m = 4
    k = np.arange(-m, m + 1)
    g = np.stack(np.meshgrid(k, k, k, indexing="ij"), -1).reshape(-1, 3).astype(float)
    r = np.linalg.norm(g, axis=1)
    g, r = g[r > 0], r[r > 0]
    dwr = np.array([kernels.dw_over_r(x, h_over_dx, kid) for x in r])
    return np.sum(-2 * dwr * g[:, 0] ** 2) / 2 - 1


_cache = {}


def cloud(jitter, h_over_dx):
    key = (jitter, h_over_dx)
    if key not in _cache:
        lat = Lattice((-HALF,) * 3, (HALF,) * 3, DX, jitter=jitter, seed=2024)
        pos, gid, _ = lat.generate()
        h = h_over_dx * DX
        nl = build_neighbor_list(pos, len(pos), 2 * h, gid, lat)
        interior = np.all(np.abs(pos) < HALF - 2 * h - 1e-9, axis=1)
        _cache[key] = (pos, nl, interior, h)
    return _cache[key]


def fields(pos):
    x, y, z = pos.T
    return {
        "constant": (np.full(len(pos), 3.0), 0.0),
        "linear": (1 + 2 * x - 3 * y + 0.5 * z, 0.0),
        "quadratic": (x * x + 2 * y * y + 3 * z * z + x * y - y * z + 0.3 * x * z + x, 12.0),
    }


def relative_errors(scheme, kernel, jitter, h_over_dx):
    pos, nl, interior, h = cloud(jitter, h_over_dx)
    op = assemble_operator(pos, np.full(len(pos), DX**3), nl, scheme, kernel, h, DX)
    assert op.fallback_rows.size == 0
    out = {}
    for name, (f, exact) in fields(pos).items():
        lap = op.apply(f, np.zeros(len(pos)))
        if exact:
            rel = np.abs(lap - exact) / exact
        else:
            terms = np.abs(op.weights() * (f[op.col] - np.repeat(f[: len(pos)], np.diff(op.ptr))))
            scale = np.add.reduceat(terms, op.ptr[:-1]) + 1e-300
            rel = np.abs(lap) / scale
        out[name] = rel[interior].max()
    return out


def judge(cell, rel, scheme, kernel, h_over_dx):
    if cell == EXACT:
        assert rel < 1e-8
    elif cell == NO:
        assert rel > 1e-6
    else:  # only BSH on the regular lattice: its error is its discrete second moment's
        # deviation, exactly (6.2e-4 to 2.07e-2 over the kernels and h: that number, to 1e-6)
        assert scheme == "BSH"
        assert rel == pytest.approx(abs(bsh_lattice_deviation(h_over_dx, kernel)), rel=1e-6)


@pytest.mark.parametrize("h_over_dx", [1.25, 1.5])
@pytest.mark.parametrize("kernel", list(kernels.KERNELS))
@pytest.mark.parametrize("scheme", SCHEMES)
def test_consistency_table(scheme, kernel, h_over_dx):
    constant, linear_jit, quad_reg, quad_jit = TABLE[scheme]
    regular = relative_errors(scheme, kernel, 0.0, h_over_dx)
    jittered = relative_errors(scheme, kernel, 0.25, h_over_dx)
    # constants: exact on both clouds; linear fields: exact on the regular lattice for all
    judge(constant, regular["constant"], scheme, kernel, h_over_dx)
    judge(constant, jittered["constant"], scheme, kernel, h_over_dx)
    judge(EXACT, regular["linear"], scheme, kernel, h_over_dx)
    judge(linear_jit, jittered["linear"], scheme, kernel, h_over_dx)
    judge(quad_reg, regular["quadratic"], scheme, kernel, h_over_dx)
    judge(quad_jit, jittered["quadratic"], scheme, kernel, h_over_dx)


@pytest.mark.parametrize("h_over_dx", [1.25, 1.5])
@pytest.mark.parametrize("kernel", list(kernels.KERNELS))
def test_icspm_equals_cspm_on_the_regular_lattice(kernel, h_over_dx):
    """Where the support is full and symmetric, G = R = 0 and ICSPM is CSPM. (Rows
    with one-sided supports near the faces differ; the Gaussian-pulse test checks the
    whole benchmark, where those rows carry a field of 1e-19.)"""
    pos, nl, interior, h = cloud(0.0, h_over_dx)
    vol = np.full(len(pos), DX**3)
    f = np.exp(-np.sum(pos**2, axis=1) / 0.1)
    a = assemble_operator(pos, vol, nl, "CSPM", kernel, h, DX).apply(f, np.zeros(len(pos)))
    b = assemble_operator(pos, vol, nl, "ICSPM", kernel, h, DX).apply(f, np.zeros(len(pos)))
    assert np.abs(a - b)[interior].max() <= 1e-10 * np.abs(a[interior]).max()
    # ...but not on the jittered cloud
    pos, nl, _, h = cloud(0.25, h_over_dx)
    f = np.exp(-np.sum(pos**2, axis=1) / 0.1)
    a = assemble_operator(pos, vol, nl, "CSPM", kernel, h, DX).apply(f, np.zeros(len(pos)))
    b = assemble_operator(pos, vol, nl, "ICSPM", kernel, h, DX).apply(f, np.zeros(len(pos)))
    assert np.abs(a - b).max() > 1e-6 * np.abs(a).max()


def test_bsh_and_pse_are_symmetric_so_they_conserve_energy():
    pos, nl, _, h = cloud(0.25, 1.5)
    vol = np.full(len(pos), DX**3)
    f = np.random.default_rng(1).normal(size=len(pos))
    for scheme in ("BSH", "PSE"):
        lap = assemble_operator(pos, vol, nl, scheme, "wendland_quintic", h, DX).apply(
            f, np.zeros(len(pos)))
        assert abs(np.sum(vol * lap)) < 1e-12 * np.sum(vol * np.abs(lap))


@pytest.mark.parametrize("scheme", ["RKPM", "CSPM", "ICSPM", "FMFS"])
def test_singular_correction_matrices_fall_back_to_pse(scheme):
    """A particle with neighbours only along a line has singular correction matrices."""
    rng = np.random.default_rng(5)
    blob = rng.uniform(-0.3, 0.3, size=(400, 3))
    line = np.array([[2.0 + 0.1 * k, 0.0, 0.0] for k in range(5)])
    pos = np.concatenate([blob, line])
    nl = reference_list(pos, len(pos), 0.3)  # not a lattice: the brute-force lists
    op = assemble_operator(pos, np.full(len(pos), 1e-3), nl, scheme, "wendland_quintic", 0.15, 0.1)
    fell_back = set(op.fallback_rows.tolist())
    assert set(range(400, 405)) <= fell_back
    assert op.summary()["fallback"] == len(fell_back)
    assert np.all(np.isfinite(op.val))
    assert not np.isfinite(op.cond[400:405]).any()
    f = rng.normal(size=len(pos))
    assert np.all(np.isfinite(op.apply(f, np.zeros(len(pos)))))


def test_ill_conditioned_rows_fall_back_at_the_chosen_limit():
    lattice = Lattice((0, 0, 0), (1, 1, 1), 0.1, jitter=0.25)
    pos, gid, _ = lattice.generate()
    nl = build_neighbor_list(pos, len(pos), 0.3, gid, lattice)
    vol = np.full(len(pos), 1e-3)
    loose = assemble_operator(pos, vol, nl, "FMFS", "wendland_quintic", 0.15, 0.1)
    limit = np.median(loose.cond)
    strict = assemble_operator(pos, vol, nl, "FMFS", "wendland_quintic", 0.15, 0.1,
                               cond_limit=limit)
    assert strict.fallback_rows.size == np.count_nonzero(loose.cond > limit) > 0


def test_unknown_scheme_names_the_choices():
    pos, nl, _, h = cloud(0.0, 1.5)
    with pytest.raises(ValueError, match="BSH, PSE, RKPM, CSPM, ICSPM, FMFS"):
        assemble_operator(pos, np.ones(len(pos)), nl, "SPH", "wendland_quintic", h, DX)
