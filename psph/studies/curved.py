"""The closed-form checks of a curved part: a sphere cooling with its surface held, and a
sphere or a cylinder taking a uniform beam (:func:`curved_flux`).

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
