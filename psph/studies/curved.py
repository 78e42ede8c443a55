"""The closed-form checks of a curved part: a sphere cooling with its surface held, a
sphere or a cylinder taking a uniform beam (:func:`curved_flux`: its power and mean rise),
and the sphere's temperature under the beam against a Legendre series
(:func:`sphere_beam`, :func:`sphere_beam_rise`).

A sphere of radius ``R`` at ``T_0`` has its surface held at ``T_s`` from ``t = 0``. With
``Fo = alpha t / R^2`` the centre's excess over the surface is

    theta(0, t) = (T(0, t) - T_s) / (T_0 - T_s) = 2 sum_{n >= 1} (-1)^(n+1) exp(-n^2 pi^2 Fo).

The sphere is a primitive part (``[[domain.parts]]``) on its bounding lattice, its
centre on a node; it has no mirror planes, so its walls are one-sided. Its surface is
held at ``T_s`` at ``R`` itself (``effects.fixed_temperature.held_at = "geometry"``): the
rows near it see the odd image of each neighbour across the tangent plane at its foot,
carrying ``2 T_s - T_j``; no particle is held, the boundary cells carry the sphere's volume
in them (``numerics.volumes = "own"``), and every row is PSE (conservative with unequal
volumes). The centre's excess converges at second order, from one side. With
``held_at = "particles"`` the boundary particles (a missing 6-neighbour) are held
instead, a layer about ``0.44 dx`` inside ``R``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import replace

import numpy as np

from psph.cases import base
from psph.config.sheet import Domain
from psph.geometry.primitives import Part
from psph.studies.verification import config, only

SPHERE = {"R": 50e-6, "T0": 1300.0, "Ts": 300.0, "Fo": 0.1}


def centre_excess(fourier: float, terms: int = 200) -> float:
    """``theta(0, t)`` at ``Fo`` (the series converges fast for ``Fo >= 0.01``)."""
    n = np.arange(1, terms + 1)
    return float(2.0 * np.sum((-1.0) ** (n + 1) * np.exp(-(n * np.pi) ** 2 * fourier)))


def sphere_config(dx: float, held_at: str = "geometry"):
    """The cooling sphere; ``held_at = "geometry"``: its surface held at R by odd images
    through the tangent plane (the boundary cells carry the sphere's volume in them);
    ``"particles"``: its boundary particles held (a layer about dx/2 inside R)."""
    p = SPHERE
    cfg = config("laser_27k", f"material.initial_temperature={p['T0']!r}")
    end = p["Fo"] * p["R"] ** 2 / cfg.material.diffusivity
    from psph.config.effects.fixed_temperature import FixedTemperatureParams

    cfg = replace(cfg, domain=Domain(dx=dx, parts=(Part("sphere", centre=(0.0, 0.0, 0.0),
                                                        radius=p["R"]),)),
                  numerics=replace(cfg.numerics, walls="one_sided",
                                   volumes="own" if held_at == "geometry" else "full",
                                   scheme="PSE" if held_at == "geometry" else cfg.numerics.scheme),
                  time=replace(cfg.time, end=end))
    return only(cfg, fixed_temperature=FixedTemperatureParams(surface=p["Ts"], layers=1,
                                                              held_at=held_at))


def sphere(comm, dx: float, held_at: str = "geometry") -> dict:
    """The centre's excess at ``Fo = 0.1`` against the series (collective)."""
    p = SPHERE
    cfg = sphere_config(dx, held_at)
    result = base.run(cfg, comm, keep_fields=True)
    s = result["summary"]
    out = {"dx": dx, "residual": s["energy"]["relative_residual"], "time": s["t_end"]}
    if comm.is_root:
        f = result["fields"]
        centre = int(np.argmin(np.einsum("ij,ij->i", f["position"], f["position"])))
        assert np.all(f["position"][centre] == 0.0), "the sphere's centre is not a node"
        theta = (f["temperature"][centre] - p["Ts"]) / (p["T0"] - p["Ts"])
        fourier = cfg.material.diffusivity * s["t_end"] / p["R"] ** 2
        exact = centre_excess(fourier)
        out.update(theta=float(theta), exact=exact, error=abs(theta - exact),
                   particles=int(f["gid"].size), fourier=fourier)
    return comm.bcast(out)


# --- a curved part under a flux ------------------------------------------------------------
FLUX = {"R_dx": 8.0, "offset_dx": (0.31, 0.17, 0.43), "I": 1e9, "length_R": 4.0,
        "steps": 20}
"""A sphere, or a cylinder lying across the beam (its axis along x, ``length_R`` R long),
of radius 8 dx with its centre off the lattice, under a uniform vertical beam of
intensity ``I`` (W/m^2), for a few steps."""


def flux_config(dx: float, shape: str):
    """The part, its boundary cells' own volumes and the beam's power per shadow area."""
    p = FLUX
    r = p["R_dx"] * dx
    centre = tuple(o * dx for o in p["offset_dx"])
    part = (Part("sphere", centre=centre, radius=r) if shape == "sphere" else
            Part("cylinder", centre=centre, radius=r, height=p["length_R"] * r, axis="x"))
    cfg = config("laser_27k", "effects.laser.profile=uniform", "effects.laser.absorptivity=1.0",
                 "effects.laser.normal_factor=none", "effects.laser.sampling=column",
                 "numerics.scheme=PSE")
    end = p["steps"] * 0.25 * dx * dx / cfg.material.diffusivity
    laser = replace(cfg.effects.laser, power=p["I"] * np.pi * cfg.effects.laser.beam_radius**2,
                    end=end)
    cfg = replace(cfg, domain=Domain(dx=dx, parts=(part,)),
                  numerics=replace(cfg.numerics, walls="one_sided", volumes="own"),
                  time=replace(cfg.time, end=end))
    return only(cfg, laser=laser), r


_FLUXES: dict = {}


def curved_flux(comm, dx: float, shape: str) -> dict:
    """:func:`_curved_flux`, one run a shape and ``dx`` (``psph verify`` checks two of its
    figures)."""
    key = (id(comm), dx, shape)
    if key not in _FLUXES:
        _FLUXES[key] = _curved_flux(comm, dx, shape)
    return _FLUXES[key]


def _curved_flux(comm, dx: float, shape: str) -> dict:
    """The power the part takes in against ``I`` times its exact shadow (``pi R^2`` for the
    sphere, ``2 R L`` for the cylinder), its volume against the exact one, and the mean
    rise against ``I A t / (rho c V)`` (``3 I t / (4 rho c R)`` for the sphere,
    ``2 I t / (pi rho c R)`` for the cylinder): the beam's columns carry the shadow's area
    and the boundary cells the part's volume (:mod:`psph.geometry.cover`)."""
    p = FLUX
    cfg, r = flux_config(dx, shape)
    result = base.run(cfg, comm, keep_fields=True)
    s = result["summary"]
    shadow = np.pi * r * r if shape == "sphere" else 2.0 * r * p["length_R"] * r
    volume = (4.0 / 3.0 * np.pi * r**3 if shape == "sphere"
              else np.pi * r * r * p["length_R"] * r)
    power = s["beam"]["intact_face_W"]
    out = {"dx": dx, "shape": shape, "power": power, "exact_power": p["I"] * shadow,
           "power_error": abs(power - p["I"] * shadow) / (p["I"] * shadow),
           "residual": s["energy"]["relative_residual"]}
    if comm.is_root:
        f = result["fields"]
        m = cfg.material
        total = float(f["volume"].sum())
        rise = float(np.dot(f["volume"], f["temperature"] - m.initial_temperature)) / total
        exact = p["I"] * shadow * s["t_end"] / (m.density * m.heat_capacity * volume)
        out.update(volume_error=abs(total - volume) / volume, rise=rise, exact_rise=exact,
                   rise_error=abs(rise - exact) / exact)
    return comm.bcast(out)


# --- the sphere's temperature under the beam: a Legendre series ---------------------------
@functools.lru_cache(maxsize=None)
def _roots_of_derivative(n: int, upto: float) -> np.ndarray:
    """The positive roots of ``j_n'(lambda)`` below ``upto`` (kept: every evaluation of the
    series asks for the same ones)."""
    from scipy.optimize import brentq
    from scipy.special import spherical_jn

    grid = np.linspace(1e-6, upto, int(upto * 40) + 2)
    f = spherical_jn(n, grid, derivative=True)
    change = np.flatnonzero(np.sign(f[:-1]) * np.sign(f[1:]) < 0)
    return np.array([brentq(lambda x: spherical_jn(n, x, derivative=True), grid[i], grid[i + 1],
                            xtol=1e-14) for i in change])


def sphere_beam_rise(r, mu, t, R, intensity, material, harmonics=120, upto=None):
    """``T - T_0`` in a sphere of radius ``R`` under a uniform vertical beam of
    ``intensity`` (W/m^2, per projected area) from ``t = 0``, at radii ``r`` and
    ``mu = cos(polar angle)``: the surface takes ``F(mu) = I max(mu, 0)`` per true area.

    With ``F = sum a_n P_n``, ``a_n = (2n+1)/2 int_0^1 mu P_n dmu I``, every harmonic is a
    quasi-steady part and a decaying one, ``x = r / R``, ``Fo = alpha t / R^2``:
    ``n = 0``: ``a_0 (R / k) (3 Fo + x^2/2 - 3/10)`` (the mean rise ``3 I t / (4 rho c R)``);
    ``n >= 1``: ``a_n R / (k n) x^n``; each minus its expansion at ``t = 0`` in the Neumann
    modes ``j_n(lambda x)``, ``j_n'(lambda) = 0``, decaying as ``exp(-lambda^2 Fo)``. The
    modes above ``upto`` (``exp(-upto^2 Fo)``; by default ``max(60, 6 / sqrt(Fo))``, so
    that they are below ``exp(-36)``) and the harmonics above ``harmonics`` (whose
    quasi-steady parts fall as ``n^-2.5``) are left out."""
    from scipy.special import eval_legendre, spherical_jn

    k, alpha = material.conductivity, material.diffusivity
    x = np.asarray(r, dtype=np.float64) / R
    mu = np.asarray(mu, dtype=np.float64)
    fourier = alpha * t / R**2
    if upto is None:
        upto = max(60.0, 6.0 / math.sqrt(fourier))
    nodes, weights = np.polynomial.legendre.leggauss(400)
    s, ws = 0.5 * (nodes + 1.0), 0.5 * weights  # on [0, 1], for mu and for x
    out = np.zeros(np.broadcast(x, mu).shape)
    for n in range(harmonics + 1):
        a = (2 * n + 1) / 2.0 * np.sum(ws * s * eval_legendre(n, s)) * intensity
        if a == 0.0:
            continue
        if n == 0:
            steady = lambda y: a * R / k * (y * y / 2.0 - 0.3)
            part = a * R / k * 3.0 * fourier + steady(x)
        else:
            steady = lambda y, n=n: a * R / (k * n) * y**n
            part = steady(x)
        for lam in _roots_of_derivative(n, upto):
            mode = spherical_jn(n, lam * s)
            b = -np.sum(ws * s * s * steady(s) * mode) / np.sum(ws * s * s * mode * mode)
            part = part + b * spherical_jn(n, lam * x) * np.exp(-lam * lam * fourier)
        out += part * eval_legendre(n, mu)
    return out


BEAM = {"R": 40e-6, "I": 1e9, "Fo": 0.0625, "offset_dx": (0.31, 0.17, 0.43), "cap_mu": 0.5}
"""A sphere of radius ``R`` (its centre off the lattice by ``offset_dx`` spacings) under a
uniform vertical beam of intensity ``I`` to ``Fo = alpha t / R^2``; the surface checked is
the cap ``mu > cap_mu`` (clear of the rim, where the column model's staircase meets the
beam's edge)."""


def sphere_beam_config(dx: float, cut_flux: str = "spread"):
    """The sphere of :data:`BEAM` under its beam: PSE in every row, the boundary cells'
    own volumes, the flux spread over the rows under the surface (``cut_flux =
    "spread"``) or put into the column's top particle (``"particle"``)."""
    p = BEAM
    r = p["R"]
    centre = tuple(o * dx for o in p["offset_dx"])
    cfg = config("laser_27k", "effects.laser.profile=uniform", "effects.laser.absorptivity=1.0",
                 "effects.laser.normal_factor=none", "effects.laser.sampling=column",
                 "numerics.scheme=PSE")
    end = p["Fo"] * r * r / cfg.material.diffusivity
    laser = replace(cfg.effects.laser, power=p["I"] * np.pi * cfg.effects.laser.beam_radius**2,
                    end=end)
    cfg = replace(cfg, domain=Domain(dx=dx, parts=(Part("sphere", centre=centre, radius=r),)),
                  numerics=replace(cfg.numerics, walls="one_sided", volumes="own",
                                   cut_flux=cut_flux),
                  time=replace(cfg.time, end=end))
    return only(cfg, laser=laser)


def sphere_beam(comm, dx: float, cut_flux: str = "spread") -> dict:
    """The temperature of the sphere's absorbers (the top particle of each beam column) on
    the cap ``mu > cap_mu`` against :func:`sphere_beam_rise` at their own positions:
    ``error``, the largest over the exact rise at the pole (collective)."""
    p = BEAM
    r = p["R"]
    centre = tuple(o * dx for o in p["offset_dx"])
    cfg = sphere_beam_config(dx, cut_flux)
    result = base.run(cfg, comm, keep_fields=True)
    s = result["summary"]
    out = {"dx": dx, "residual": s["energy"]["relative_residual"], "steps": s["steps"],
           "power_error": abs(s["beam"]["intact_face_W"] - p["I"] * np.pi * r * r)
           / (p["I"] * np.pi * r * r)}
    if comm.is_root:
        f = result["fields"]
        d = f["position"] - np.asarray(centre)
        radius = np.linalg.norm(d, axis=1)
        mu = d[:, 2] / np.maximum(radius, 1e-300)
        # the top particle of each beam column (the absorbers), on the cap
        column = np.round((f["position"][:, :2] - f["position"][:, :2].min(axis=0)) / dx)
        key = column[:, 0] * 1e6 + column[:, 1]
        order = np.lexsort((-f["position"][:, 2], key))
        first = order[np.r_[True, key[order][1:] != key[order][:-1]]]
        outer = np.zeros(radius.size, dtype=np.bool_)
        outer[first] = True
        outer &= mu > p["cap_mu"]
        m = cfg.material
        exact = sphere_beam_rise(radius[outer], mu[outer], s["t_end"], r, p["I"], m)
        pole = float(sphere_beam_rise(r, 1.0, s["t_end"], r, p["I"], m))
        e = (f["temperature"][outer] - m.initial_temperature - exact) / pole
        out.update(error=float(np.abs(e).max()), mean_error=float(e.mean()),
                   count=int(outer.sum()))
    return comm.bcast(out)


def rim_shares(comm, bands=(0.0, 6e-6, 12e-6, 20e-6, 40e-6)) -> list[dict]:
    """What the beam's columns take near a hole's rim with the spread at set-up: the
    predrilled part (``examples/parts/predrilled.toml``, a hole of 20 um radius at
    (50, 140) um), each column's deposited power (its rows') over its incident power, by
    the column's distance beyond the rim (``bands``, m); the columns carrying over 5% of
    the largest (collective; every rank gets the rows)."""
    from psph.config import scene
    from psph.studies.results import CHECKOUT

    cfg = scene.load(str(CHECKOUT / "examples" / "parts" / "predrilled.toml"),
                     ['output.dir=""', "numerics.cut_flux=spread"]).config
    case, sim = base.prepare(cfg, comm)
    laser = sim.effects[0]
    p = sim.particles.positions
    n = sim.particles.n_owned
    dx = cfg.domain.dx
    taken = np.zeros(n)
    taken[laser.targets] = laser.rate * sim.context.heat_capacity[laser.targets]
    rows = laser.index
    incident = laser.column_intensity[rows] * laser.column_area[rows]
    gather = comm.allgather((np.round(p[:n, :2] / dx).astype(np.int64), taken,
                             np.round(p[rows, :2] / dx).astype(np.int64), incident,
                             p[rows, :2]))
    def key(cells):
        return cells[:, 0] * 100000 + cells[:, 1]

    rows_key = key(np.concatenate([g[0] for g in gather]))
    columns, column_of = np.unique(rows_key, return_inverse=True)
    deposited = np.bincount(column_of, weights=np.concatenate([g[1] for g in gather]))
    tops = key(np.concatenate([g[2] for g in gather]))  # every top's column holds rows
    power = np.concatenate([g[3] for g in gather])
    xy = np.concatenate([g[4] for g in gather])
    ratio = deposited[np.searchsorted(columns, tops)] / power
    beyond = np.hypot(xy[:, 0] - 50e-6, xy[:, 1] - 140e-6) - 20e-6
    out = []
    for lo, hi in zip(bands[:-1], bands[1:]):
        s = (beyond >= lo) & (beyond < hi) & (power > 0.05 * power.max())
        out.append({"from": lo, "to": hi, "columns": int(s.sum()),
                    "median": float(np.median(ratio[s])), "min": float(ratio[s].min()),
                    "max": float(ratio[s].max())})
    return out
