"""Closed-form cases of the physics beyond the seed (``physics-next.md`` section 4), each
run as a column of the sheet: 7 x 7 particles across (mirror walls, so the column is a
1D problem to round-off), a fixed face or a uniform flux on top.

- :func:`held_face`: a face held at ``T_w`` from ``t = 0`` over a solid at ``T_0``: the
  erfc profile, with odd images about the held face.
- :func:`stefan`: the one-phase Stefan (Neumann) problem: a solid at the melting point,
  its face held at ``T_w > T_m`` from ``t = 0``; the front sits at ``2 lam sqrt(alpha t)``
  with ``lam exp(lam^2) erf(lam) = St / sqrt(pi)``, ``St = c (T_w - T_m) / L_f``. The
  front is measured as the melted volume over the column's area.
- :func:`ablation`: steady ablation under a uniform absorbed flux ``q`` with the
  vaporisation removal model: the front recedes at ``q / (rho (c (T_v - T_0) + L_f +
  L_v))``, measured as the slope of the removed depth against time over the last half
  of a run of many diffusion times ``alpha / v^2``; and the solid ahead of it follows
  ``T - T_0 ∝ exp(-v x / alpha)`` (the velocity follows from the energy balance alone,
  the precursor from the conduction).
- :func:`conductivity_slab`: a slab with ``k(T) = k_0 (1 + beta (T - T_0))`` between faces
  held at ``T_0`` and ``T_1``, run to steady state: the Kirchhoff potential is linear
  in ``z``, which gives ``T(z)``.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq
from scipy.special import erf, erfc

from psph.cases import base
from psph.geometry import labels
from psph.studies.verification import config, only

SEED = {"density": 7950.0, "heat_capacity": 470.0, "conductivity": 20.0}
ACROSS = 6  # the column is ACROSS dx wide: 7 particles, wider than the support (3 dx)


def column(dx, depth, end, *overrides):
    """The sheet's default numerics on a column ``ACROSS dx`` wide and ``depth`` deep, with
    PSE in every row: in a column this narrow every row is next to a wall row, and the
    coupling of FMFS rows to PSE wall rows (their cross pairs take PSE's weights) costs
    the rows their consistency, which would be the error measured (first order: 6.3e-3 at
    dx = 1 um in the held face's erfc profile, against 1.2e-4 with PSE alone)."""
    width = ACROSS * dx
    return config("laser_27k", f"domain.dx={dx!r}", f"domain.lx={width!r}", "numerics.scheme=PSE",
                  f"domain.ly={width!r}", f"domain.lz={depth!r}", f"time.end={end!r}",
                  'output.dir=""', *overrides)


def _run(cfg, comm):
    return base.run(cfg, comm, keep_fields=True)


# --- a held face ----------------------------------------------------------------------------
HELD = {"T_0": 300.0, "T_w": 1300.0, "depth": 80e-6, "end": 20e-6, "window": 40e-6}
"""The face jumps to ``T_w`` at ``t = 0``; at 20 us the heat has gone ``2 sqrt(alpha t)`` =
20.7 um deep, so the insulated bottom at 80 um is erfc(3.9) = 4e-8 of the rise away
from the closed form within the measured ``window`` of depth."""


def held_face(comm, dx) -> dict:
    """A column whose top face is held at ``T_w`` (odd images about it) against
    ``T_0 + (T_w - T_0) erfc(d / (2 sqrt(alpha t)))``: the largest error over the rise
    within the window of depth."""
    p = HELD
    cfg = column(dx, p["depth"], p["end"], f"material.initial_temperature={p['T_0']!r}")
    cfg = only(cfg, fixed_temperature=_fixed(cfg, top=p["T_w"]))
    result = _run(cfg, comm)
    s = result["summary"]
    out = {"dx": dx, "residual": s["energy"]["relative_residual"]}
    if comm.is_root:
        f = result["fields"]
        d = cfg.domain.lz - f["position"][:, 2]
        a = cfg.material.diffusivity
        exact = p["T_0"] + (p["T_w"] - p["T_0"]) * erfc(d / (2.0 * math.sqrt(a * s["t_end"])))
        inside = d <= p["window"]
        error = np.abs(f["temperature"][inside] - exact[inside]).max() / (p["T_w"] - p["T_0"])
        out.update(error=float(error))
    return comm.bcast(out)


# --- the Stefan problem ------------------------------------------------------------------
def stefan_lambda(stefan_number: float) -> float:
    """The root of ``lam exp(lam^2) erf(lam) = St / sqrt(pi)``."""
    target = stefan_number / math.sqrt(math.pi)
    return brentq(lambda x: x * math.exp(x * x) * erf(x) - target, 1e-9, 5.0)


STEFAN = {"T_m": 1723.0, "T_w": 2723.0, "L_f": 2.7e5, "depth": 60e-6, "end": 20e-6}


def stefan(comm, dx) -> dict:
    """The front position at the end against ``2 lam sqrt(alpha t)``."""
    p = STEFAN
    t0 = p["T_m"] - 1e-6  # the solid starts (all but) at the melting point
    cfg = column(dx, p["depth"], p["end"], f"material.initial_temperature={t0!r}",
                 f"material.melting_temperature={p['T_m']!r}",
                 f"material.latent_heat_fusion={p['L_f']!r}")
    cfg = only(cfg, enthalpy=True, fixed_temperature=_fixed(cfg, top=p["T_w"]))
    result = _run(cfg, comm)
    s = result["summary"]
    out = {"dx": dx, "time": s["t_end"], "residual": s["energy"]["relative_residual"]}
    if comm.is_root:
        m = cfg.material
        lam = stefan_lambda(m.heat_capacity * (p["T_w"] - p["T_m"]) / p["L_f"])
        exact = 2.0 * lam * math.sqrt(m.diffusivity * s["t_end"])
        f = result["fields"]
        rise = (f["state"] - (p["T_m"] - 1e-6)) * m.heat_capacity / p["L_f"]
        liquid = np.clip(rise, 0.0, 1.0)
        melted = float(np.sum(liquid * f["volume"])) / (cfg.domain.lx * cfg.domain.ly)
        out.update(front=melted, exact=exact, error=abs(melted - exact) / exact)
    return comm.bcast(out)


def _fixed(cfg, **faces):
    from psph.config.effects.fixed_temperature import FixedTemperatureParams

    return FixedTemperatureParams(**faces)


# --- steady ablation -----------------------------------------------------------------------
ABLATION = {"q": 3e10, "T_v": 3090.0, "L_f": 2.7e5, "L_v": 7.45e6, "depth": 400e-6,
            "end": 6e-4, "window": (0.05, 0.5)}
"""The front recedes 250 um in 6e-4 s (20 diffusion times ``alpha / v^2``) and leaves
150 um (12 decay lengths ``alpha / v``) of solid ahead of it: on half of both the
precursor's decay length came out 0.4 to 0.8% long at every dx, the insulated bottom's
and the start's error, not the solver's."""


def ablation_velocity(q, material, l_total) -> float:
    m = material
    return q / (m.density * (m.heat_capacity * (m.boiling_temperature - m.initial_temperature)
                             + l_total))


_ABLATIONS: dict = {}


def ablation(comm, dx) -> dict:
    """The front velocity, fitted over the last half of the run, against the steady one,
    and the precursor ahead of it (:func:`precursor`); one run a ``dx`` (kept, since
    ``psph verify`` checks both)."""
    key = (id(comm), dx)
    if key not in _ABLATIONS:
        _ABLATIONS[key] = _ablation(comm, dx)
    return _ABLATIONS[key]


def _ablation(comm, dx) -> dict:
    p = ABLATION
    r_b = 25e-6
    power = p["q"] * math.pi * r_b**2
    cfg = column(dx, p["depth"], p["end"], f"material.latent_heat_fusion={p['L_f']!r}",
                 f"material.boiling_temperature={p['T_v']!r}",
                 f"material.latent_heat_vaporisation={p['L_v']!r}",
                 "effects.laser.profile=uniform", "effects.laser.absorptivity=1.0",
                 f"effects.laser.power={power!r}", f"effects.laser.end={p['end']!r}",
                 "effects.laser.normal_factor=none", "effects.enthalpy.latent_heat=true",
                 "effects.removal.model=vaporisation")
    cfg = only(cfg, enthalpy=True, laser=True, removal=True)
    result = _run(cfg, comm)
    s = result["summary"]
    out = {"dx": dx, "residual": s["energy"]["relative_residual"]}
    m = cfg.material
    exact = ablation_velocity(p["q"], m, p["L_f"] + p["L_v"])
    t = np.array([r["time"] for r in result["series"]])
    # the removed depth: removed volume over the column's area (a whole layer at a time)
    depth = np.array([r["removed_volume"] for r in result["series"]]) / (
        cfg.domain.lx * cfg.domain.ly)
    late = t >= 0.5 * t[-1]
    velocity = float(np.polyfit(t[late], depth[late], 1)[0])
    out.update(velocity=velocity, exact=exact, error=abs(velocity - exact) / exact,
               diffusion_times=float(t[-1] * exact**2 / m.diffusivity))
    if comm.is_root:
        out.update(precursor(result["fields"], m, exact, p["window"]))
    return comm.bcast(out)


def precursor(fields, material, velocity, window) -> dict:
    """The solid ahead of a steady front: ``T - T_0 = A exp(-v x / alpha)`` below the
    melting isotherm, so ``log(T - T_0)`` is linear in depth, over the decay length
    ``alpha / v``. Fitted over the particles whose rise is within ``window`` of the rise
    to ``T_m`` (clear of the melting isotherm and of the cold end): the length's error
    against ``alpha / v`` with the exact ``v``."""
    m = material
    live = fields["label"] != labels.REMOVED
    z, rise = fields["position"][live, 2], fields["temperature"][live] - m.initial_temperature
    span = m.melting_temperature - m.initial_temperature
    ahead = (rise > window[0] * span) & (rise < window[1] * span)
    slope = float(np.polyfit(z[ahead], np.log(rise[ahead]), 1)[0])  # z points up
    exact = m.diffusivity / velocity
    return {"decay_length": 1.0 / slope, "decay_exact": exact,
            "precursor_error": abs(1.0 / slope - exact) / exact,
            "precursor_points": int(np.count_nonzero(ahead))}


# --- the k(T) slab ---------------------------------------------------------------------------
SLAB = {"T_0": 500.0, "T_1": 1500.0, "beta": 5e-4, "depth": 20e-6, "end": 6e-4}
"""k rises from 20 to 30 W/(m K) across the slab; the held bands beyond its faces reach
down to about 80 K at dx = 2 um, where k is still 15.8 W/(m K)."""


def slab_temperature(z, p, k0):
    """Steady ``T(z)`` of the slab: ``phi(T) = k0 ((T - T_0) + beta (T - T_0)^2 / 2)`` is
    linear in ``z``, from 0 at ``z = 0`` to ``phi(T_1)`` at ``z = depth``."""
    b = p["beta"]
    d1 = p["T_1"] - p["T_0"]
    phi = k0 * (d1 + b * d1 * d1 / 2.0) * z / p["depth"]
    return p["T_0"] + (np.sqrt(1.0 + 2.0 * b * phi / k0) - 1.0) / b


BAND = 4  # layers held beyond each face: 3 dx (the support) plus the face itself


def conductivity_slab(comm, dx) -> dict:
    """The largest error of the steady ``T(z)`` over ``T_1 - T_0``. The slab sits between
    two bands of :data:`BAND` layers held at the closed form (the pulse benchmark's fixed
    layer), so the rows next to the faces see the exact field, not a mirror image."""
    p = SLAB
    k0 = SEED["conductivity"]
    ends = (50.0, 2.0 * p["T_1"])  # k(T) is linear over every temperature of the run
    table = str([[t, k0 * (1.0 + p["beta"] * (t - p["T_0"]))] for t in ends])
    shift = (BAND - 1) * dx  # the slab's z = 0 in the column
    cfg = column(dx, p["depth"] + 2 * shift, p["end"], f"material.conductivity_table={table}",
                 f"material.initial_temperature={p['T_0']!r}")
    # the closed form at every lattice layer, so the held particles take it exactly (the
    # fixed layers interpolate the profile linearly between its points)
    zs = np.arange(int(round(cfg.domain.lz / dx)) + 1) * dx
    profile = tuple((float(z), float(slab_temperature(z - shift, p, k0))) for z in zs)
    held = _fixed(cfg, top=p["T_1"], bottom=p["T_0"], layers=BAND, profile=profile)
    cfg = only(cfg, enthalpy=True, fixed_temperature=held)
    result = _run(cfg, comm)
    s = result["summary"]
    out = {"dx": dx, "residual": s["energy"]["relative_residual"]}
    if comm.is_root:
        f = result["fields"]
        z = f["position"][:, 2] - shift
        inside = (z > 0) & (z < p["depth"])
        exact = slab_temperature(z[inside], p, k0)
        error = np.abs(f["temperature"][inside] - exact).max() / (p["T_1"] - p["T_0"])
        out.update(error=float(error))
    return comm.bcast(out)
