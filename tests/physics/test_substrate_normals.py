"""Substrates: every surface's unit normal is normal, oriented as ``J_x x J_y``, and has the
first and second derivatives it claims (a bending angle measured about it needs both)."""

from __future__ import annotations

import numpy as np
import pytest

from crawl_env.physics.substrate import Sphere
from tests.physics.test_substrate import CHARTS, central_difference, points


@pytest.mark.parametrize("surface", CHARTS, ids=lambda s: s.name)
def test_the_normal_is_a_unit_vector_normal_to_the_surface_and_oriented_by_the_chart(surface):
    q = points()
    _, J, _ = surface.evaluate(q)
    n, _, _ = surface.normals(q)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, rtol=1e-14)
    np.testing.assert_allclose(np.einsum("ia,iab->ib", n, J), 0.0, atol=1e-14)
    cross = np.cross(J[:, :, 0], J[:, :, 1])
    np.testing.assert_allclose(n, cross / np.linalg.norm(cross, axis=1)[:, None], atol=1e-14)


@pytest.mark.parametrize("surface", CHARTS, ids=lambda s: s.name)
def test_the_normal_has_the_derivatives_it_claims(surface):
    q = points()
    _, dn, ddn = surface.normals(q)
    np.testing.assert_allclose(dn, central_difference(lambda p: surface.normals(p)[0], q),
                               atol=1e-8)  # fmt: skip
    np.testing.assert_allclose(ddn, central_difference(lambda p: surface.normals(p)[1], q),
                               atol=1e-6)  # fmt: skip
    np.testing.assert_allclose(ddn, np.swapaxes(ddn, -1, -2), atol=1e-12)


def test_the_normal_of_a_round_surface_points_away_from_its_centre():
    q = points()
    X, _, _ = Sphere(radius=0.8).evaluate(q)
    n, _, _ = Sphere(radius=0.8).normals(q)
    np.testing.assert_allclose(n, (X - [0.0, 0.0, -0.8]) / 0.8, atol=1e-14)
