"""fdem: 2D combined finite-discrete element crushing of single particles.

Meshing and cohesive insertion (this module's public names):

- :func:`mesh_contour` meshes a closed particle contour with gmsh into a :class:`TriMesh`,
  whose :attr:`TriMesh.quality` reports angles, aspect ratios and edge lengths;
- :func:`insert_cohesive` turns it into a :class:`CohesiveMesh` with a zero-thickness
  cohesive element on every internal edge;
- :mod:`fdem.io` writes meshes and fields for ParaView and reads any meshio format.
"""

from . import io
from .cohesive import CohesiveMesh, insert_cohesive
from .contour import normalized_contour, polygon_area, resampled_contour
from .errors import (
    FdemError,
    InvalidContourError,
    InvalidInputError,
    InvalidMeshError,
    MeshingError,
)
from .mesh import MeshQuality, TriMesh, mesh_contour

__all__ = [
    "CohesiveMesh",
    "FdemError",
    "InvalidContourError",
    "InvalidInputError",
    "InvalidMeshError",
    "MeshQuality",
    "MeshingError",
    "TriMesh",
    "insert_cohesive",
    "io",
    "mesh_contour",
    "normalized_contour",
    "polygon_area",
    "resampled_contour",
]
