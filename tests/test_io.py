"""meshio round trips of meshes and fields."""

from __future__ import annotations

import importlib.util

import meshio
import numpy as np
import pytest

import fdem
from fdem import io

HAS_H5PY = importlib.util.find_spec("h5py") is not None


def disc(radius: float = 0.005, n: int = 200) -> np.ndarray:
    theta = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return radius * np.column_stack([np.cos(theta), np.sin(theta)])


@pytest.fixture(scope="module")
def mesh() -> fdem.TriMesh:
    return fdem.mesh_contour(disc(), 1e-3)


FORMATS = [
    "vtu",
    "vtk",
    pytest.param("xdmf", marks=pytest.mark.skipif(not HAS_H5PY, reason="XDMF needs h5py")),
]


@pytest.mark.parametrize("suffix", FORMATS)
def test_round_trip_with_cell_and_point_data(tmp_path, mesh, suffix):
    rng = np.random.default_rng(0)
    cell_data = {
        "damage": rng.random(mesh.n_triangles),
        "stress": rng.random((mesh.n_triangles, 3)),
        "fragment": np.arange(mesh.n_triangles, dtype=np.int64),
    }
    point_data = {"displacement": rng.random((mesh.n_nodes, 2))}
    path = tmp_path / f"mesh.{suffix}"
    io.write_mesh(path, mesh, point_data=point_data, cell_data=cell_data)
    back, points_back, cells_back = io.read_mesh_with_data(path)
    np.testing.assert_array_equal(back.points, mesh.points)
    np.testing.assert_array_equal(back.triangles, mesh.triangles)
    assert back.points.dtype == np.float64 and back.triangles.dtype == np.int64
    for name, values in cell_data.items():
        np.testing.assert_array_equal(cells_back[name], values)
    # 2D vectors on nodes are stored as 3-vectors with z = 0, like the points.
    np.testing.assert_array_equal(points_back["displacement"][:, :2], point_data["displacement"])
    assert np.all(points_back["displacement"][:, 2] == 0.0)
    assert np.array_equal(io.read_mesh(path).triangles, mesh.triangles)


def test_written_points_are_padded_to_3d_with_zero_z(tmp_path, mesh):
    path = tmp_path / "mesh.vtu"
    io.write_mesh(path, mesh)
    raw = meshio.read(path)
    assert raw.points.shape == (mesh.n_nodes, 3)
    assert np.all(raw.points[:, 2] == 0.0)


def test_cohesive_mesh_with_cohesive_cells(tmp_path, mesh):
    cohesive = fdem.insert_cohesive(mesh)
    path = tmp_path / "cohesive.vtu"
    damage = np.linspace(0.0, 1.0, cohesive.n_cohesive)
    io.write_mesh(
        path,
        cohesive,
        cell_data={"fragment": np.zeros(cohesive.n_triangles)},
        cohesive_data={"damage": damage},
    )
    raw = meshio.read(path)
    assert [block.type for block in raw.cells] == ["triangle", "quad"]
    np.testing.assert_array_equal(raw.cells[1].data, cohesive.cohesive_nodes)
    np.testing.assert_array_equal(raw.cell_data["damage"][1], damage)
    assert np.all(np.isnan(raw.cell_data["damage"][0]))  # no damage field on triangles
    with pytest.raises(ValueError, match="quad"):
        io.read_mesh(path)
    solid, _, cells = io.read_mesh_with_data(path, strict=False)
    np.testing.assert_array_equal(solid.triangles, cohesive.triangles)
    np.testing.assert_array_equal(cells["fragment"], np.zeros(cohesive.n_triangles))


def test_reader_drops_lines_points_and_unused_nodes():
    points = np.array([[9.0, 9.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    source = meshio.Mesh(
        points,
        [("vertex", [[0]]), ("line", [[1, 2]]), ("triangle", [[1, 3, 2]])],
        point_data={"T": np.array([5.0, 1.0, 2.0, 3.0])},
        cell_data={"id": [np.array([7]), np.array([8]), np.array([9])]},
    )
    mesh, point_data, cell_data = io.from_meshio(source)
    np.testing.assert_array_equal(mesh.points, points[1:, :2])
    np.testing.assert_array_equal(mesh.triangles, [[0, 1, 2]])  # clockwise input reoriented
    np.testing.assert_array_equal(point_data["T"], [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(cell_data["id"], [9])


def test_reader_rejects_non_planar_and_triangle_free_meshes():
    tilted = meshio.Mesh(np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 1]]), [("triangle", [[0, 1, 2]])])
    with pytest.raises(ValueError, match="planar"):
        io.from_meshio(tilted)
    lines = meshio.Mesh(np.array([[0.0, 0], [1, 0]]), [("line", [[0, 1]])])
    with pytest.raises(ValueError, match="no triangle"):
        io.from_meshio(lines)


def test_writer_checks_field_lengths(tmp_path, mesh):
    with pytest.raises(ValueError, match="damage"):
        io.write_mesh(tmp_path / "x.vtu", mesh, cell_data={"damage": np.zeros(3)})
    with pytest.raises(ValueError, match="CohesiveMesh"):
        io.write_mesh(tmp_path / "x.vtu", mesh, cohesive=True)
