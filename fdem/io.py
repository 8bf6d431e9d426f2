"""Mesh files through meshio: VTU / XDMF for ParaView, any meshio format for reading.

The package's layout (points ``(n, 2)``) is converted here and only here: meshio gets
points padded with ``z = 0``, which every ParaView reader accepts.

Examples
--------
>>> import numpy as np, tempfile, pathlib
>>> import fdem
>>> mesh = fdem.TriMesh([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], [[0, 1, 2]])
>>> path = pathlib.Path(tempfile.mkdtemp()) / "one.vtu"
>>> fdem.io.write_mesh(path, mesh, cell_data={"damage": np.array([0.5])})
>>> mesh2, point_data, cell_data = fdem.io.read_mesh_with_data(path)
>>> float(cell_data["damage"][0])
0.5
"""

from __future__ import annotations

import contextlib
import io
import logging
import os
from collections.abc import Mapping

import numpy as np

from .cohesive import CohesiveMesh
from .errors import InvalidInputError, InvalidMeshError
from .mesh import TriMesh

__all__ = ["from_meshio", "read_mesh", "read_mesh_with_data", "to_meshio", "write_mesh"]

logger = logging.getLogger(__name__)

# Cell types that may sit beside the triangles of a 2D mesh file without changing the
# mesh: gmsh and others store boundary lines and corner points with it.
_LOWER_DIMENSIONAL = {"vertex", "line", "line3"}

# Largest |z| (relative to the in-plane extent) accepted as a planar mesh.
_PLANAR_TOLERANCE = 1e-12


def _field(name: str, values: np.ndarray, count: int, what: str) -> np.ndarray:
    array = np.asarray(values)
    if array.ndim == 0 or len(array) != count:
        raise InvalidInputError(
            f"{what} field {name!r} has {array.shape[0] if array.ndim else 0} rows, "
            f"expected one per {what} ({count})"
        )
    return array


def _padded(values: np.ndarray) -> np.ndarray:
    """A node field of 2D vectors with a zero third component; other fields unchanged."""
    if values.ndim == 2 and values.shape[1] == 2:
        return np.column_stack([values, np.zeros(len(values), dtype=values.dtype)])
    return values


def to_meshio(
    mesh: TriMesh | CohesiveMesh,
    *,
    point_data: Mapping[str, np.ndarray] | None = None,
    cell_data: Mapping[str, np.ndarray] | None = None,
    cohesive_data: Mapping[str, np.ndarray] | None = None,
    cohesive: bool = False,
):
    """Convert a mesh and its fields to a :class:`meshio.Mesh`.

    Parameters
    ----------
    mesh : TriMesh or CohesiveMesh
        For a :class:`CohesiveMesh` the duplicated nodes are written.
    point_data : mapping of name to (n, ...) arrays, optional
        One row per node. Fields of shape ``(n, 2)`` (2D vectors such as displacements)
        get a zero third component, as the points do: ParaView's vector filters (warp,
        glyphs) and the legacy VTK format need 3-vectors. They read back as ``(n, 3)``.
    cell_data : mapping of name to (m, ...) arrays, optional
        One row per triangle.
    cohesive_data : mapping of name to (k, ...) arrays, optional
        One row per cohesive element; implies ``cohesive=True``.
    cohesive : bool
        Also write the cohesive elements of a :class:`CohesiveMesh` as a block of
        zero-area ``quad`` cells (nodes ``a_A, b_A, b_B, a_B``). Fields missing in one
        block are filled with NaN there, since meshio needs every field on every block.
    """
    import meshio

    if isinstance(mesh, CohesiveMesh):
        points, triangles = mesh.points, mesh.triangles
    elif isinstance(mesh, TriMesh):
        points, triangles = mesh.points, mesh.triangles
    else:
        raise InvalidInputError(
            f"cannot write a {type(mesh).__name__}; need a TriMesh or CohesiveMesh"
        )
    cohesive = cohesive or bool(cohesive_data)
    if cohesive and not isinstance(mesh, CohesiveMesh):
        raise InvalidInputError("cohesive cells can only be written for a CohesiveMesh")

    points3 = np.zeros((len(points), 3), dtype=np.float64)
    points3[:, :2] = points
    cells = [("triangle", np.asarray(triangles, dtype=np.int64))]
    if cohesive:
        cells.append(("quad", np.asarray(mesh.cohesive_nodes, dtype=np.int64)))

    points_out = {
        name: _padded(_field(name, values, len(points), "node"))
        for name, values in (point_data or {}).items()
    }
    triangle_fields = {
        name: _field(name, values, len(triangles), "triangle")
        for name, values in (cell_data or {}).items()
    }
    cohesive_fields = {
        name: _field(name, values, mesh.n_cohesive, "cohesive element")
        for name, values in (cohesive_data or {}).items()
    }
    block_fields = [triangle_fields] + ([cohesive_fields] if cohesive else [])
    block_sizes = [len(triangles)] + ([mesh.n_cohesive] if cohesive else [])
    cells_out: dict[str, list[np.ndarray]] = {}
    for name in {**triangle_fields, **cohesive_fields}:
        template = next(np.asarray(fields[name]) for fields in block_fields if name in fields)
        cells_out[name] = [
            fields[name] if name in fields else np.full((size, *template.shape[1:]), np.nan)
            for fields, size in zip(block_fields, block_sizes, strict=True)
        ]
    return meshio.Mesh(points3, cells, point_data=points_out, cell_data=cells_out)


def require_h5py() -> None:
    """Refuse to write XDMF without h5py, an optional dependency (``pip install
    "fdem-particles[xdmf]"``): meshio's XDMF writer imports it even for XML data."""
    try:
        import h5py  # noqa: F401
    except ImportError:
        raise InvalidInputError('writing XDMF needs the package h5py (pip install h5py, or '
                                'pip install "fdem-particles[xdmf]"); write .vtu instead'
                                ) from None


