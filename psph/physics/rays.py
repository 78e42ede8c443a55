"""The beam as rays (issue 23, section 1): a bundle of rays that carry power, traced through
the void on the lattice to the surface they meet, absorbed there in a fraction and
reflected specularly for the rest.

The material is the lattice's cells of the live particles: the cell of node ``i`` spans
``lo + (i -+ 1/2) dx`` on each axis, clipped to the box (a face particle's cell ends on
the face). A ray marches through the cells (a 3D DDA: it steps to whichever cell boundary
it reaches first) from where it enters the box, until it enters a cell of material: that
is the hit, at the point where it crossed into the cell.

- Entering through a face of the box, the ray meets that face, whose exact normal it
  takes (the intact top face of a sheet is flat to round-off).
- Inside the box, the material's surface is wherever removal left it; the normal there
  is the colour function's of the hit particle (the void normals, smoothed over the
  support, ``2h``), given per particle in ``normals`` (NaN where none: then the face of
  the cell the ray crossed). A smoothed normal near an edge or a groove's apex leans
  towards the other face; where it would point along the ray (``d . n >= 0``), the
  crossed cell face's normal is taken instead.

At a hit the particle takes ``A P``, ``A`` constant or Fresnel's of ``cos th = -d . n``
(:func:`psph.physics.optics.fresnel_absorptivity`), and the ray goes on with ``P - A P``
in the direction ``d - 2 (d . n) n``. A ray stops when it leaves the box (``escaped``),
after ``reflections`` reflections, or once its power falls below ``cutoff`` of what it
started with (``cut_off``, the rest it carried). Every ray's split is exact to one
rounding, so ``emitted = absorbed + escaped + cut_off`` to round-off. The trace is a
function of the lattice's labels and the beam alone: every rank traces every ray the same
way, so the deposits are bitwise the same on any number of ranks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.special import erf

from psph.physics.optics import absorptivity_at

LEDGER = ("emitted", "absorbed", "escaped", "cut_off")


@dataclass
class Bundle:
    """The rays of a beam: where each starts, the common direction and each one's power."""

    origins: np.ndarray  # (m, 3), m
    direction: np.ndarray  # (3,), unit
    power: np.ndarray  # (m,), W


