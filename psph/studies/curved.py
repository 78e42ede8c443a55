"""The closed-form check of a curved part: a sphere cooling with its surface held.

A sphere of radius ``R`` at ``T_0`` has its surface held at ``T_s`` from ``t = 0``. With
``Fo = alpha t / R^2`` the centre's excess over the surface is

    theta(0, t) = (T(0, t) - T_s) / (T_0 - T_s) = 2 sum_{n >= 1} (-1)^(n+1) exp(-n^2 pi^2 Fo).

The sphere is a primitive part (``[[domain.parts]]``) on its bounding lattice, its
centre on a node; it has no mirror planes, so its walls are one-sided, and its
boundary particles (a missing 6-neighbour) are held at ``T_s``
(``effects.fixed_temperature.surface``). The held layer's mean radius lies about
``dx/2`` inside ``R``, so the centre's excess converges at first order.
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


def sphere_config(dx: float):
    p = SPHERE
    cfg = config("laser_27k", f"material.initial_temperature={p['T0']!r}")
    end = p["Fo"] * p["R"] ** 2 / cfg.material.diffusivity
    from psph.config.effects.fixed_temperature import FixedTemperatureParams

    cfg = replace(cfg, domain=Domain(dx=dx, parts=(Part("sphere", centre=(0.0, 0.0, 0.0),
                                                        radius=p["R"]),)),
                  numerics=replace(cfg.numerics, walls="one_sided", volumes="full"),
                  time=replace(cfg.time, end=end))
    return only(cfg, fixed_temperature=FixedTemperatureParams(surface=p["Ts"], layers=1))


def sphere(comm, dx: float) -> dict:
    """The centre's excess at ``Fo = 0.1`` against the series (collective)."""
    p = SPHERE
    cfg = sphere_config(dx)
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
