"""``[mpirun -n N] python -m psph verify [--quick] [--json FILE]``: every closed-form case.

Each case runs at two or three resolutions against its exact answer and prints a row a
resolution: the case, the quantity, dx, the error, its tolerance and the observed order
between successive resolutions. The command exits 1 if any row misses its tolerance
(or a case its least order), 0 otherwise; run it after installing, to trust the
machine. ``--quick`` (CI) takes the coarser resolutions only. ``--json FILE`` writes the
rows as a list of objects with the keys ``case``, ``quantity``, ``dx``, ``error``,
``tolerance``, ``order`` and ``ok``.

The tolerances are a few times the error measured on the machine that wrote them
(``docs/physics-models.md`` has the table, from this command): a tolerance is a bar a
correct build clears with room, and a wrong one misses.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from psph.studies.convergence import observed_order


def _cases():
    """``(case, quantity, [(dx, tolerance)], least order or None, run(comm, dx) -> error)``."""
    from psph.studies import closed_forms as cf
    from psph.studies import curved
    from psph.studies import optics_cases as oc
    from psph.studies import verification as v

    return [
        # the flux carried by the top face's images: 1.89e-3 and 4.59e-4 measured (order
        # 2.04); the face particle taking the flux gave 1.3e-2 and 4.8e-3 (order 1.4)
        ("flat_plate_erfc", "surface temperature, L2 over the rise",
         [(5e-6, 5e-3), (2.5e-6, 1.2e-3)], 1.8, lambda c, dx: v.flat_plate(c, dx)["l2"]),
        # the plate's top 4 layers carved at set-up, its cut face's flux spread over the rows
        # under it (numerics.cut_flux = "spread"): 1.51e-2, 3.92e-3, 9.91e-4 measured
        # (orders 1.94, 1.98, one sign); into the exposed particle ("particle") it was
        # 7.8e-2, 5.0e-2, 2.8e-2 (orders 0.6, 0.85)
        ("flat_plate_cut_erfc", "cut face's temperature at 20 us, max",
         [(5e-6, 4.5e-2), (2.5e-6, 1.2e-2), (1.25e-6, 3e-3)], 1.8,
         lambda c, dx: v.flat_plate_cut(c, dx)["surface"]),
        # 5.19e-2, 9.68e-3, 1.79e-3 measured (orders 2.42, 2.44); in the face particle it
        # was 0.147, 0.069, 0.033 (order 1.1)
        ("gaussian_spot_semi_infinite", "peak temperature rise at 20 us",
         [(5e-6, 0.1), (2.5e-6, 2e-2), (1.25e-6, 4e-3)], 1.8,
         lambda c, dx: v.gaussian_spot(c, dx)["error"]),
        # the losses' sum over the box's faces: 1.4e-16 measured, a few ulps of the sum
        ("hot_box_losses", "convection + radiation power", [(5e-6, 1e-15)], None,
         lambda c, dx: v.hot_box_loss(c)["error"]),
        # 2.48e-5 and 2.51e-5 measured: the box's inner profile (its Biot number), not dx
        ("hot_box_cooling", "mean T(t) vs lumped, over the drop",
         [(5e-6, 1e-4), (2.5e-6, 1e-4)], None,
         lambda c, dx: v.hot_box_cooling(c, dx=dx)["mean_error"]),
        ("absorbed_power", "Gaussian beam on a flat face", [(5e-6, 5e-5), (2.5e-6, 1e-5)],
         None, lambda c, dx: v.absorbed_power(c, dx)["error"]),
        # odd images about the held face: measured below; even images (an insulated face
        # where the face is held) gave 3.5e-2, 1.8e-2, 9.0e-3 (first order)
        ("held_face_erfc", "T(z) at 20 us, max over the rise",
         [(2e-6, 1.5e-3), (1e-6, 4e-4), (0.5e-6, 1e-4)], 1.8,
         lambda c, dx: cf.held_face(c, dx)["error"]),
        # the front from the melted volume: 9.0e-4, 4.0e-4 and 6.5e-5 measured, all short of
        # the exact front; the enthalpy method's layer-by-layer melting makes it oscillate
        # with the front's place within a layer (1.6e-3 and over at 0.5 um), at first order
        ("stefan_one_phase", "front position at 20 us", [(2e-6, 3e-3), (1e-6, 1.5e-3),
                                                         (0.25e-6, 3e-4)], 0.8,
         lambda c, dx: cf.stefan(c, dx)["error"]),
        # the velocity follows from the energy balance: 6.1e-5 and 8.2e-5 measured, the
        # fit of a depth that moves a layer at a time (no order: a floor)
        ("steady_ablation", "front velocity", [(2.5e-6, 3e-4), (1.25e-6, 3e-4)], None,
         lambda c, dx: cf.ablation(c, dx)["error"]),
        # the decay length alpha / v ahead of the front: 2.0e-3 and 2e-4 measured (the sign
        # may change with the window of the fit, so no order is claimed)
        ("steady_ablation_precursor", "decay length ahead of the front",
         [(2.5e-6, 6e-3), (1.25e-6, 8e-4)], None,
         lambda c, dx: cf.ablation(c, dx)["precursor_error"]),
        # the surface held at R by odd images through the tangent plane, PSE in every row,
        # the boundary cells' own volumes: 1.66e-2, 4.24e-3, 9.33e-4 measured (orders 1.96,
        # 2.18, one sign); the boundary particles held (a layer about 0.44 dx inside R) gave
        # 1.75e-2, 5.32e-3, 1.97e-3, whose orders 1.72 and 1.43 came from cancelling errors
        ("sphere_cooling", "centre excess at Fo = 0.1, surface at R",
         [(5e-6, 4e-2), (2.5e-6, 1.2e-2), (1.25e-6, 3e-3)], 1.8,
         lambda c, dx: curved.sphere(c, dx)["error"]),
        # a part of primitives under a uniform beam, R = 8 dx, the centre off the lattice
        # (the same in lattice units at any dx: one resolution). The shadow's area in the
        # beam columns: 7.7e-6 measured for the sphere (the rays' sampling of its rim), 1e-16
        # for the cylinder across the beam (its shadow's edges lie on column edges)
        ("curved_flux_sphere", "absorbed power vs I pi R^2", [(5e-6, 3e-5)], None,
         lambda c, dx: curved.curved_flux(c, dx, "sphere")["power_error"]),
        ("curved_flux_cylinder", "absorbed power vs I 2 R L", [(5e-6, 1e-14)], None,
         lambda c, dx: curved.curved_flux(c, dx, "cylinder")["power_error"]),
        # the mean rise against I A t / (rho c V): the power's and the own volumes' errors
        # (4.2e-5 and 7.2e-5 measured; the cells' volumes sampled at 12^3 points)
        ("curved_flux_sphere_rise", "mean rise vs 3 I t / (4 rho c R)", [(5e-6, 2e-4)], None,
         lambda c, dx: curved.curved_flux(c, dx, "sphere")["rise_error"]),
        ("curved_flux_cylinder_rise", "mean rise vs 2 I t / (pi rho c R)", [(5e-6, 3e-4)],
         None, lambda c, dx: curved.curved_flux(c, dx, "cylinder")["rise_error"]),
        # the sphere (R = 40 um, centre off the lattice) under a uniform vertical beam to
        # Fo = 0.0625, the absorbers on the cap mu > 0.5 against the Legendre series
        # (curved.sphere_beam_rise), the flux spread at each row's foot (cut_flux = "spread"):
        # 5.25e-2, 1.89e-2, 1.31e-2 of the pole's rise measured; no order is claimed (the
        # rows' first moments miss the surface's area by an orientation-dependent 4 to 9%,
        # restored in total, not in place). The column's top particle taking its power
        # gave 0.50, 0.29, 0.15
        ("curved_flux_sphere_temperature", "cap's absorbers vs Legendre series, max",
         [(5e-6, 0.12), (2.5e-6, 4e-2), (1.25e-6, 2e-2)], None,
         lambda c, dx: curved.sphere_beam(c, dx)["error"]),
        # the complex-arithmetic Fresnel absorptivity against the real-arithmetic closed form
        # over 0 to 89 degrees and four indices: 7.8e-16 measured (round-off; no dx)
        ("fresnel", "unpolarised absorptivity, 0 to 89 degrees", [(5e-6, 1e-14)], None,
         lambda c, dx: oc.fresnel()["error"]),
        # the closed form held at the particles: 1.14e-6 and 1.17e-6 measured, the floor of
        # the Kirchhoff map's chords (psph.physics.thermo.SUBDIVISIONS), not of the scheme
        ("conductivity_slab_kT", "steady T(z), max over T_1 - T_0",
         [(2e-6, 4e-6), (1e-6, 4e-6)], None,
         lambda c, dx: cf.conductivity_slab(c, dx)["error"]),
    ]


def run(comm, quick=False, log=None) -> list[dict]:
    """Every case's rows (collective; the same on every rank)."""
    rows = []
    for case, quantity, resolutions, least_order, error_of in _cases():
        chosen = resolutions[:2] if quick and len(resolutions) > 2 else resolutions
        if quick and len(chosen) == 2 and least_order is None:
            chosen = chosen[:1]
        previous = None
        start = time.perf_counter()
        for dx, tolerance in chosen:
            error = float(error_of(comm, dx))
            order = (observed_order([previous[0], dx], [previous[1], error], limit=0)
                     if previous else None)
            ok = bool(error <= tolerance and (least_order is None or order is None
                                              or order >= least_order))
            rows.append({"case": case, "quantity": quantity, "dx": dx, "error": error,
                         "tolerance": tolerance, "order": order, "ok": ok,
                         "least_order": least_order})
            previous = (dx, error)
            if log is not None:
                log(_line(rows[-1]))
        rows[-1]["seconds"] = comm.max(time.perf_counter() - start)
    return rows


