"""The stability figures of ``docs/laser-model.md`` ("Stability"): the stable-step
estimates of the laser operators against ARPACK, the lattice symbols and their PSE
blend, the rightmost eigenvalues of the 27k sheet and the RKC stage counts.

    source run/env.sh
    .venv/bin/python studies/stability_figures.py                  # every part, about 8 minutes on 2 cores
    .venv/bin/python studies/stability_figures.py --part 27k --kernel cubic_spline   # 2.5 minutes

Parts (each replaces its own entries of ``docs/results/stability_figures.json`` and keeps
the others'; ``--kernel`` measures the operators of one kernel only, replacing just
those):

- ``symbols``: ``max_k S(k) dx^2`` of every scheme's interior lattice stencil, where it
  sits, and the PSE fraction of the blend (:mod:`psph.numerics.schemes.stability`);
- ``27k``: every one of the study's 36 operators at 27k, set up as the study sets it up:
  the Gershgorin bound, the power estimate (both from the set-up's stability record) and
  ARPACK's ``max |lambda|``, and the stable chi of Euler from each;
- ``203k``: the same at 203k without ARPACK (too slow here);
- ``modes``: the rightmost eigenvalues (ARPACK, "LR") of the 27k sheet of the three cases
  with a lattice blend, with mirror walls; of CSPM and ICSPM with the cubic spline with
  one-sided walls and the rows a face cuts left to the scheme (what psph gives the
  surface scheme); and of a small sheet after removal, the rows next to the hole rebuilt
  with the interior scheme (``truncated_rows = "scheme"``) or with PSE;
- ``rkc``: RKC's real stability interval over ``s^2`` and the stages it takes at four
  times Euler's stable chi (``tests/test_spectrum.py``'s case);
- ``moments``: BSH's relative error for quadratics on the lattice, its interior
  stencil's second moment ``sum_j w_j x_j^2 / 2 - 1`` (``docs/numerics.md``);
- ``couplings``: the rightmost eigenvalue over the spectral radius of a 60 um cube of the
  sheet (``tests/test_hard_spectra.py``'s) for RKPM, CSPM and ICSPM with the cubic spline
  at h = 1.5 dx with the shared pair weights (``coupling = "pairs"``), and for
  ``psph.numerics.coupling.AVERAGE_GROWS``'s case with the averaged conductances.

The docs builder (``python -m psph.studies.pages``) takes the figures from the JSON.
"""

from __future__ import annotations

import argparse
import json
import time
from unittest import mock

import numpy as np
from scipy.sparse.linalg import eigs

from psph.cases import sheet as sheet_case
from psph.numerics.integrate import INTEGRATORS, RKC
from psph.numerics.kernels import KERNELS
from psph.numerics.schemes import SCHEMES
from psph.numerics.coupling import AVERAGE_GROWS
from psph.numerics.schemes.stability import (_symbol_grid, interior_stencil, interior_symbol,
                                              pse_blend)
from psph.parallel import world
from psph.studies.pages.stability import RESULT
from psph.studies.results import RESULTS
from psph.studies.spectra import rightmost as rightmost_ratio
from psph.studies.spectra import spectral_radius
from psph.studies.verification import config, only, simulation

SELF = world().split(world().rank)
H_OVER_DX = (1.0, 1.25, 1.5)
SCENES = {"27k": "laser_27k", "203k": "laser_203k"}
EULER = INTEGRATORS["euler"].real_stability_limit
BLENDED = (("CSPM", 1.25), ("ICSPM", 1.25), ("CSPM", 1.5), ("ICSPM", 1.5), ("RKPM", 1.5))


def configurations(kernels=KERNELS):
    return [(s, k, h) for k in kernels for s in SCHEMES for h in H_OVER_DX]


