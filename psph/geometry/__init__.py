"""Workpieces other than the box: parts read from mesh files or made of primitives.

- :mod:`psph.geometry.mesh`: read a closed triangle surface with meshio, check that it
  is closed and consistently oriented, flip it when its orientation is unambiguous;
- :mod:`psph.geometry.primitives`: box, cylinder and sphere, with their triangles;
- :mod:`psph.geometry.inside`: which lattice nodes lie inside a triangle surface
  (ray crossings along each lattice column);
- :mod:`psph.geometry.surface`: the boundary nodes of a node mask, and the area and
  outward normal of the surface each of them represents;
- :mod:`psph.geometry.solid`: a placed part (a mesh, or a union/difference of
  primitives) and its node mask over a bounding lattice;
- :mod:`psph.geometry.workpiece`: what a sheet scene's labels, walls, beam and losses
  read, for the box and for a solid, behind one interface.
"""
