"""Verification cases of the laser model with known answers (``docs/laser-model.md``).

Each function builds a small sheet from the shipped scenes, runs or sets it up, and
returns the measured figures next to the exact ones. The tests assert on them and
``studies/laser_verification.py`` prints them for the docs.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from scipy.special import erf, erfc

from psph.geometry import labels
from psph.physics.candidates import mark_candidates
from psph.config import scene as scenes
from psph.cases import base
from psph.config.effects import Effects
from psph.config.sheet import Sheet
from psph.config.effects.schemas import schemas


def config(name="laser_27k", *overrides) -> Sheet:
    """A shipped scene with overrides, writing no files."""
    return scenes.load(name, ['output.dir=""', *overrides]).config


def only(cfg: Sheet, **named) -> Sheet:
    """``cfg`` with exactly the effects in ``named`` (name -> params, or True for the
    scene's own parameters, or their defaults if the scene has none)."""
    chosen = {}
    for name, params in named.items():
        chosen[name] = getattr(cfg.effects, name) if params is True else params
        if chosen[name] is None:
            chosen[name] = schemas()[name]()
    return replace(cfg, effects=Effects(**chosen))


def simulation(cfg, comm):
    """``(case, simulation)`` of a sheet configuration, set up (collective)."""
    return base.prepare(cfg, comm)


def ierfc_solution(depth, t, q, material):
    """``T0 + (2 q / k) sqrt(alpha t) ierfc(d / (2 sqrt(alpha t)))`` (the flat-plate case)."""
    k, alpha, t0 = material.conductivity, material.diffusivity, material.initial_temperature
    x = depth / (2.0 * math.sqrt(alpha * t))
    ierfc = np.exp(-x * x) / math.sqrt(math.pi) - x * erfc(x)
    return t0 + 2.0 * q / k * math.sqrt(alpha * t) * ierfc


def flat_plate(comm, dx, *overrides) -> dict:
    """The flat plate under a uniform flux against its erfc solution.

    Errors are relative to the exact surface temperature rise; ``energy_error`` compares
    the stored energy with ``q * area * t``.
    """
    cfg = config("flat_plate", f"domain.dx={dx}", *overrides)
    result = base.run(cfg, comm, keep_fields=True)
    s = result["summary"]
    out = {"dx": dx, "particles": s["particles"], "steps": s["steps"]}
    if comm.is_root:
        f = result["fields"]
        q = cfg.effects.laser.peak_intensity
        exact = ierfc_solution(cfg.domain.lz - f["position"][:, 2], s["t_end"], q, cfg.material)
        rise = exact.max() - cfg.material.initial_temperature
        e = (f["temperature"] - exact) / rise
        energy_in = q * cfg.domain.lx * cfg.domain.ly * s["t_end"]
        out.update(l2=float(math.sqrt(np.mean(e * e))), max=float(np.abs(e).max()),
                   energy_error=abs(s["energy"]["stored"] - energy_in) / energy_in,
                   absorbed_error=abs(s["energy"]["absorbed"] - energy_in) / energy_in)
    return comm.bcast(out)


def gaussian_spot_rise(t, power, r_b, material):
    """The centre's temperature rise under ``q = q0 exp(-2 r^2 / r_b^2)`` of total power
    ``power`` on a semi-infinite solid (``physics-next.md`` section 4):
    ``P / (pi^1.5 k a) arctan(2 sqrt(alpha t) / a)`` with ``a = r_b / sqrt(2)``."""
    a = r_b / math.sqrt(2.0)
    k, alpha = material.conductivity, material.diffusivity
    return power / (math.pi**1.5 * k * a) * math.atan(2.0 * math.sqrt(alpha * t) / a)


SPOT = ("domain.lx=120e-6", "domain.ly=120e-6", "domain.lz=60e-6",
        "effects.laser.profile=normalised", "numerics.surface_flux=images")
"""The Gaussian-spot sheet: the seed's beam on an intact 120 x 120 x 60 um block, whose
faces are far enough that the centre sees a semi-infinite solid (the heat reaching the
bottom by 20 us is erfc(2.9) = 4e-5 of the surface's), the flux carried by the top face's
images (:mod:`psph.numerics.face_images`)."""


def gaussian_spot(comm, dx, t_end=20e-6, *overrides) -> dict:
    """The seed's Gaussian flux on an intact face, removal and losses off: the peak (beam
    centre) temperature rise at ``t_end`` against the semi-infinite closed form;
    ``error`` is relative to the exact rise."""
    cfg = config("laser_27k", f"domain.dx={dx!r}", *SPOT, f"time.end={t_end!r}",
                 f"effects.laser.end={t_end!r}", *overrides)
    cfg = only(cfg, laser=True)
    result = base.run(cfg, comm, keep_fields=True)
    s = result["summary"]
    out = {"dx": dx, "particles": s["particles"], "steps": s["steps"], "coupling": s["coupling"],
           "relative_residual": s["energy"]["relative_residual"],
           "loop_time": s["time"]["loop"]}
    if comm.is_root:
        f = result["fields"]
        d = cfg.domain
        centre = np.argmin(np.sum((f["position"] - [d.lx / 2, d.ly / 2, d.lz]) ** 2, axis=1))
        laser = cfg.effects.laser
        exact = gaussian_spot_rise(s["t_end"], laser.absorptivity * laser.power,
                                   laser.beam_radius, cfg.material)
        rise = float(f["temperature"][centre]) - cfg.material.initial_temperature
        out.update(rise=rise, exact=exact, error=abs(rise - exact) / exact)
    return comm.bcast(out)


def laser_setup(comm, dx=2.5e-6, **laser) -> tuple:
    """A thin sheet (lz = 10 um) with only the laser, set up but not run:
    ``(config, case, simulation)``."""
    cfg = config("laser_27k", f"domain.dx={dx}", "domain.lz=10e-6", "numerics.scheme=PSE")
    cfg = only(cfg, laser=replace(cfg.effects.laser, **laser))
    return (cfg, *simulation(cfg, comm))


def absorbed_power(comm, dx=2.5e-6, **laser) -> dict:
    """Laser power on a flat top face against the analytic integral of ``q_s`` over it."""
    cfg, case, sim = laser_setup(comm, dx, **laser)
    effect = sim.effects[0]
    r_b = cfg.effects.laser.beam_radius
    s2 = math.sqrt(2.0)
    exact = (effect.params.peak_intensity * math.pi * r_b**2 / 2
             * erf(s2 * cfg.domain.lx / 2 / r_b) * erf(s2 * cfg.domain.ly / 2 / r_b))
    power = comm.sum(effect.power)
    absorbers = comm.sum(int(effect.index.size))
    nx, ny, _ = case.lattice.counts
    return {"dx": dx, "power": power, "exact": exact, "error": abs(power - exact) / exact,
            "absorbers": absorbers, "columns": nx * ny,
            "nominal": cfg.effects.laser.absorptivity * cfg.effects.laser.power}


def hot_box(temperature, *overrides) -> Sheet:
    """A 30 x 40 x 20 um box at ``temperature``, losing heat by convection and radiation
    from every face (no beam, no removal)."""
    cfg = config("laser_27k", "domain.lx=30e-6", "domain.ly=40e-6", "domain.lz=20e-6",
                 f"material.initial_temperature={temperature}", "numerics.scheme=PSE",
                 *overrides)
    return only(cfg, convection=True, radiation=True)


def box_area(cfg) -> float:
    d = cfg.domain
    return 2 * (d.lx * d.ly + d.ly * d.lz + d.lx * d.lz)


def surface_loss(cfg, temperature):
    """``q_l = h_c (T - T_inf) + eps sigma (T^4 - T_inf^4)`` of the box's losses (W/m^2)."""
    c, r = cfg.effects.convection, cfg.effects.radiation
    return c.coefficient * (temperature - c.ambient) + r.emissivity * r.stefan_boltzmann * (
        temperature**4 - r.ambient**4)


def hot_box_loss(comm, temperature=1000.0) -> dict:
    """Convection and radiation from a uniformly hot box against ``q_l`` times its area."""
    cfg = hot_box(temperature, "time.end=1e-6")
    row = base.run(cfg, comm)["series"][0]
    exact = surface_loss(cfg, temperature) * box_area(cfg)
    return {"loss": row["lost_power"], "exact": exact,
            "error": abs(row["lost_power"] - exact) / exact}


def flat_face_normals(comm, dx=5e-6, method="void") -> np.ndarray:
    """``n_z`` of the top-face absorbers at least three particles from the face's edges."""
    _, case, sim = laser_setup(comm, dx, normals=method)
    effect = sim.effects[0]
    ijk = case.ijk[effect.index]
    nx, ny, _ = case.lattice.counts
    inner = (ijk[:, 0] > 2) & (ijk[:, 0] < nx - 3) & (ijk[:, 1] > 2) & (ijk[:, 1] < ny - 3)
    return effect.normal_z[inner]


def carve(case, sim, inside, rebuild=True):
    """Remove the particles ``inside`` (bool over the local particles, ghosts as their
    owners mark them: a geometric test of the positions) at set-up with the removal
    rule itself: their nearest neighbours become SURFACE, the labels go through the halo,
    and (``rebuild``) every row is re-assembled over its live neighbours and re-coupled as
    a step's removal would (collective). The sources are not refreshed."""
    op = sim.operator
    n = sim.particles.n_owned
    affected = np.zeros(n, dtype=np.bool_)
    mark_candidates(*op.columns(), np.arange(n), inside.astype(np.uint8),
                    case.label, case.ijk, True, affected)
    case.label[:n][inside[:n]] = labels.REMOVED
    sim.halo.update(case.label)  # the ghosts' labels: candidates their owners opened
    if rebuild:
        alive = case.label != labels.REMOVED
        case.rebuild_rows(np.arange(n), alive, cut=affected)
        for hook in sim.relabelled:
            hook()


def cut_plate(comm, dx, layers=4, *overrides) -> tuple:
    """``(config, case, simulation, z of the new top layer)``: the flat plate with its top
    ``layers`` carved away at set-up and the beam's absorbers refreshed, its cut face's
    flux spread (``numerics.cut_flux = "spread"``; collective)."""
    cfg = config("flat_plate", f"domain.dx={dx}", "numerics.cut_flux=spread", *overrides)
    case, sim = simulation(cfg, comm)
    top = cfg.domain.lz - layers * dx
    carve(case, sim, sim.particles.positions[:, 2] > top + 0.5 * dx)
    sim.effects[0].refresh()
    return cfg, case, sim, top


def flat_plate_cut(comm, dx, layers=4, t_end=20e-6, *overrides) -> dict:
    """The flat plate with its top ``layers`` carved away at set-up, under the uniform
    flux, against the erfc solution from the cut face (a half spacing above the new top
    layer, where its cells end). The beam meets particles the removal rule exposed, so
    the flux goes through the cut face's spread (:mod:`psph.numerics.surface_spread`),
    not the top face's images. ``surface``: the top layer's largest error relative to the
    exact surface rise; ``l2`` over every live particle."""
    cfg, case, sim, top = cut_plate(comm, dx, layers, f"time.end={t_end!r}", *overrides)
    n = sim.particles.n_owned
    laser = sim.effects[0]
    result = base.execute(case, sim, keep_fields=True)
    s = result["summary"]
    spread = laser.cut_shares
    scale = spread.scale[spread.spread[:n]] if spread is not None else np.zeros(0)
    out = {"dx": dx, "steps": s["steps"], "residual": s["energy"]["relative_residual"],
           "scale_min": comm.min(float(scale.min()) if scale.size else math.inf),
           "scale_max": comm.max(float(scale.max()) if scale.size else -math.inf)}
    if comm.is_root:
        f = result["fields"]
        z = f["position"][:, 2]
        live = z < top + 0.5 * dx
        face = top + 0.5 * dx
        q = cfg.effects.laser.peak_intensity
        exact = ierfc_solution(face - z[live], s["t_end"], q, cfg.material)
        rise = ierfc_solution(np.zeros(1), s["t_end"], q, cfg.material)[0] \
            - cfg.material.initial_temperature
        e = (f["temperature"][live] - exact) / rise
        layer = np.abs(z[live] - top) < 1e-3 * dx
        energy_in = q * cfg.domain.lx * cfg.domain.ly * s["t_end"]
        out.update(surface=float(np.abs(e[layer]).max()), surface_signed=float(e[layer].mean()),
                   l2=float(math.sqrt(np.mean(e * e))),
                   absorbed_error=abs(s["energy"]["absorbed"] - energy_in) / energy_in)
    return comm.bcast(out)


def cone_normals(comm, half_angle_deg=45.0, dx=2.5e-6, method="void") -> dict:
    """Normals on the wall of a cone-shaped hole (apex 10 um above the bottom, opening
    upwards) against the exact wall normal ``(-cos a r_hat, sin a)``.

    The cone is carved out with the removal rule itself (its nearest neighbours become
    SURFACE); the wall particles checked are the absorbers 10 to 35 um from the axis.
    """
    cfg = config("laser_27k", f"domain.dx={dx}", "domain.lx=100e-6", "domain.ly=100e-6",
                 "domain.lz=60e-6", "numerics.scheme=PSE")
    cfg = only(cfg, laser=replace(cfg.effects.laser, normals=method))
    case, sim = simulation(cfg, comm)
    effect = sim.effects[0]
    p = sim.particles.positions
    n = sim.particles.n_owned
    cx, cy = 50e-6, 50e-6
    r = np.hypot(p[:, 0] - cx, p[:, 1] - cy)
    a = math.radians(half_angle_deg)
    inside = r < (p[:, 2] - 10e-6) * math.tan(a)
    carve(case, sim, inside, rebuild=method == "labels")
    effect.refresh()
    rows = effect.index
    wall = (r[rows] > 10e-6) & (r[rows] < 35e-6)
    rows = rows[wall]
    normal = effect.normals(rows)
    radial = ((p[rows, 0] - cx) * normal[:, 0] + (p[rows, 1] - cy) * normal[:, 1]) / r[rows]
    return {"count": int(rows.size), "n_z": normal[:, 2], "radial": radial,
            "exact_n_z": math.sin(a), "exact_radial": -math.cos(a)}


def hot_box_cooling(comm, temperature=1000.0, end=0.02, dx=5e-6) -> dict:
    """A uniformly hot box cooling by convection and radiation from every face, against
    the lumped solution ``rho c V dT/dt = -A (h (T - T_inf) + eps sigma (T^4 - T_inf^4))``
    (scipy's ``solve_ivp`` to ``rtol = 1e-12``), over the temperature drop (40 K in 0.02
    s): ``mean_error``, the box's mean temperature (from its stored energy, summed over
    the particles); ``error``, the hottest and the coldest particle. Conduction keeps the
    box nearly uniform (its Biot number ``h_eff (V/A) / k`` is about 1.5e-5): the
    particles stay within the inner profile's few hundredths of a kelvin of the lumped
    solution (8e-4 of the drop, the same at 5 and 2.5 um), and the mean, whose losses
    see that profile only at second order, within 2.5e-5."""
    from scipy.integrate import solve_ivp

    cfg = hot_box(temperature, f"domain.dx={dx}", f"time.end={end}")
    series = base.run(cfg, comm)["series"]
    d, m = cfg.domain, cfg.material
    area, volume = box_area(cfg), d.lx * d.ly * d.lz

    def rate(t, y):
        return -area * surface_loss(cfg, y) / (m.density * m.heat_capacity * volume)

    t = np.array([row["time"] for row in series])
    lumped = solve_ivp(rate, (0.0, t[-1]), [temperature], t_eval=t, method="DOP853",
                       rtol=1e-12, atol=1e-9).y[0]
    hottest = np.array([row["max_temperature"] for row in series])
    coldest = np.array([row["min_temperature"] for row in series])
    mean = temperature + np.array([row["stored"] for row in series]) / (
        m.density * m.heat_capacity * volume)
    drop = temperature - lumped[-1]
    error = max(np.abs(hottest - lumped).max(), np.abs(coldest - lumped).max()) / drop
    return {"error": float(error), "mean_error": float(np.abs(mean - lumped).max() / drop),
            "drop": float(drop), "steps": len(series)}
