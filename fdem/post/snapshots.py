"""Snapshots of a run as an XDMF time series (meshio) that ParaView opens."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..cohesive import CohesiveMesh
from ..errors import InvalidInputError
from ..io import require_h5py, to_meshio
from .fields import cauchy_stress
from .measures import scene_fragments

__all__ = ["write_snapshots"]


def write_snapshots(result, path) -> Path:
    """Write the snapshots of ``result`` (a run with ``Recording(outputs=("snapshots",))``)
    as an XDMF time series: ``path`` ``.xdmf`` plus its ``.h5``.

    Fields: ``displacement`` and ``velocity`` on the (duplicated) nodes; ``stress``
    (Cauchy ``sigma_xx, sigma_yy, sigma_xy``, Pa) and ``fragment`` on the triangles;
    ``damage`` and ``failed`` on the cohesive elements, written as zero-area quads.
    Each field is NaN on the other cell block. Open it in ParaView (Xdmf3 reader).
    """
    import meshio


    if "snapshot_time" not in result.state:
        raise InvalidInputError("this result has no snapshots: run the scene with "
                                "outputs=('snapshots',)")
    require_h5py()
    path = Path(path)
    if path.suffix not in (".xdmf", ".xmf"):
        path = path.with_suffix(path.suffix + ".xdmf")
    path.parent.mkdir(parents=True, exist_ok=True)
    mesh = result.scene.mesh
    cohesive = isinstance(mesh, CohesiveMesh)
    template = to_meshio(mesh, cohesive=cohesive)
    m = mesh.n_triangles
    k = mesh.n_cohesive if cohesive else 0

    def blocks(on_triangles, on_cohesive, columns=()):
        shape = tuple(columns)
        values = [np.asarray(on_triangles, dtype=np.float64) if on_triangles is not None
                  else np.full((m, *shape), np.nan)]
        if cohesive:
            values.append(np.asarray(on_cohesive, dtype=np.float64)
                          if on_cohesive is not None else np.full((k, *shape), np.nan))
        return values

    reference = mesh.points

    def write(name: str) -> None:
        with meshio.xdmf.TimeSeriesWriter(name) as writer:
            writer.write_points_cells(template.points, template.cells)
            for i, time_value in enumerate(result.state["snapshot_time"]):
                positions = result.state["snapshot_positions"][i]
                failed = result.state["snapshot_failed"][i].astype(bool)
                labels = scene_fragments(result.scene, failed).labels
                zeros = np.zeros(len(positions))
                velocities = result.state["snapshot_velocities"][i]
                point_data = {
                    "displacement": np.column_stack([positions - reference, zeros]),
                    "velocity": np.column_stack([velocities, zeros]),
                }
                cell_data = {
                    "stress": blocks(cauchy_stress(positions, result.scene), None, (3,)),
                    "fragment": blocks(labels, None),
                }
                if cohesive:
                    cell_data["damage"] = blocks(None, result.state["snapshot_damage"][i])
                    cell_data["failed"] = blocks(None, failed)
                writer.write_data(float(time_value), point_data=point_data,
                                  cell_data=cell_data)

    # meshio 5.3's TimeSeriesWriter puts the .h5 in the working directory, not beside
    # the .xdmf: write from the target directory (this changes the process's working
    # directory for the duration of the call)
    here = os.getcwd()
    os.chdir(path.parent)
    try:
        write(path.name)
    finally:
        os.chdir(here)
    return path

