"""Pixel-box counts (``geometry.pixel_boxes``) against their definitions, cell by cell."""

import numpy as np
import pytest

from boxmap.geometry.pixel_boxes import box_cells, cells_near_points, observed_fraction, ring_fraction


def _per_point(shape, past, radius):
    """The definition, one point at a time over the whole grid."""
    rr, cc = np.mgrid[: shape[0], : shape[1]]
    fresh = np.ones(shape, bool)
    for r, c in np.asarray(past, dtype=np.float64).reshape(-1, 2):
        fresh &= (rr - r) ** 2 + (cc - c) ** 2 > radius**2
    return fresh


@pytest.mark.parametrize("radius", [0.0, 1.0, 2.0, 2.5, 4.0])
def test_cells_near_points_match_the_definition(radius):
    rng = np.random.default_rng(int(radius * 10))
    shape = (23, 31)
    ints = rng.integers(-3, 34, size=(40, 2))  # some past the grid's edges
    fracs = rng.uniform(-2.0, 33.0, size=(40, 2))
    for past in (ints, fracs, np.zeros((0, 2))):
        got = ~cells_near_points(shape, past, radius)
        assert got.shape == shape and got.dtype == bool
        np.testing.assert_array_equal(got, _per_point(shape, past, radius))


def _random_boxes(rng, n):
    """Normalised boxes, some reaching past the mask."""
    a, b = rng.uniform(-0.1, 1.1, size=(n, 2)), rng.uniform(-0.1, 1.1, size=(n, 2))
    return np.concatenate([np.minimum(a, b), np.maximum(a, b)], axis=1)


def test_observed_and_ring_fractions_count_the_cells_whose_centre_lies_in_the_box():
    rng = np.random.default_rng(3)
    s = 40
    known = rng.random((s, s)) < 0.6
    boxes = _random_boxes(rng, 30)
    seen, ring = observed_fraction(boxes, known), ring_fraction(boxes, known)
    padded = np.zeros((s + 2, s + 2), bool)
    padded[1:-1, 1:-1] = known  # ring cells beyond the mask count as not known
    for b, got_seen, got_ring in zip(boxes * s, seen, ring, strict=True):
        own = known[box_cells(b, known.shape)]
        assert got_seen == pytest.approx(own.mean() if own.size else 0.0)
        rs, cs = box_cells(b, known.shape)
        if own.size:
            outer = padded[rs.start: rs.stop + 2, cs.start: cs.stop + 2]
            assert got_ring == pytest.approx((outer.sum() - own.sum()) / (outer.size - own.size))
