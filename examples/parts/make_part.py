"""Write the example part, ``blade.stl``: a straight blade of NACA 0030 section.

The section has a 240 um chord and is 72 um thick; the blade spans 160 um along y. The
surface is closed and oriented outward, and is written in mm, as CAD exports usually
are. ``drill_blade.toml`` places it tilted and drills a hole into its curved face. Run:
``python examples/parts/make_part.py`` (it rewrites ``examples/parts/blade.stl``).
"""

from pathlib import Path

import meshio
import numpy as np

CHORD = 0.240  # mm
THICKNESS = 0.30  # of the chord
SPAN = 0.160  # mm
POINTS = 96  # per side of the section


def section() -> np.ndarray:
    """The closed NACA 00tt profile (x along the chord, z up), counter-clockwise."""
    beta = np.linspace(0.0, np.pi, POINTS + 1)
    x = 0.5 * (1.0 - np.cos(beta))  # cosine spacing: fine at both edges
    half = 5.0 * THICKNESS * (0.2969 * np.sqrt(x) - 0.1260 * x - 0.3516 * x**2
                              + 0.2843 * x**3 - 0.1036 * x**4)  # closed trailing edge
    upper = np.stack([x[::-1], half[::-1]], axis=1)  # trailing edge to leading edge
    lower = np.stack([x[1:-1], -half[1:-1]], axis=1)  # leading edge back, without ends
    return np.concatenate([upper, lower]) * CHORD


def blade():
    profile = section()
    n = profile.shape[0]
    near = np.column_stack([profile[:, 0], np.zeros(n), profile[:, 1]])
    far = near + [0.0, SPAN, 0.0]
    centres = np.array([[profile[:, 0].mean(), 0.0, 0.0], [profile[:, 0].mean(), SPAN, 0.0]])
    points = np.concatenate([near, far, centres])
    k = np.arange(n)
    k1 = (k + 1) % n
    sides = np.concatenate([np.stack([k, k1, n + k1], 1), np.stack([k, n + k1, n + k], 1)])
    cap0 = np.stack([np.full(n, 2 * n), k1, k], 1)  # the y = 0 end, facing -y
    cap1 = np.stack([np.full(n, 2 * n + 1), n + k, n + k1], 1)  # the y = span end
    return points, np.concatenate([sides, cap0, cap1])[:, ::-1]  # outward


if __name__ == "__main__":
    points, triangles = blade()
    out = Path(__file__).with_name("blade.stl")
    meshio.write_points_cells(out, points, [("triangle", triangles)], binary=False)
    print(f"wrote {out}: {triangles.shape[0]} triangles")
