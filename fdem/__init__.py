"""fdem: 2D combined finite-discrete element crushing of single particles.

Meshing and cohesive insertion (this module's public names):

- :func:`mesh_contour` meshes a closed particle contour with gmsh into a :class:`TriMesh`,
  whose :attr:`TriMesh.quality` reports angles, aspect ratios and edge lengths;
- :func:`insert_cohesive` turns it into a :class:`CohesiveMesh` with a zero-thickness
  cohesive element on every internal edge;
- :mod:`fdem.io` writes meshes and fields for ParaView and reads any meshio format.

Crushing (explicit FDEM, seed 003 section 2.1):

- :class:`Elastic`, :class:`CohesiveLaw`, :class:`Rock`, :data:`SANDSTONE` (Table 1) and
  :data:`SANDSTONE_MOHR_COULOMB` (with a Mohr-Coulomb onset shear strength);
- :func:`compression_scene` builds a :class:`Scene` (particle between rigid platens),
  :func:`run` runs it to a :class:`Result`; :func:`crush` does both;
- :func:`load_result` reads a saved :class:`Result`;
- :mod:`fdem.post` reads a result: the crushing measures, the breakage measures in the
  units of breakage models (specific energies, fragment sizes and t_n, new surface,
  loading stiffness), the fields, the figures and the snapshot files.
"""

from . import io, post
from .cohesive import CohesiveMesh, insert_cohesive
from .contour import normalized_contour, polygon_area, resampled_contour
from .errors import (
    DamagedFileError,
    FdemError,
    InadmissibleLawError,
    InstabilityError,
    InvalidContourError,
    InvalidInputError,
    InvalidMeshError,
    MeshingError,
    UnstableTimeStepError,
)
from .loading import AdaptiveLoading
from .materials import SANDSTONE, SANDSTONE_MOHR_COULOMB, CohesiveLaw, Elastic, Rock
from .mesh import MeshQuality, TriMesh, mesh_contour
from .post.measures import Fragments, Peak, first_major_peak
from .result import Result, load_result
from .scene import (
    DEFAULTS,
    Damping,
    FragmentContact,
    Loading,
    Numerics,
    Platens,
    Recording,
    Scene,
    Stop,
    compression_scene,
)
from .solver import crush, run
from .timestep import TimeStep

__all__ = [
    "DEFAULTS",
    "SANDSTONE",
    "SANDSTONE_MOHR_COULOMB",
    "AdaptiveLoading",
    "CohesiveLaw",
    "CohesiveMesh",
    "Elastic",
    "Fragments",
    "Peak",
    "InadmissibleLawError",
    "InstabilityError",
    "Result",
    "Rock",
    "Scene",
    "Damping",
    "FragmentContact",
    "Loading",
    "Numerics",
    "Platens",
    "Recording",
    "Stop",
    "TimeStep",
    "UnstableTimeStepError",
    "compression_scene",
    "crush",
    "first_major_peak",
    "load_result",
    "run",
    "DamagedFileError",
    "FdemError",
    "InvalidContourError",
    "InvalidInputError",
    "InvalidMeshError",
    "MeshQuality",
    "MeshingError",
    "TriMesh",
    "insert_cohesive",
    "io",
    "post",
    "mesh_contour",
    "normalized_contour",
    "polygon_area",
    "resampled_contour",
]
