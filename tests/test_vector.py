"""Small-vector helpers (oopdrake.vector) return numpy's bits."""

from __future__ import annotations

import numpy as np
import pytest

from oopdrake.vector import cross3


@pytest.mark.parametrize("shape_a, shape_b", [((3,), (3,)), ((7, 3), (7, 3)), ((1, 3), (9, 3)),
                                              ((3,), (5, 3)), ((5, 3), (3,)), ((0, 3), (0, 3)),
                                              ((2, 4, 3), (4, 3))])
def test_cross3_is_np_cross_to_the_bit(shape_a, shape_b):
    """Same products, same order: not merely close, equal (the per-step systems' channels
    must not move when they switch to it)."""
    rng = np.random.default_rng(7)
    a = rng.normal(size=shape_a) * 10.0 ** rng.integers(-6, 6, size=shape_a)
    b = rng.normal(size=shape_b) * 10.0 ** rng.integers(-6, 6, size=shape_b)
    expected = np.cross(a, b)
    got = cross3(a, b)
    assert got.shape == expected.shape
    assert np.array_equal(got, expected)
    assert got.tobytes() == expected.tobytes()


def test_cross3_is_antisymmetric_and_orthogonal():
    """a × b = −(b × a), and it is perpendicular to both (to round-off)."""
    rng = np.random.default_rng(3)
    a, b = rng.normal(size=(20, 3)), rng.normal(size=(20, 3))
    c = cross3(a, b)
    assert np.array_equal(c, -cross3(b, a))
    assert np.abs(np.einsum("ij,ij->i", c, a)).max() < 1e-12
    assert np.abs(np.einsum("ij,ij->i", c, b)).max() < 1e-12
    assert np.array_equal(cross3(np.array([1.0, 0, 0]), np.array([0, 1.0, 0])), [0, 0, 1.0])