HEADER = f"{'case':30s} {'quantity':40s} {'dx (um)':>8s} {'error':>10s} {'tolerance':>10s} " \
         f"{'order':>6s}  ok"


def _line(r) -> str:
    order = f"{r['order']:6.2f}" if r["order"] is not None else "     -"
    return (f"{r['case']:30s} {r['quantity']:40s} {r['dx'] * 1e6:8.3g} {r['error']:10.3g} "
            f"{r['tolerance']:10.3g} {order}  {'yes' if r['ok'] else 'NO'}")


def main(argv) -> int:
    from psph.parallel import world
    from psph.parallel.abort import guard

    p = argparse.ArgumentParser(prog="python -m psph verify", description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="the coarser resolutions only (CI)")
    p.add_argument("--json", metavar="FILE", help="write the rows as JSON")
    p.add_argument("--debug", action="store_true",
                   help="print the full traceback of an error (also: PSPH_DEBUG=1)")
    try:
        args = p.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0) and 2
    comm = world()
    # an error on one rank ends every rank, with one line (psph.parallel.abort)
    return guard(comm, lambda: _verify(comm, args), debug=args.debug)


def _verify(comm, args) -> int:
    from psph.io import disk

    if comm.is_root:
        print(HEADER, flush=True)
    start = time.perf_counter()
    rows = run(comm, args.quick, log=(lambda s: print(s, flush=True)) if comm.is_root else None)
    failed = [r for r in rows if not r["ok"]]
    if comm.is_root:
        print(f"{len(rows) - len(failed)} of {len(rows)} rows within tolerance, "
              f"{time.perf_counter() - start:.0f} s on {comm.size} rank(s)")
    if args.json:
        text = json.dumps([{k: r[k] for k in ("case", "quantity", "dx", "error", "tolerance",
                                              "order", "ok")} for r in rows], indent=2)
        disk.write(comm, "json", args.json, lambda: Path(args.json).write_text(text))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