def transverse_basis(direction) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors perpendicular to ``direction`` and to each other."""
    d = np.asarray(direction, dtype=np.float64)
    d = d / np.linalg.norm(d)
    helper = np.array([1.0, 0.0, 0.0]) if abs(d[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(d, helper)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(d, e1)


def gaussian_bundle(direction, aim, beam_radius, peak, spacing, start_height,
                    extent=3.0) -> Bundle:
    """Rays on a square grid of ``spacing`` in the plane across the beam, out to
    ``extent`` beam radii, aimed at ``aim`` (a point the beam's axis passes through), each
    carrying the profile ``peak exp(-2 r^2 / r_b^2)`` (W/m^2 across the beam) integrated
    over its square (erf on each axis), and starting where it crosses the plane
    ``z = start_height``."""
    d = np.asarray(direction, dtype=np.float64)
    d = d / np.linalg.norm(d)
    e1, e2 = transverse_basis(d)
    half = int(math.ceil(extent * beam_radius / spacing))
    centres = (np.arange(-half, half + 1)) * spacing
    s = math.sqrt(2.0) / beam_radius
    edges = np.concatenate([centres - 0.5 * spacing, [centres[-1] + 0.5 * spacing]])
    share = 0.5 * (beam_radius / 2.0) * math.sqrt(math.pi / 2.0) * 2.0 * np.diff(erf(s * edges))
    u, v = np.meshgrid(centres, centres, indexing="ij")
    power = peak * np.outer(share, share).ravel()
    points = np.asarray(aim, dtype=np.float64) + u.ravel()[:, None] * e1 + v.ravel()[:, None] * e2
    back = (start_height - points[:, 2]) / d[2]  # d_z < 0: back is negative
    origins = points + back[:, None] * d
    keep = power > 0.0
    return Bundle(origins[keep], d, power[keep])


@njit(cache=True)
def _box_entry(p, d, lo, hi):
    """``(t_in, t_out, axis, side)`` of the ray ``p + t d`` through the box (``axis`` and
    ``side`` (-1 low, +1 high) of the face it enters by; ``t_in > t_out``: it misses)."""
    t_in = -1e300
    t_out = 1e300
    axis = -1
    side = 0
    for a in range(3):
        if d[a] == 0.0:
            if p[a] < lo[a] or p[a] > hi[a]:
                return 1.0, 0.0, -1, 0
            continue
        t0 = (lo[a] - p[a]) / d[a]
        t1 = (hi[a] - p[a]) / d[a]
        s = -1
        if t0 > t1:
            t0, t1 = t1, t0
            s = 1
        if t0 > t_in:
            t_in = t0
            axis = a
            side = s
        if t1 < t_out:
            t_out = t1
    return t_in, t_out, axis, side


@njit(cache=True)
def trace(origins, direction, power, solid, index, normals, lo, hi, dx, absorptivity, n,
          kappa, fresnel, reflections, cutoff, deposit, hits):
    """Trace every ray; add each absorbed power to ``deposit[index of the hit particle]``
    and count each ray's hits in ``hits``. ``solid``: uint8 over the lattice's nodes (1:
    a live particle's cell); ``index``: the particle of each node (-1: none);
    ``normals``: ``(particles, 3)`` outward normals (NaN: none known). Returns the ledger
    ``(emitted, absorbed, escaped, cut_off)`` in W."""
    nx, ny, nz = solid.shape
    emitted = 0.0
    absorbed = 0.0
    escaped = 0.0
    cut_off = 0.0
    p = np.empty(3)
    d = np.empty(3)
    normal = np.empty(3)
    cell = np.empty(3, dtype=np.int64)
    step = np.empty(3, dtype=np.int64)
    t_next = np.empty(3)
    t_delta = np.empty(3)
    counts = np.array([nx, ny, nz])
    for r in range(origins.shape[0]):
        left = power[r]
        emitted += left
        for a in range(3):
            p[a] = origins[r, a]
            d[a] = direction[a]
        bounces = 0
        while True:
            t_in, t_out, axis, side = _box_entry(p, d, lo, hi)
            if t_in > t_out or t_out <= 0.0:
                escaped += left
                break
            t0 = max(t_in, 0.0)
            for a in range(3):
                x = (p[a] + t0 * d[a] - lo[a]) / dx + 0.5
                c = int(math.floor(x))
                cell[a] = min(max(c, 0), counts[a] - 1)
            at_entry = t_in > 0.0 and solid[cell[0], cell[1], cell[2]] != 0
            hit = -1
            crossed = axis
            crossed_side = side
            t_hit = t0
            if at_entry:  # through a face of the box
                hit = index[cell[0], cell[1], cell[2]]
            else:
                # march from cell to cell inside the box
                for a in range(3):
                    if d[a] > 0.0:
                        step[a] = 1
                        boundary = lo[a] + (cell[a] + 0.5) * dx
                        t_next[a] = (boundary - p[a]) / d[a]
                        t_delta[a] = dx / d[a]
                    elif d[a] < 0.0:
                        step[a] = -1
                        boundary = lo[a] + (cell[a] - 0.5) * dx
                        t_next[a] = (boundary - p[a]) / d[a]
                        t_delta[a] = -dx / d[a]
                    else:
                        step[a] = 0
                        t_next[a] = 1e300
                        t_delta[a] = 1e300
                while True:
                    a = 0
                    if t_next[1] < t_next[a]:
                        a = 1
                    if t_next[2] < t_next[a]:
                        a = 2
                    t_hit = t_next[a]
                    if t_hit >= t_out:
                        break  # leaves the box through void
                    cell[a] += step[a]
                    t_next[a] += t_delta[a]
                    if cell[a] < 0 or cell[a] >= counts[a]:
                        break
                    if solid[cell[0], cell[1], cell[2]]:
                        hit = index[cell[0], cell[1], cell[2]]
                        crossed = a
                        crossed_side = -step[a]
                        break
            if hit < 0:
                escaped += left
                break
            # the normal at the hit: the crossed face's on entry, where none is known, or
            # where the particle's would face along the ray; the particle's otherwise
            cell_face = (at_entry or math.isnan(normals[hit, 0])
                         or normals[hit, 0] * d[0] + normals[hit, 1] * d[1]
                         + normals[hit, 2] * d[2] >= 0.0)
            for a in range(3):
                normal[a] = 0.0 if cell_face else normals[hit, a]
            if cell_face:
                normal[crossed] = float(crossed_side)
            cos_th = -(normal[0] * d[0] + normal[1] * d[1] + normal[2] * d[2])
            if cos_th <= 0.0:  # the crossed face's normal always faces the ray
                cos_th = 0.0
            share = absorptivity_at(min(cos_th, 1.0), n, kappa) if fresnel else absorptivity
            taken = share * left
            deposit[hit] += taken
            absorbed += taken
            hits[r] += 1
            left = left - taken
            if bounces >= reflections or left < cutoff * power[r]:
                cut_off += left
                break
            bounces += 1
            dn = d[0] * normal[0] + d[1] * normal[1] + d[2] * normal[2]
            for a in range(3):
                p[a] = p[a] + t_hit * d[a]
                d[a] = d[a] - 2.0 * dn * normal[a]
            # step back into the void cell the ray came from
            for a in range(3):
                p[a] += 1e-9 * dx * normal[a]
    return emitted, absorbed, escaped, cut_off
