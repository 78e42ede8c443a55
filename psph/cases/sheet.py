"""A heated sheet: conduction plus the effects a scene names (case ``sheet``).

This is the seed's laser-drilling model (section 2, 3.2 and 4.2; ``docs/laser-model.md``)
and, with other effects, its verification cases: the flat plate under a uniform flux,
a cooling hot box. The sheet ``[0, lx] x [0, ly] x [0, lz]`` (SI units) carries a
node-centred lattice; the top face is ``z = lz`` and the beam points down -z.

What the sheet adds to the shared set-up and step (:mod:`psph.cases.base`):

- labels (:mod:`psph.geometry.labels`): the top face is SURFACE, the other faces WALL; the
  surface rows (WALL and SURFACE, rows cut by a one-sided wall, and rows whose support
  lost a particle) are assembled with the surface scheme, by one rule
  (:meth:`SheetCase.surface_flags`) for set-up, removal and restore;
- the effects of ``[effects.*]``, with a :class:`psph.physics.effects.base.Context` over the
  sheet's particles, labels and material;
- the watchdog, and per-step diagnostics with the energy ledger
  (:mod:`psph.cases.sheet_report`);
- the output: ``diagnostics.csv``, ``summary.json``, ``fields.npz``, HDF5 snapshots
  and checkpoints, each an observer of the loop.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from psph.geometry import labels
from psph.cases import sheet_report
from psph.cases.base import Case, register
from psph.config.sheet import Sheet
from psph.numerics.coupling import (INTERIOR_SET, NO_ROW, SURFACE_SET, average, flipped_columns,
                                    own_is_pair, row_sets)
from psph.stepping.diagnostics import EnergyLedger, TimeSeries
from psph.physics.effects.base import Context, build as build_effects, registry as effect_registry
from psph.physics.effects.losses import hottest
from psph.errors import OutputError, WatchdogError
from psph.io import disk, results
from psph.log import logger
from psph.numerics.kernels import SUPPORT_FACTOR
from psph.geometry import workpiece
from psph.numerics.schemes.stability import ONE_SIDED_SCHEMES
from psph.stepping.discretisation import Plan, Rows, build
from psph.stepping.simulation import Simulation
from psph.stepping.watchdog import Watchdog


@register
class SheetCase(Case):
    Config = Sheet

    # --- set-up --------------------------------------------------------------------
    def plan(self) -> Plan:
        cfg = self.config
        num = cfg.numerics
        lattice = cfg.domain.lattice()
        self.workpiece = workpiece.of(cfg.domain, lattice)
        if self.workpiece.solid and self.workpiece.part.flipped and self.comm.is_root:
            logger(self.comm).warning(
                f"domain.mesh = {cfg.domain.mesh!r}: its normals pointed inward (every shell "
                f"enclosed a negative volume), so all its triangles were flipped")
        return Plan(
            lattice=lattice, numerics=num, parallel=cfg.parallel,
            alpha=cfg.material.diffusivity, t_begin=0.0, t_end=cfg.time.end, rows=self._rows,
            what=(f"this operator ({num.scheme}/{num.surface_scheme}, {num.kernel}, "
                  f"h = {num.h_over_dx} dx)"),
            volumes="full" if num.volumes == "own" else num.volumes,
            surface_scheme=num.surface_scheme,
            mirror=(lattice.lo, lattice.hi) if num.walls == "mirror" else None,
            cloud="lattice",
            one_sided_scheme=num.surface_scheme if num.walls == "one_sided" else None,
            diffusivity_ratio=max([1.0] + [effect_registry()[name].diffusivity_ratio(p, cfg)
                                           for name, p in cfg.effects.named().items()]),
            keep=self.workpiece.mask,
            source_stiffness=sum(effect_registry()[name].stiffness(p, cfg)
                                 for name, p in cfg.effects.named().items()),
        )

    def _rows(self, particles) -> Rows:
        """Labels and the row rule, once the particles are distributed."""
        num = self.config.numerics
        self.lattice = lattice = self.workpiece.lattice
        n = particles.n_owned
        if num.volumes == "own":  # a part's boundary cells: the part of them inside it
            particles.volume[:] = self.workpiece.own_volumes()[particles.gid]
        self.ijk = np.ascontiguousarray(lattice.indices(particles.gid).astype(np.int32))
        self.label = self.workpiece.labels(self.ijk)
        radius = SUPPORT_FACTOR * num.h_over_dx * lattice.dx
        cut = None  # the rows whose support a wall cuts, found once
        # one-sided walls: the rows of a scheme that grows there get the surface scheme
        self.one_sided_rows = np.zeros(n, dtype=np.bool_)
        if num.walls == "one_sided" and num.scheme in ONE_SIDED_SCHEMES:
            cut = self.workpiece.one_sided(self.ijk[:n], particles.positions[:n], radius)
            self.one_sided_rows = cut
        self.truncated = np.zeros(n, dtype=np.bool_)
        if self.workpiece.solid and num.truncated_rows == "surface_scheme":
            # a part's rows cut by its surface are treated as those cut by removal
            if cut is None:
                cut = self.workpiece.one_sided(self.ijk[:n], particles.positions[:n], radius)
            self.truncated = cut.copy()
        template, found = self.workpiece.template(self.ijk[:n], radius)
        return Rows(surface=self.surface_flags(np.arange(n)), template=template,
                    use_template=num.template and found)

    def surface_flags(self, rows) -> np.ndarray:
        """Which of the owned ``rows`` are assembled with the surface scheme: WALL and
        SURFACE labels, rows on one-sided supports at the walls (``walls = "one_sided"``)
        and rows whose support lost a particle (``truncated_rows = "surface_scheme"``).
        The one rule for set-up, removal and checkpoint restore."""
        return (labels.is_surface(self.label[rows]) | self.one_sided_rows[rows]
                | self.truncated[rows])

    def rebuild_rows(self, rows, alive, cut=None):
        """Re-assemble ``rows`` over their live neighbours after labels changed
        (:attr:`psph.physics.effects.base.Context.rebuild_rows`): ``cut`` marks rows whose
        support lost a particle; the stable step's record follows the new rows."""
        if cut is not None and self.config.numerics.truncated_rows == "surface_scheme":
            self.truncated[cut] = True
        op = self.sim.operator
        p = self.sim.particles
        op.rebuild_rows(rows, p.positions, p.volume, alive, self.surface_flags(rows))
        if not op.averaged:  # the averaged rows are recorded once averaged (average_rows)
            self.reporter.rebuilt_rows_bound(op.stability_bound(rows))

    def couple_rows(self):
        """After a step's labels went through the halo: exchange the rows' sets and give
        the rows that list a particle whose set changed their cross pairs' shared
        conductance (``numerics.coupling = "pairs"``; :mod:`psph.numerics.coupling`): interior
        rows change those entries only, surface rows of a scheme other than the pair
        scheme are re-assembled. Collective."""
        sim = self.sim
        op = sim.operator
        owned, ghosts = flipped_columns(op, sim.halo, sim.particles.n_owned)
        self._recouple(op.rows_listing(owned, ghosts), record=True)

    def average_rows(self):
        """After a step's rows were rebuilt: give the pairs that touch them the mean of
        their rows' conductances (``numerics.coupling = "average"``; collective)."""
        sim = self.sim
        changed = average(sim.operator, sim.halo, sim.particles.volume, sim.particles.gid)
        self.reporter.rebuilt_rows_bound(sim.operator.stability_bound(changed))

    def _recouple(self, rows, record):
        """Re-couple ``rows`` after a particle they list changed set: the interior rows'
        cross entries, or whole surface rows where the surface scheme is not the pair
        scheme; ``record``: keep the stable step's record of the changed rows."""
        sim = self.sim
        op = sim.operator
        sets = op.sets_of(rows)
        alive = self.label != labels.REMOVED
        for row_set in (INTERIOR_SET, SURFACE_SET):
            chosen = rows[sets == row_set]
            if chosen.size == 0 or own_is_pair(op, row_set):
                continue
            if row_set == INTERIOR_SET:
                op.recouple(chosen, sim.particles.positions, sim.particles.volume)
            else:
                op.rebuild_rows(chosen, sim.particles.positions, sim.particles.volume, alive,
                                self.surface_flags(chosen))
            if record:
                self.reporter.rebuilt_rows_bound(op.stability_bound(chosen))

    def simulation(self) -> Simulation:
        cfg = self.config
        comm = self.comm
        t_start = time.perf_counter()
        built = build(self.plan(), comm)
        mat = cfg.material
        p = built.particles
        n = p.n_owned
        field = np.full(p.n_local, mat.initial_temperature)
        ledger = EnergyLedger()
        self.heat_capacity = mat.density * mat.heat_capacity * p.volume[:n]
        self.context = Context(
            comm=comm, particles=p, halo=built.halo, operator=built.operator, ledger=ledger,
            material=mat, lattice=self.lattice, workpiece=self.workpiece, ijk=self.ijk,
            label=self.label,
            heat_capacity=self.heat_capacity, kernel=cfg.numerics.kernel, dt=built.dt,
            changed=np.zeros(n, dtype=np.bool_), rebuild_rows=self.rebuild_rows,
            face_spread=self._face_spread(built),
            cut_spread=cfg.numerics.cut_flux == "spread")
        watchdog = Watchdog(cfg.watchdog, self.label)
        self.reporter = sheet_report.SheetReport(self, watchdog)
        effects = build_effects(cfg.effects.named(), self.context)
        laser = next((e for e in effects if e.name == "laser"), None)
        removal = next((e for e in effects if e.name == "removal"), None)
        if removal is not None:  # what leaves in a step is not the watchdog's
            watchdog.leaving = removal.molten
        # what the beam puts into the intact face (its absorbers at set-up), for a person
        self.beam = None if laser is None else {
            "intact_face_W": comm.sum(laser.power), "profile_W": laser.params.absorbed_power}
        hooks = {"pairs": [self.couple_rows], "average": [self.average_rows]}
        self.sim = Simulation(built, field, self.context, effects,
                              checks=[watchdog, self.reporter],
                              diagnostics=self.reporter.diagnostics,
                              relabelled=hooks.get(built.operator.coupling, []))
        comm.barrier()
        self.setup_times = {**built.timings, "setup": comm.max(time.perf_counter() - t_start)}
        return self.sim

    def _face_spread(self, built):
        """The top face's flux images (:mod:`psph.numerics.face_images`) where the scene's
        beam meets a mirrored top face and ``numerics.surface_flux = "images"``; None
        otherwise (collective)."""
        cfg = self.config
        num = cfg.numerics
        if (num.surface_flux != "images" or num.walls != "mirror" or self.workpiece.solid
                or cfg.effects.named().get("laser") is None):
            return None
        from psph.numerics import face_images

        p = built.particles
        n = p.n_owned
        return face_images.build(p.positions, p.volume, n, built.operator, built.halo,
                                 self.lattice.lo, self.lattice.hi,
                                 self.workpiece.column_area(p.gid[:n]))

    # --- the run's observers ---------------------------------------------------------
    def observers(self, sim, keep_fields=False, progress=None) -> list:
        from psph.io.checkpoint import Checkpoints
        from psph.stepping.progress import ProgressBar
        from psph.config.scene import to_data

        self.keep_fields = keep_fields
        out = Path(self.out_dir) if self.out_dir else None
        self.series = TimeSeries(out / "diagnostics.csv" if out is not None else None, self.comm)
        watchers = [results.OutputDirectory(out, self.comm, {"scene.json": to_data(self.config)})
                    if out is not None else None, self.series]
        output = self.config.output
        if out is not None and output.interval > 0:
            from psph.io.series import SnapshotSeries

            watchers.append(SnapshotSeries(out, self.comm, output.interval, self.snapshot))
        if out is not None and output.checkpoint_every:
            watchers.append(Checkpoints(out, self.comm, output.checkpoint_every,
                                        {"scene": to_data(self.config)}))
        bar = progress if callable(getattr(progress, "after_step", None)) else ProgressBar(
            self.comm, sim.steps, progress)
        return [w for w in (*watchers, bar, self) if w is not None]

    def snapshot(self, sim):
        """This rank's particles for an HDF5 snapshot (live ones, or all of them)."""
        n = sim.particles.n_owned
        label = self.label[:n]
        gone = label == labels.REMOVED
        mine = np.ones(n, dtype=bool) if self.config.output.all_particles else ~gone
        p = sim.particles
        particles = {"position": p.positions[:n][mine],
                     "temperature": sim.temperature(sim.field)[:n][mine],
                     "label": label[mine], "gid": p.gid[:n][mine]}
        if self.config.output.all_particles:
            particles["live"] = (~gone).astype(np.uint8)
        removal = sim.effect("removal")
        when = removal.removed_time if removal is not None else np.full(n, np.nan)
        removed = {"gid": p.gid[:n][gone], "position": p.positions[:n][gone],
                   "time": when[gone]}
        return particles, removed

    def finish(self, sim):
        comm = self.comm
        summary = self.reporter.summary(sim, self.series, sim.loop_time)
        output = self.config.output
        fields = None
        if self.keep_fields or (self.out_dir and output.fields):
            fields = self.reporter.gather_fields(sim)
        summary["memory"] = results.peak_memory(comm)
        if self.out_dir:  # the fields first: summary.json marks a run that is complete
            out = Path(self.out_dir)
            if output.fields:
                disk.write(comm, "fields", out / "fields.npz",
                           lambda: results.write_fields(out / "fields.npz", fields))
            disk.write(comm, "summary", out / "summary.json",
                       lambda: results.write_json(out / "summary.json", summary))
        self.result = {"summary": summary, "series": self.series.rows,
                       "fields": fields if self.keep_fields else None}

    def disk_need(self, sim):
        """``fields.npz``, if the run writes it (collective)."""
        if not (self.out_dir and self.config.output.fields):
            return None
        return disk.Item("fields file", 1, self.reporter.fields_bytes(sim))

    def failed(self, sim, error):
        comm = self.comm
        fields = self.reporter.gather_fields(sim)  # collective, like the summary
        summary = self.reporter.summary(sim, self.series, sim.loop_time)
        summary["memory"] = results.peak_memory(comm)
        if not self.out_dir:
            return
        out = Path(self.out_dir)

        def write():
            results.write_json(out / "failure.json", {"error": str(error), "step": sim.step_index,
                                                      "time": sim.t, "summary": summary})
            results.write_fields(out / "fields_at_failure.npz", fields)

        try:
            disk.write(comm, "failure", out / "failure.json", write)
        except OutputError as exc:  # the watchdog's stop stays what the run ends with
            raise WatchdogError(f"{error}; and its files could not be written: {exc}") from None

    # --- checkpoints -----------------------------------------------------------------
    def state(self) -> dict:
        n = self.sim.particles.n_owned
        part = {"workpiece": self.workpiece.part.digest()} if self.workpiece.solid else {}
        return {"label": self.label[:n], "truncated": self.truncated,
                **self.reporter.state(), **part}

    def verify(self, state: dict):
        """Refuse a checkpoint of another part (another mesh, or placed otherwise)."""
        if self.workpiece.solid and state.get("workpiece") != self.workpiece.part.digest():
            return (f"the checkpoint was written for another part (digest "
                    f"{state.get('workpiece')}, this scene's {self.workpiece.part.digest()}): "
                    f"the mesh file changed, or its placement")
        return None

    def restore(self, state: dict) -> None:
        n = self.sim.particles.n_owned
        self.label[:n] = state["label"]
        self.sim.halo.update(self.label)
        self.truncated[:] = state["truncated"]
        self.reporter.restore(state)

    def after_restore(self, sim) -> None:
        """Rebuild every row that lost a neighbour to removal, changed set, or lists a
        particle that changed set (the same weights, bit for bit, as the unbroken run's),
        and the sources' lists."""
        op = sim.operator
        n = sim.particles.n_owned
        alive = self.label != labels.REMOVED
        sets = np.where(alive[:n], row_sets(None, self.surface_flags(np.arange(n))), NO_ROW)
        flipped = op.assign_sets(sets, sim.halo.update)
        lost = op.rows_with_column(~alive)
        listing = (op.rows_with_column(flipped) if op.coupling == "pairs"
                   else np.zeros(op.n_rows, dtype=np.bool_))
        rows = np.flatnonzero(lost | ~alive[:n] | flipped[:n])
        op.rebuild_rows(rows, sim.particles.positions, sim.particles.volume, alive,
                        self.surface_flags(rows))
        op.forget_changed_sets()
        listing[rows] = False
        self._recouple(np.flatnonzero(listing), record=False)
        if op.averaged:
            average(op, sim.halo, sim.particles.volume, sim.particles.gid)
        for source in sim.sources:
            source.refresh()

    # --- reports ---------------------------------------------------------------------
    def check_summary(self, sim) -> str:
        particles = self.comm.sum(sim.particles.n_owned)
        st = sim.stability
        return (f"valid sheet scene; {particles} particles, {sim.steps} steps of "
                f"{sim.dt:.4g} s, chi {st['chi']} (stable up to {st['chi_stable']:.4g}), "
                f"effects: {', '.join(e.name for e in sim.effects) or 'none'}"
                + (f"; the losses' stiffness at {hottest(self.config):.5g} K lowers the stable "
                   f"chi by {100 * st['source_shift'] / st['spectral_bound']:.2g} %"
                   if st.get("source_shift") else "")
                + "".join(f"; {line}" for line in sheet_report.beam_line(self.beam)))

    def report(self, result: dict, scene_name: str) -> str:
        return sheet_report.format_summary(scene_name, result["summary"], self.out_dir)

    def json_result(self, result: dict) -> dict:
        return result["summary"]
