"""Export an HDF5 snapshot to VTU (serial, through meshio), for tools that prefer it.

    .venv/bin/python -m psph.io.vtu out/laser_27k/fields/step_000129.h5 [out.vtu]
"""

from __future__ import annotations

import sys
from pathlib import Path

import meshio
import numpy as np

from psph.io.hdf5 import read_snapshot


def export_vtu(h5_path, vtu_path=None) -> Path:
    """Write the live particles of a snapshot as VTU vertex cells with their fields."""
    snap = read_snapshot(h5_path)
    vtu_path = Path(vtu_path) if vtu_path else Path(h5_path).with_suffix(".vtu")
    n = snap["gid"].size
    mesh = meshio.Mesh(
        snap["position"], [("vertex", np.arange(n).reshape(-1, 1))],
        point_data={"temperature": snap["temperature"], "label": snap["label"].astype(np.int32),
                    "rank": snap["rank"], "gid": snap["gid"]},
    )
    mesh.write(vtu_path)
    return vtu_path


if __name__ == "__main__":
    print(export_vtu(*sys.argv[1:3]))