def write_mesh(
    path: str | os.PathLike,
    mesh: TriMesh | CohesiveMesh,
    *,
    point_data: Mapping[str, np.ndarray] | None = None,
    cell_data: Mapping[str, np.ndarray] | None = None,
    cohesive_data: Mapping[str, np.ndarray] | None = None,
    cohesive: bool = False,
    file_format: str | None = None,
    **writer_options,
) -> None:
    """Write a mesh and fields on it with meshio (format from the suffix by default).

    ``.vtu`` and ``.xdmf`` open directly in ParaView. XDMF needs the optional package
    ``h5py`` (meshio's XDMF writer imports it even for XML data). Other arguments are
    those of :func:`to_meshio`; ``writer_options`` go to :func:`meshio.write`.
    """
    import meshio

    converted = to_meshio(
        mesh,
        point_data=point_data,
        cell_data=cell_data,
        cohesive_data=cohesive_data,
        cohesive=cohesive,
    )
    suffix = os.fspath(path).lower().rsplit(".", 1)[-1]
    if file_format == "xdmf" or (file_format is None and suffix in ("xdmf", "xmf")):
        require_h5py()
    try:
        meshio.write(path, converted, file_format=file_format, **writer_options)
    except (meshio.ReadError, meshio.WriteError, KeyError, ValueError, OSError) as error:
        # an unknown suffix or format is meshio's ReadError ("could not deduce")
        raise InvalidInputError(f"cannot write {path}: {error}") from None
    logger.debug(
        "wrote %s (%d points, %d triangles)", path, len(converted.points), len(mesh.triangles)
    )


def from_meshio(source, *, strict: bool = True) -> tuple[TriMesh, dict, dict]:
    """Convert a :class:`meshio.Mesh` to a :class:`TriMesh` with its fields.

    Parameters
    ----------
    source : meshio.Mesh
        Planar mesh (``z`` zero or absent).
    strict : bool
        Reject cells other than linear triangles, points and lines. Without it, other
        cell blocks (quads, quadratic triangles, cohesive quads) are skipped.

    Returns
    -------
    mesh : TriMesh
        All triangle blocks together; nodes used by no triangle are dropped.
    point_data : dict
        Point fields on the kept nodes.
    cell_data : dict
        Cell fields on the triangles (in block order).
    """
    if not all(hasattr(source, name) for name in ("points", "cells", "cell_data")):
        raise InvalidMeshError(f"source must be a meshio.Mesh, got {type(source).__name__}")
    points = np.asarray(source.points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] not in (2, 3):
        raise InvalidMeshError(f"points must have 2 or 3 columns, got shape {points.shape}")
    if points.shape[1] == 3:
        extent = float(np.ptp(points[:, :2], axis=0).max()) if len(points) else 0.0
        if np.abs(points[:, 2]).max(initial=0.0) > _PLANAR_TOLERANCE * max(extent, 1.0):
            raise InvalidMeshError("the mesh is not planar: its points have non-zero z")
        points = points[:, :2]
    blocks = []
    skipped = []
    for index, block in enumerate(source.cells):
        if block.type == "triangle":
            blocks.append(index)
        elif block.type in _LOWER_DIMENSIONAL:
            continue
        elif strict:
            raise InvalidMeshError(
                f"the file holds {block.type!r} cells; only linear triangles are read "
                "(pass strict=False to skip other cells)"
            )
        else:
            skipped.append(block.type)
    if skipped:
        logger.info("skipped cell blocks of type %s", ", ".join(sorted(set(skipped))))
    if not blocks:
        raise InvalidMeshError("the file holds no triangle cells")
    triangles = np.concatenate([np.asarray(source.cells[i].data, dtype=np.int64) for i in blocks])
    cell_data = {
        name: np.concatenate([np.asarray(values[i]) for i in blocks])
        for name, values in source.cell_data.items()
    }
    mesh = TriMesh(points, triangles)
    compact = mesh.compacted()
    used = np.zeros(len(points), dtype=bool)
    used[mesh.triangles.ravel()] = True
    point_data = {name: np.asarray(values)[used] for name, values in source.point_data.items()}
    return compact, point_data, cell_data


def read_mesh_with_data(
    path: str | os.PathLike, *, file_format: str | None = None, strict: bool = True
) -> tuple[TriMesh, dict, dict]:
    """Read a triangle mesh and its point and cell fields from any meshio format.

    See :func:`from_meshio` for the conversion and the meaning of ``strict``.
    """
    import meshio

    from .errors import DamagedFileError

    if not os.path.isfile(path):
        raise DamagedFileError(f"{path} does not exist: expected a mesh file (any meshio "
                               "format, e.g. .vtu, .msh, .xdmf)")
    said = io.StringIO()
    try:
        # meshio's readers raise anything from KeyError to EOFError, print what failed
        # and, when no reader succeeds, call sys.exit: all of it becomes one error here
        with contextlib.redirect_stdout(said), contextlib.redirect_stderr(said):
            source = meshio.read(path, file_format=file_format)
    except (Exception, SystemExit) as error:
        detail = " ".join(said.getvalue().split()) or f"{type(error).__name__}: {error}"
        raise DamagedFileError(f"{path} cannot be read as a mesh ({detail[:300]})") from None
    return from_meshio(source, strict=strict)


def read_mesh(
    path: str | os.PathLike, *, file_format: str | None = None, strict: bool = True
) -> TriMesh:
    """Read a triangle mesh from any meshio format (fields are dropped)."""
    return read_mesh_with_data(path, file_format=file_format, strict=strict)[0]
