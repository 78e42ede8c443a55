"""Particle labels: every particle carries one of four (seed section 3.2,
``laser-model.md``):

=========  =====  ===========================================================
label      value  meaning
=========  =====  ===========================================================
INTERIOR   0      active, computed with the scene's scheme
WALL       1      on an outer face of the sheet (not the top face)
SURFACE    2      laser surface: the top face, and every surface removal opens
REMOVED    3      molten and deleted: read by no weight, no sum, no normal
=========  =====  ===========================================================

WALL and SURFACE rows are the *surface rows*: their Laplacian uses the surface scheme
(PSE, the seed's choice) over their active neighbours.
"""

from __future__ import annotations

import numpy as np

INTERIOR = np.int8(0)
WALL = np.int8(1)
SURFACE = np.int8(2)
REMOVED = np.int8(3)
NAMES = {0: "interior", 1: "wall", 2: "surface", 3: "removed"}
"""Label value -> name (the keys of the run summary's label counts)."""


def initial_labels(ijk, counts) -> np.ndarray:
    """Labels of a fresh sheet: the top face (``iz = nz - 1``) is SURFACE, the other
    outer faces are WALL, the rest INTERIOR. A pure function of the lattice indices,
    so ghosts get the same labels as their owners."""
    counts = np.asarray(counts)
    on_face = np.any((ijk == 0) | (ijk == counts - 1), axis=1)
    label = np.where(on_face, WALL, INTERIOR).astype(np.int8)
    label[ijk[:, 2] == counts[2] - 1] = SURFACE
    return label


def is_surface(label) -> np.ndarray:
    """True for the surface rows (WALL or SURFACE)."""
    return (label == WALL) | (label == SURFACE)