def symbols() -> list[dict]:
    k = _symbol_grid()
    rows = []
    for scheme, kernel, h in configurations():
        s = interior_symbol(scheme, kernel, h, k)
        top = int(np.argmax(s))
        rows.append({"scheme": scheme, "kernel": kernel, "h_over_dx": h,
                     "max_symbol": float(s[top]), "where_over_pi": (k[top] / np.pi).tolist(),
                     "theta": pse_blend(scheme, kernel, h)})
    return rows


def operators(resolution: str, arpack: bool, kernels=KERNELS) -> list[dict]:
    rows = []
    for scheme, kernel, h in configurations(kernels):
        cfg = only(config(SCENES[resolution], f"numerics.scheme={scheme}",
                          f"numerics.kernel={kernel}", f"numerics.h_over_dx={h}"))
        _, sim = simulation(cfg, SELF)
        st, dx = sim.stability, cfg.domain.dx
        row = {"resolution": resolution, "scheme": scheme, "kernel": kernel, "h_over_dx": h,
               "gershgorin_bound": st["gershgorin_bound"], "power_estimate": st["power_estimate"],
               "chi_gershgorin": st["chi_stable_gershgorin"], "chi_stable": st["chi_stable"],
               "radius": None, "chi_arpack": None}
        if arpack:
            rho = spectral_radius(sim.operator.matrix())
            row |= {"radius": rho, "chi_arpack": EULER / (rho * dx * dx)}
        rows.append(row)
        print(resolution, scheme, kernel, h, {k: row[k] for k in ("chi_gershgorin", "chi_stable",
                                                                  "chi_arpack")}, flush=True)
    return rows


def rightmost(matrix, dx: float) -> dict:
    """The two largest real parts of ``matrix``'s eigenvalues, times ``dx^2``, with the
    constant mode (0 up to round-off, insulated faces) left out of the second."""
    values = eigs(matrix, k=4, which="LR", tol=1e-9, maxiter=50000,
                  return_eigenvectors=False).real * dx * dx
    values = np.sort(values)[::-1]
    radius = spectral_radius(matrix) * dx * dx
    nonzero = values[np.abs(values) > 1e-10 * radius]
    return {"rightmost": float(values[0]), "rightmost_nonzero": float(nonzero[0]),
            "radius": radius}


def sheet_mode(scheme, kernel, h, walls) -> dict:
    """The 27k sheet's operator, set up (``walls = "one_sided"``: the rows a face cuts
    keep ``scheme``, psph's treatment patched out)."""
    extra = () if walls == "mirror" else ("numerics.walls=one_sided",)
    cfg = only(config("laser_27k", f"numerics.scheme={scheme}", f"numerics.kernel={kernel}",
                      f"numerics.h_over_dx={h}", "numerics.accept_unstable=true", *extra))
    with mock.patch.object(sheet_case, "ONE_SIDED_SCHEMES", () if walls != "mirror" else
                           sheet_case.ONE_SIDED_SCHEMES):
        _, sim = simulation(cfg, SELF)
    return {"case": "sheet", "walls": walls, "scheme": scheme, "kernel": kernel, "h_over_dx": h,
            "truncated_rows": None, **rightmost(sim.operator.matrix(), cfg.domain.dx)}


def hole_mode(scheme, kernel, h, truncated) -> dict:
    """A 60 x 60 x 40 um sheet stepped until material was removed (laser and removal, as
    ``tests/test_hard_spectra.py``), its operator over the live rows."""
    cfg = config("laser_27k", "domain.lx=60e-6", "domain.ly=60e-6", "domain.lz=40e-6",
                 "time.end=40e-6", f"numerics.scheme={scheme}", f"numerics.kernel={kernel}",
                 f"numerics.h_over_dx={h}", f"numerics.truncated_rows={truncated}",
                 "numerics.accept_unstable=true")
    _, sim = simulation(only(cfg, laser=True, removal=True), SELF)
    for _ in range(sim.steps):
        sim.step()
    live = np.flatnonzero(sim.operator.end > sim.operator.ptr[:-1])
    a = sim.operator.matrix()[live][:, live]
    return {"case": "hole", "walls": "mirror", "scheme": scheme, "kernel": kernel,
            "h_over_dx": h, "truncated_rows": truncated, **rightmost(a, cfg.domain.dx)}


