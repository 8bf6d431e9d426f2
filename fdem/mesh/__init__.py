"""Triangle meshes of particles: the :class:`TriMesh` data object and gmsh meshing.

Examples
--------
>>> import numpy as np
>>> import fdem
>>> theta = np.linspace(0.0, 2.0 * np.pi, 2000, endpoint=False)
>>> disc = 0.025 * np.column_stack([np.cos(theta), np.sin(theta)])
>>> mesh = fdem.mesh_contour(disc, 1e-3)
>>> mesh.quality.min_angle > 20.0
True

Modules: :mod:`~fdem.mesh.trimesh` (:class:`TriMesh`, :class:`MeshQuality`) and
:mod:`~fdem.mesh.meshing` (:func:`mesh_contour` with gmsh).
"""

from shapes.polygon import DIAMETER_RANGE

from .meshing import ALGORITHMS, MAX_ELEMENTS, expected_elements, mesh_contour
from .trimesh import MeshQuality, TriMesh

# for the cohesive insertion, which freezes its arrays the same way
from .trimesh import _frozen as _frozen  # noqa: E402

__all__ = ["ALGORITHMS", "DIAMETER_RANGE", "MAX_ELEMENTS", "MeshQuality", "TriMesh",
           "expected_elements", "mesh_contour"]
