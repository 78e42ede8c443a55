"""Rank-count invariance of a sheet run: the same scene on all ranks and on one."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from psph.cases.base import run
from psph.config.sheet import Sheet
from psph.geometry import workpiece
from psph.geometry.labels import REMOVED
from psph.parallel.decomposition import SlabDecomposition


def beam_on_cut(config: Sheet, ranks: int) -> Sheet:
    """``config`` with the beam axis moved onto the first cut between rank 0 and 1."""
    axis = config.parallel.slab_axis
    lattice = config.domain.lattice()
    cut = SlabDecomposition.for_lattice(lattice, ranks, axis).lower[1]
    centre = workpiece.of(config.domain, lattice).centre_xy()[axis]  # the beam's reference
    key = "offset_x" if axis == 0 else "offset_y"
    laser = replace(config.effects.laser, **{key: float(cut - centre)})
    return replace(config, effects=config.effects.replace(laser=laser))


def compare_with_one_rank(config: Sheet, comm) -> dict:
    """Run ``config`` on ``comm`` and on its rank 0 alone; every rank gets the report.

    The report has the largest temperature difference relative to the largest
    temperature, and whether labels, removal times and the diagnostics series agree
    exactly.
    """
    config = replace(config, output=replace(config.output, dir=""))
    many = run(config, comm, keep_fields=True)
    alone = comm.split(0 if comm.rank == 0 else 1)
    solo = run(config, alone, keep_fields=True) if comm.rank == 0 else None
    report = None
    if comm.is_root:
        a, b = many["fields"], solo["fields"]
        scale = np.abs(b["temperature"]).max()
        series_same = len(many["series"]) == len(solo["series"]) and all(
            ra[k] == rb[k] for ra, rb in zip(many["series"], solo["series"])
            for k in ("n_interior", "n_wall", "n_surface", "n_removed", "full_penetration")
        )
        report = {
            "ranks": comm.size,
            "particles": int(a["gid"].size),
            "removed": int(np.count_nonzero(b["label"] == REMOVED)),
            "same_gid": bool(np.array_equal(a["gid"], b["gid"])),
            "same_labels": bool(np.array_equal(a["label"], b["label"])),
            "same_removal_times": bool(np.array_equal(a["removed_time"], b["removed_time"],
                                                      equal_nan=True)),
            # within a step (the front's cascade interpolates them from the fields)
            "max_removal_time_difference": float(np.nanmax(np.abs(
                a["removed_time"] - b["removed_time"]), initial=0.0)),
            "same_label_counts_every_step": bool(series_same),
            "max_relative_temperature_difference":
                float(np.abs(a["temperature"] - b["temperature"]).max() / scale),
        }
    return comm.bcast(report)
