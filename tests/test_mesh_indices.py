"""Shape indices of the meshed boundary beside those of the contour (issue: shapes).

Meshing at 1 mm replaces the contour by chords about 1 mm long. EI and Rd, which live
on scales well above 1 mm, barely move; Rg, measured with a 5-sample window (about
0.8 mm on a 50 mm particle), sees the chord kinks as roughness and rises by 10-25 %
(``python -m studies bench-meshing --table2`` reports all 180 particles).
"""

import numpy as np
import pytest

import fdem
import shapes

GROUPS = [g for g in shapes.TABLE2_GROUPS if g.name.startswith("Rg=")]


@pytest.mark.parametrize("group", GROUPS, ids=[g.name for g in GROUPS])
def test_meshed_boundary_indices_beside_contour_indices(group, record_property):
    lib = shapes.generate_library(*group.targets, 2, seed=group.seed)
    for i, contour in enumerate(lib.contours):
        mesh = fdem.mesh_contour(contour, 1e-3)
        boundary = mesh.points[mesh.boundary_loops[0]]
        before = shapes.measure(contour).as_array()
        after = shapes.measure(boundary).as_array()
        record_property(f"{group.name} contour EI Rd Rg", before.tolist())
        record_property(f"{group.name} mesh EI Rd Rg", after.tolist())
        change = after / before - 1.0
        assert abs(change[0]) < 0.03
        assert abs(change[1]) < 0.06
        # chords add kinks that the light Rg smoothing counts: rougher, not smoother
        assert 0.0 < change[2] < 0.3
        np.testing.assert_array_equal(before, lib.measured[i])
