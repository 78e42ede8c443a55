"""The XDMF time series over the HDF5 snapshots, written by the root rank.

A Temporal collection with one Uniform Polyvertex grid per snapshot; each grid has its
own particle count (particles disappear as material is removed), an (N, 1)
connectivity DataItem, ``GeometryType="XYZ"`` over the (N, 3) positions, and the node
attributes temperature, label, rank and gid. The file is rewritten after every
snapshot, so a run stopped at any point leaves a valid series of what was written.
"""

from __future__ import annotations

import os
from pathlib import Path

_ATTRIBUTES = (("temperature", "Float", 8), ("label", "Char", 1), ("rank", "Int", 4),
               ("gid", "Int", 8), ("live", "Char", 1))


_DEFAULT = ("temperature", "label", "rank", "gid")


def write_xdmf(path, snapshots) -> None:
    """Write ``path`` (atomically) for ``snapshots``: dicts with ``path``, ``time``,
    ``step``, ``particles`` and ``datasets`` (the node attributes the file holds; file
    paths are written relative to the XDMF file)."""
    path = Path(path)
    grids = []
    for snap in snapshots:
        n = snap["particles"]
        h5 = os.path.relpath(snap["path"], path.parent)
        attrs = "".join(
            f'        <Attribute Name="{name}" AttributeType="Scalar" Center="Node">\n'
            f'          <DataItem Dimensions="{n}" NumberType="{kind}" Precision="{size}" '
            f'Format="HDF">{h5}:/{name}</DataItem>\n'
            f"        </Attribute>\n"
            for name, kind, size in _ATTRIBUTES if name in snap.get("datasets", _DEFAULT)
        )
        grids.append(
            f'      <Grid Name="step_{snap["step"]}" GridType="Uniform">\n'
            f'        <Time Value="{snap["time"]!r}"/>\n'
            f'        <Topology TopologyType="Polyvertex" NumberOfElements="{n}" NodesPerElement="1">\n'
            f'          <DataItem Dimensions="{n} 1" NumberType="Int" Precision="8" '
            f'Format="HDF">{h5}:/connectivity</DataItem>\n'
            f"        </Topology>\n"
            f'        <Geometry GeometryType="XYZ">\n'
            f'          <DataItem Dimensions="{n} 3" NumberType="Float" Precision="8" '
            f'Format="HDF">{h5}:/position</DataItem>\n'
            f"        </Geometry>\n"
            f"{attrs}"
            f"      </Grid>\n"
        )
    text = (
        '<?xml version="1.0" ?>\n<Xdmf Version="3.0">\n  <Domain>\n'
        '    <Grid Name="psph" GridType="Collection" CollectionType="Temporal">\n'
        + "".join(grids)
        + "    </Grid>\n  </Domain>\n</Xdmf>\n"
    )
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)
