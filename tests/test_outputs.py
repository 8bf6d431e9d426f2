"""Outputs asked for: snapshot time series that meshio reads back, and the figures."""

import meshio
import numpy as np
import pytest

import fdem


@pytest.fixture(scope="module")
def crushed():
    theta = np.linspace(0.0, 2.0 * np.pi, 400, endpoint=False)
    disc = 1e-3 * np.column_stack([np.cos(theta), np.sin(theta)])
    return fdem.crush(disc, mesh_size=0.25e-3, loading=fdem.Loading(speed=0.1),
                      recording=fdem.Recording(outputs=("snapshots",), snapshot_strain=1e-3))


def test_snapshots_read_back_with_meshio(tmp_path, crushed):
    path = crushed.write_snapshots(tmp_path / "run")
    assert path.suffix == ".xdmf"
    times = crushed.state["snapshot_time"]
    assert len(times) >= 3 and times[0] == 0.0
    reader = meshio.xdmf.TimeSeriesReader(path)
    points, cells = reader.read_points_cells()
    assert points.shape == (crushed.scene.n_nodes, 3)
    assert [c.type for c in cells] == ["triangle", "quad"]
    last = len(times) - 1
    t, point_data, cell_data = reader.read_data(last)
    assert t == pytest.approx(times[-1])
    assert {"displacement", "velocity"} <= set(point_data)
    assert {"stress", "fragment", "damage", "failed"} <= set(cell_data)
    expected = crushed.state["snapshot_positions"][last] - crushed.scene.points
    np.testing.assert_allclose(point_data["displacement"][:, :2], expected)
    np.testing.assert_array_equal(cell_data["failed"][1], crushed.failed.astype(float))
    assert np.all(np.isfinite(cell_data["stress"][0]))
    assert cell_data["fragment"][0].max() + 1 == crushed.fragments.n_pieces


def test_stress_of_a_uniform_stretch_is_hookes_law():
    square = np.array([[0.0, 0.0], [1e-3, 0.0], [1e-3, 1e-3], [0.0, 1e-3]])
    scene = fdem.compression_scene(square, mesh_size=0.5e-3, cohesive=False,
                                   loading=fdem.Loading(speed=0.1))
    strain = 1e-4
    positions = scene.points * np.array([1.0, 1.0 + strain])
    stress = fdem.post.fields.cauchy_stress(positions, scene)
    solid = scene.solid
    np.testing.assert_allclose(stress[:, 1], (solid.lame_lambda + 2 * solid.shear_modulus)
                               * strain, rtol=2e-4)
    np.testing.assert_allclose(stress[:, 0], solid.lame_lambda * strain, rtol=2e-4)
    np.testing.assert_allclose(stress[:, 2], 0.0, atol=1e-6 * stress[:, 1].max())


def test_figures_are_written(tmp_path, crushed):
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    figure = fdem.post.plot.plot_crack_pattern(crushed)
    assert isinstance(figure, Figure)  # every plot_* function returns its Figure
    figure.savefig(tmp_path / "cracks.png")
    figure = fdem.post.plot.plot_force_displacement(crushed)
    assert isinstance(figure, Figure)
    figure.savefig(tmp_path / "force.png")
    assert (tmp_path / "cracks.png").stat().st_size > 1000
    assert (tmp_path / "force.png").stat().st_size > 1000


def test_no_snapshots_is_a_clear_error(tmp_path):
    theta = np.linspace(0.0, 2.0 * np.pi, 400, endpoint=False)
    disc = 1e-3 * np.column_stack([np.cos(theta), np.sin(theta)])
    result = fdem.crush(disc, mesh_size=0.25e-3, stop=fdem.Stop(strain=1e-4),
                        loading=fdem.Loading(speed=0.1))
    with pytest.raises(fdem.InvalidInputError, match="outputs=\\('snapshots',\\)"):
        result.write_snapshots(tmp_path / "x")