def modes() -> list[dict]:
    rows = [sheet_mode(s, "cubic_spline", h, "mirror") for s, h in BLENDED]
    rows += [sheet_mode(s, "cubic_spline", h, "one_sided") for s, h in BLENDED if s != "RKPM"]
    rows += [hole_mode("CSPM", "cubic_spline", 1.5, t) for t in ("scheme", "surface_scheme")]
    for r in rows:
        print(r, flush=True)
    return rows


def rkc() -> dict:
    return {"interval_over_s2": {s: RKC.interval(s) / s**2 for s in (2, 4, 8, 16, 32)},
            "euler_multiple": 4, "stages": RKC.stages_for(4 * EULER)}


def moments() -> list[dict]:
    rows = []
    for kernel in KERNELS:
        for h in H_OVER_DX:
            offsets, w = interior_stencil("BSH", kernel, h)
            rows.append({"kernel": kernel, "h_over_dx": h,
                         "deviation": float(w @ offsets[:, 0] ** 2 / 2 - 1)})
    return rows


def cube(*overrides):
    """The operator of a 60 um cube of the laser sheet, before any removal."""
    cfg = config("laser_27k", "domain.lx=60e-6", "domain.ly=60e-6", "domain.lz=60e-6",
                 *overrides)
    return simulation(only(cfg), SELF)[1].operator.matrix()


def couplings() -> list[dict]:
    rows = [{"scheme": s, "kernel": "cubic_spline", "h_over_dx": 1.5, "walls": "mirror",
             "coupling": "pairs"} for s in ("RKPM", "CSPM", "ICSPM")]
    rows += [{"scheme": s, "kernel": k, "h_over_dx": h, "walls": walls, "coupling": "average"}
             for s, k, h, walls in AVERAGE_GROWS]
    for r in rows:
        volumes = "cell" if r["walls"] == "mirror" else "full"
        r["rightmost"] = rightmost_ratio(cube(*(f"numerics.{k}={r[k]}" for k in (
            "scheme", "kernel", "h_over_dx", "walls", "coupling")), f"numerics.volumes={volumes}"))
        print(r, flush=True)
    return rows


PARTS = {"symbols": symbols, "27k": lambda kernels: operators("27k", True, kernels),
         "203k": lambda kernels: operators("203k", False, kernels), "modes": modes, "rkc": rkc,
         "moments": moments, "couplings": couplings}
BY_KERNEL = ("27k", "203k")


def measure(part, old, kernel=None):
    """The part's new entries; with ``kernel``, the operators of that kernel measured
    and the others kept from ``old``, in the order of :func:`configurations`."""
    if part not in BY_KERNEL:
        return PARTS[part]()
    if kernel is None:
        return PARTS[part](KERNELS)
    rows = {(r["scheme"], r["kernel"], r["h_over_dx"]): r for r in old or []}
    rows |= {(r["scheme"], r["kernel"], r["h_over_dx"]): r for r in PARTS[part]((kernel,))}
    return [rows[key] for key in configurations() if key in rows]


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--part", choices=PARTS, action="append",
                   help="measure only this part (repeatable; default: all)")
    p.add_argument("--kernel", choices=KERNELS, help="the operator parts: this kernel only")
    args = p.parse_args()
    path = RESULTS / RESULT
    record = json.loads(path.read_text()) if path.exists() else {}
    for part in args.part or PARTS:
        start = time.perf_counter()
        record[part] = measure(part, record.get(part), args.kernel)
        print(f"{part}: {time.perf_counter() - start:.0f} s", flush=True)
        path.write_text(json.dumps({k: record[k] for k in PARTS if k in record}, indent=1) + "\n")


if __name__ == "__main__":
    main()
