"""The centre-face onset of :mod:`studies.verification.brazilian` on faces of known orientation."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

import fdem
from studies.verification.brazilian import centre_face_onset

LAW = fdem.SANDSTONE.cohesive


def _faces(angles_deg, radii):
    """Faces at ``angles`` to the vertical loading axis, their midpoints at ``radii`` from
    the origin."""
    theta = np.radians(angles_deg)
    tangents = np.column_stack([np.sin(theta), np.cos(theta)])
    return SimpleNamespace(cohesive_midpoints=np.column_stack([np.asarray(radii, float),
                                                               np.zeros(len(theta))]),
                           cohesive_tangents=tangents)


def test_a_face_on_the_axis_opens_at_tn0():
    sigma, angle = centre_face_onset(_faces([0.0, 20.0], [1e-3, 1e-3]), np.zeros(2), LAW, 5e-3)
    assert sigma == pytest.approx(LAW.tn0, rel=1e-12) and angle == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("degrees", [10.0, 25.0])
def test_an_inclined_face_meets_quads_in_the_centre_stress_state(degrees):
    """At the onset stress the face's tractions from (sigma, -3 sigma) lie on the QUADS
    ellipse."""
    sigma, angle = centre_face_onset(_faces([degrees], [0.0]), np.zeros(2), LAW, 1e-3)
    t = math.radians(degrees)
    normal = np.array([math.cos(t), -math.sin(t)])  # normal to the face
    stress = np.diag([sigma, -3.0 * sigma])
    traction = stress @ normal
    tn = traction @ normal
    ts = traction @ np.array([math.sin(t), math.cos(t)])
    assert tn > 0 and angle == pytest.approx(degrees)
    assert (tn / LAW.tn0) ** 2 + (ts / LAW.ts0) ** 2 == pytest.approx(1.0, rel=1e-12)


def test_a_compressed_face_needs_the_mohr_coulomb_strength():
    """At 45 degrees the face is compressed (tn = -sigma) and sheared (ts = 2 sigma): it
    starts at 2 sigma = ts0 + mu sigma."""
    law = fdem.SANDSTONE_MOHR_COULOMB.cohesive
    sigma, _ = centre_face_onset(_faces([45.0], [0.0]), np.zeros(2), law, 1e-3)
    assert 2.0 * sigma == pytest.approx(law.ts0 + law.shear_friction * sigma, rel=1e-12)


def test_faces_beyond_the_reach_do_not_count():
    sigma, angle = centre_face_onset(_faces([0.0, 20.0], [4e-3, 1e-3]), np.zeros(2), LAW, 2e-3)
    assert angle == pytest.approx(20.0) and sigma > LAW.tn0
