"""The slab-scaling model of ``docs/performance.md``: one step of the busiest of P ranks
from the costs ``benchmarks/weak_scaling.py`` measures (a row of
``docs/results/weak_scaling.csv``),

    T(P) = c N / P + w s(P) + 2 (alpha + 9 g A / bandwidth) + 2 t_coll log2 P

(the model's terms are described in that script's docstring). No MPI."""

from __future__ import annotations

import math

SCENES = {"203k": "laser_203k", "672k": "laser_672k", "1.6M": "laser_1600k"}


def scene_shape(scene):
    """``(nx, ny, nz, h/dx)`` of a laser scene's lattice; slabs along y, so A = nx * nz."""
    from psph.config.scene import load

    cfg = load(scene).config
    return (*cfg.domain.lattice().counts, cfg.numerics.h_over_dx)


def busiest_share(length, zone, p):
    """The largest part of a zone ``zone`` wide, centred on a sheet ``length`` long, that
    one of ``p`` equal slabs holds."""
    if zone <= 0:
        return 0.0
    a, b = 0.5 * (length - zone), 0.5 * (length + zone)
    return max(max(0.0, min(b, (k + 1) * length / p) - max(a, k * length / p))
               for k in range(p)) / zone


def step_time(c, w, n, p, area, g, alpha, beta, alpha_c, zone_share):
    """``(compute, beam work, halo and collectives)`` of the busiest rank, per step."""
    halo = 0.0 if p == 1 else 2 * (alpha + beta * (8 + 1) * g * area)
    coll = 0.0 if p == 1 else 2 * alpha_c * math.ceil(math.log2(p))
    return c * n / p, w * zone_share, halo + coll


def strong_table(k):
    """Rows of the strong-scaling model from the measured constants ``k`` (a CSV row)."""
    c, w, alpha, beta, alpha_c = (k["c_ns"] * 1e-9, k["w_ms"] * 1e-3, k["alpha_us"] * 1e-6,
                                  1.0 / (k["beta_gbs"] * 1e9), k["collective_us"] * 1e-6)
    zone, length = k["zone_um"] * 1e-6, k["length_um"] * 1e-6
    rows = []
    for name, scene in SCENES.items():
        nx, ny, nz, hdx = scene_shape(scene)
        n, area, g = nx * ny * nz, nx * nz, math.ceil(2 * hdx)
        scale = n / (41 * 81 * 61)  # the beam's work grows with the particles around it
        t1 = sum(step_time(c, w * scale, n, 1, area, g, alpha, beta, alpha_c, 1.0))
        for p in (1, 2, 4, 8, 16, 27, 40, 53):
            if ny // p < g:
                break
            share = busiest_share(length, zone, p)
            parts = step_time(c, w * scale, n, p, area, g, alpha, beta, alpha_c, share)
            t = sum(parts)
            rows.append({"scene": name, "particles": n, "ranks": p, "spread_ms": parts[0] * 1e3,
                         "beam_ms": parts[1] * 1e3, "halo_ms": parts[2] * 1e3,
                         "step_ms": t * 1e3, "speedup": t1 / t, "efficiency": t1 / (p * t),
                         "max_ranks": ny // g, "ghost_planes": g})
    return rows


def weak_table(k, per_rank=100_000):
    """Rows of the weak-scaling model, ``per_rank`` particles a rank."""
    c, alpha, beta, alpha_c = (k["c_ns"] * 1e-9, k["alpha_us"] * 1e-6,
                               1.0 / (k["beta_gbs"] * 1e9), k["collective_us"] * 1e-6)
    nx, ny, nz, hdx = scene_shape(SCENES["203k"])
    g = math.ceil(2 * hdx)
    base_area = nx * nz * (per_rank / (nx * ny * nz)) ** (2 / 3)
    rows = []
    for p in (1, 2, 8, 64, 512, 4096):
        n = per_rank * p
        comp, _, along = step_time(c, 0.0, n, p, base_area, g, alpha, beta, alpha_c, 0.0)
        area = base_area * p ** (2 / 3)
        _, _, iso = step_time(c, 0.0, n, p, area, g, alpha, beta, alpha_c, 0.0)
        rows.append({"ranks": p, "along_share": along / (comp + along),
                     "along_efficiency": comp / (comp + along),
                     "iso_share": iso / (comp + iso), "iso_efficiency": comp / (comp + iso),
                     "thickness": n / area / p, "ghost_planes": g})
    return rows
