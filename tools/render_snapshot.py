"""Render HDF5 snapshots of a laser run with matplotlib: a cut through the beam axis.

    .venv/bin/python tools/render_snapshot.py OUT_DIR [--color temperature|label|nz]
        [--frames K] [--png FILE]
    .venv/bin/python tools/render_snapshot.py OUT_DIR OUT_DIR ... --png FILE

Shows the lattice plane through the beam axis (x-z, half of the sheet on each side of
the axis, like the seed's figures 2 and 11), with removed particles left out, coloured
by temperature, by label, or by the z-component of the void colour-function normal of
the surface particles (recomputed from the labels). ``--frames K`` draws K snapshots
side by side at evenly spaced times (the seed's figure 11 has six). Several OUT_DIRs
draw the last snapshot of each side by side (the seed's figure 10 compares resolutions).
"""

from __future__ import annotations

import argparse
import glob
import json
from pathlib import Path

import numpy as np

from psph.geometry import labels as lab
from psph.geometry import workpiece
from psph.io.hdf5 import read_snapshot
from psph.config.scene import from_data
from psph.physics.normals import VoidNormals

LABEL_COLOURS = {0: "#c0392b", 1: "#f5f5f5", 2: "#f39c12"}  # interior, wall, surface


def load_run(out_dir):
    out_dir = Path(out_dir)
    config = from_data(json.loads((out_dir / "scene.json").read_text())).config
    paths = sorted(glob.glob(str(out_dir / "fields" / "step_*.h5")))
    if not paths:
        raise SystemExit(f"no snapshots in {out_dir}/fields (set output.interval)")
    return config, paths


def beam_plane(config, snap):
    """Live particles in the lattice plane y = beam axis (nearest plane)."""
    lattice = config.domain.lattice()
    laser = config.effects.laser
    y_axis = workpiece.of(config.domain, lattice).centre_xy()[1] + (laser.offset_y if laser
                                                                    else 0.0)
    k = int(round((y_axis - lattice.lo[1]) / lattice.dx))
    ijk = lattice.indices(snap["gid"])
    return ijk[:, 1] == k, lattice, ijk


def normal_z(config, snap, lattice, rows):
    """Void-normal n_z of ``rows`` from the snapshot's labels (removed = void)."""
    removed = snap["removed_particles"]["gid"]
    all_gid = np.concatenate([snap["gid"], removed])
    all_label = np.concatenate([snap["label"], np.full(removed.size, lab.REMOVED,
                                                       dtype=np.int8)])
    normals = VoidNormals(lattice, lattice.indices(all_gid),
                          config.numerics.h_over_dx * lattice.dx, config.numerics.kernel,
                          config.domain.is_solid)
    return normals(all_label, rows)[:, 2]  # the live particles come first


def draw(ax, config, snap, colour, vmax=None):
    plane, lattice, ijk = beam_plane(config, snap)
    x = snap["position"][plane, 0] * 1e6
    z = snap["position"][plane, 2] * 1e6
    size = max(2.0, 900.0 / lattice.counts[0])
    if colour == "temperature":
        im = ax.scatter(x, z, c=snap["temperature"][plane], s=size, cmap="inferno",
                        vmin=config.material.initial_temperature,
                        vmax=vmax or config.material.melting_temperature, marker="s")
    elif colour == "label":
        colours = [LABEL_COLOURS[int(v)] for v in snap["label"][plane]]
        im = ax.scatter(x, z, c=colours, s=size, marker="s", edgecolors="#999999",
                        linewidths=0.2)
    else:
        rows = np.flatnonzero(plane & lab.is_surface(snap["label"]))
        ax.scatter(x, z, c="#dddddd", s=size, marker="s")
        nz = normal_z(config, snap, lattice, rows)
        im = ax.scatter(snap["position"][rows, 0] * 1e6, snap["position"][rows, 2] * 1e6, c=nz,
                        s=size, cmap="coolwarm", vmin=-1, vmax=1, marker="s")
    ax.set_aspect("equal")
    ax.set_xlim(lattice.lo[0] * 1e6 - 2, lattice.hi[0] * 1e6 + 2)
    ax.set_ylim(lattice.lo[2] * 1e6 - 2, lattice.hi[2] * 1e6 + 2)
    particles = snap["gid"].size + snap["removed_particles"]["gid"].size
    ax.set_title(f"t = {snap['time'] * 1e6:.1f} us, {particles:,} particles", fontsize=8)
    ax.set_xlabel("x (um)")
    return im


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("out_dir", nargs="+")
    p.add_argument("--color", default="temperature", choices=("temperature", "label", "nz"))
    p.add_argument("--frames", type=int, default=1)
    p.add_argument("--png")
    args = p.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if len(args.out_dir) == 1:
        config, paths = load_run(args.out_dir[0])
        picks = np.unique(np.linspace(0, len(paths) - 1, args.frames).round().astype(int))
        frames = [(config, paths[k]) for k in picks]
    else:
        frames = [(c, p[-1]) for c, p in map(load_run, args.out_dir)]
    fig, axes = plt.subplots(1, len(frames), figsize=(2.4 * len(frames) + 1.2, 4.0),
                             squeeze=False, sharey=True)
    im = None
    for ax, (config, path) in zip(axes[0], frames):
        im = draw(ax, config, read_snapshot(path), args.color)
    axes[0][0].set_ylabel("z (um)")
    if args.color != "label" and im is not None:
        fig.colorbar(im, ax=axes[0].tolist(), shrink=0.8,
                     label="T (K)" if args.color == "temperature" else "n_z")
    png = args.png or str(Path(args.out_dir[0]) / f"cut_{args.color}.png")
    fig.savefig(png, dpi=130, bbox_inches="tight")
    print(png)


if __name__ == "__main__":
    main()
