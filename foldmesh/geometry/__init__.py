"""Kernels on arrays shared by the stages; imports no stage.

- :mod:`~foldmesh.geometry.intersect` — triangle–triangle intersection (numba), chaining, self-intersections
- :mod:`~foldmesh.geometry.segments` — 2D segment crossings, clipping polylines to a box
- :mod:`~foldmesh.geometry.neighbors` — k-nearest neighbourhoods, tangent frames, oriented normals, surface graphs
- :mod:`~foldmesh.geometry.proximity` — closest points on triangle sets
- :mod:`~foldmesh.geometry.resample` — resampling of loops and polylines at a target length
- :mod:`~foldmesh.geometry.quality` — tetrahedron quality measures
- :mod:`~foldmesh.geometry.random_field` — smooth seeded random depth fields (realizations of an ensemble)
- :mod:`~foldmesh.geometry.jit` — numba compilation with a cache that a second process reuses
- :mod:`~foldmesh.geometry.validate` — array validation at the kernels' public edge
"""
