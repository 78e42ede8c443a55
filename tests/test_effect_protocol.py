"""A new effect is one file: this one.

Given two effects defined here alone, against the effect base (a heat source and an
update that keeps per-particle state), when a scene names them, then the scene schema
knows their tables, the run heats exactly as the source says (the energy ledger closes
to round-off), their state goes through a checkpoint, and a restart from it gives the
unbroken run's fields and time series bit for bit. Only ``psph`` (the public API) and
``psph.physics.effects.base`` are used.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

import psph
from psph.physics.effects.base import Source, Update, register, unregister


@dataclass(frozen=True)
class HeaterParams:
    rate: float = 2.0e7  # K/s inside the sphere
    radius: float = 8e-6  # m, around the centre of the sheet

    def __post_init__(self):
        if not (self.rate >= 0 and self.radius > 0):
            raise ValueError(f"effects.heater: rate = {self.rate!r} must be >= 0 and "
                             f"radius = {self.radius!r} > 0")


@register
class Heater(Source):
    """A uniform volumetric heating rate on the live particles inside a sphere."""

    name = "heater"
    Params = HeaterParams
    order = 15  # a source: after the laser (10), before the losses (20, 30)
    ledger = "absorbed"
    reads = ("position",)

    def __init__(self, params, context):
        super().__init__(params, context)
        self.refresh()

    def refresh(self, changed=None):
        ctx = self.context
        n = ctx.n_owned
        centre = 0.5 * (np.asarray(ctx.lattice.lo) + np.asarray(ctx.lattice.hi))
        r = np.linalg.norm(ctx.particles.positions[:n] - centre, axis=1)
        self.index = np.flatnonzero(r < self.params.radius)
        self.power = float(self.params.rate * ctx.heat_capacity[self.index].sum())

    def add_rate(self, temperature, t, out) -> float:
        out[self.index] += self.params.rate
        return self.power

    def max_heating_rate(self, t) -> float:
        return self.params.rate


@dataclass(frozen=True)
class DoseParams:
    threshold: float = 400.0  # K


@register
class Dose(Update):
    """How long each particle has been above a threshold: state that must survive a
    restart, and an output field."""

    name = "dose"
    Params = DoseParams
    order = 60  # an update: after the removal (50)
    reads = ("temperature",)

    def __init__(self, params, context):
        super().__init__(params, context)
        self.time_above = np.zeros(context.n_owned)
        self.steps_seen = 0

    def local_figures(self, field) -> list:
        self.hot = field[: self.context.n_owned] > self.params.threshold
        return [float(np.count_nonzero(self.hot))]

    def after_step(self, field, t, totals) -> int:
        self.time_above[self.hot] += self.context.dt
        self.steps_seen += 1
        self.hot_everywhere = int(totals[0])
        return 0  # no particle changed its label

    def state(self) -> dict:
        return {"time_above": self.time_above, "steps_seen": self.steps_seen}

    def restore(self, state: dict) -> None:
        self.time_above[:] = state["time_above"]
        self.steps_seen = int(state["steps_seen"])

    def output_fields(self) -> dict:
        return {"time_above": self.time_above}


@pytest.fixture(scope="module", autouse=True)
def registered():
    """The two effects exist for this module's tests only."""
    register(Heater)
    register(Dose)
    yield
    unregister("heater")
    unregister("dose")


BUILT_IN_ORDER = ["enthalpy", "laser", "convection", "radiation", "fixed_temperature", "removal"]


def test_effects_apply_in_their_declared_order_not_the_order_of_registration():
    """Registered the other way round, the two plug-ins still apply by their ``order``;
    the built-in ones apply state, sources, losses, then updates, whatever module is
    imported first (a fresh interpreter imports the removal model before the others)."""
    from psph.physics.effects.base import registry
    unregister("heater")
    unregister("dose")
    register(Dose)
    register(Heater)
    order = list(registry())
    assert order == BUILT_IN_ORDER[:2] + ["heater"] + BUILT_IN_ORDER[2:] + ["dose"]
    code = ("import psph.physics.effects.removal, psph.physics.effects.laser; "
            "from psph.physics.effects.base import registry; "
            "from psph.config.effects.schemas import schemas; "
            "print(','.join(registry())); print(','.join(schemas()))")
    import subprocess
    import sys
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120).stdout.split()
    assert out == [",".join(BUILT_IN_ORDER)] * 2


SCENE = """schema_version = 1
case = "sheet"
[domain]
dx = 2.5e-6
lx = 30e-6
ly = 30e-6
lz = 30e-6
[numerics]
scheme = "PSE"
[time]
end = 30e-6
[effects.heater]
rate = 2.0e7
radius = 8e-6
[effects.dose]
threshold = 400.0
[output]
dir = "{out}"
checkpoint_every = 40
"""


def scene_file(tmp_path, out):
    path = tmp_path / "heater.toml"
    path.write_text(SCENE.format(out=out))
    return path


def test_a_new_effect_runs_through_a_scene_and_its_checkpoint(tmp_path):
    out = tmp_path / "run"
    scene = psph.load(str(scene_file(tmp_path, out)))
    unbroken = psph.run(scene, keep_fields=True)
    s, f = unbroken["summary"], unbroken["fields"]
    assert s["effects"] == ["heater", "dose"] and s["steps"] > 80  # their declared order
    # the source heats as declared: with PSE everywhere the ledger closes to round-off
    e = s["energy"]
    assert e["absorbed"] > 0 and e["relative_residual"] < 1e-12
    assert e["stored"] == pytest.approx(e["absorbed"], rel=1e-12)
    # the update's state is an output field: the heated core went above 400 K first
    hot = f["time_above"] > 0
    assert hot.any() and not hot.all()
    assert f["time_above"].max() <= s["t_end"] + 1e-15
    assert (f["temperature"][hot] > 400.0).all()

    # the run wrote checkpoints; continue from the last one, which lies before the end
    latest = (out / "checkpoints" / "latest").read_text().strip()
    assert int(latest.removeprefix("step_")) < s["steps"]
    again = psph.resume(str(out), keep_fields=True)
    for key in ("temperature", "label", "time_above", "gid"):
        np.testing.assert_array_equal(again["fields"][key], f[key])
    drop = ("wall_time",)
    rows = [{k: v for k, v in r.items() if k not in drop} for r in unbroken["series"]]
    assert [{k: v for k, v in r.items() if k not in drop} for r in again["series"]] == rows


def test_the_new_effects_table_is_checked_like_any_other(tmp_path):
    path = scene_file(tmp_path, tmp_path / "o")
    with pytest.raises(ValueError, match=r"unknown key effects\.heater\.rat \(did you mean 'rate'"):
        psph.load(str(path), ["effects.heater.rat=1.0"])
    with pytest.raises(ValueError, match=r"effects\.heater: rate = -1\.0 must be >= 0"):
        psph.load(str(path), ["effects.heater.rate=-1.0"])
