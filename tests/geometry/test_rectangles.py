"""The compiled largest rectangle (:func:`boxmap.geometry.rectangles._largest_rectangle`) picks the rectangle
the plain maximal-rectangle enumeration picks."""

import numpy as np

from boxmap.geometry.rectangles import _best_rectangle_nb, _largest_rectangle, _maximal_rectangles, _summed


def _first_largest(mask, min_h, min_w):
    best_area, best = 0, None
    for area, rect in _maximal_rectangles(mask, min_h, min_w):
        if area > best_area:
            best_area, best = area, rect
    return best


def test_the_compiled_largest_rectangle_is_the_enumerations_first_largest():
    rng = np.random.default_rng(7)
    for t in range(600):
        h, w = (int(x) for x in rng.integers(1, 30, 2))
        if t % 2:
            mask = rng.random((h, w)) < rng.uniform(0.3, 1.0)
        else:  # overlapping blocks: ties between rectangles of one area
            mask = np.zeros((h, w), bool)
            for _ in range(int(rng.integers(1, 5))):
                r0, c0 = int(rng.integers(0, h)), int(rng.integers(0, w))
                mask[r0:r0 + int(rng.integers(1, 12)), c0:c0 + int(rng.integers(1, 12))] = True
        min_h, min_w = (int(x) for x in rng.integers(1, 5, 2))
        got = _largest_rectangle(mask, min_h, min_w)
        assert got == _first_largest(mask, min_h, min_w)
        if got is not None:
            r0, c0, r1, c1 = got
            assert mask[r0:r1, c0:c1].all() and r1 - r0 >= min_h and c1 - c0 >= min_w


def test_no_rectangle_of_the_minimum_size_is_none():
    assert _largest_rectangle(np.zeros((5, 5), bool), 1, 1) is None
    assert _largest_rectangle(np.eye(6, dtype=bool), 2, 2) is None
    assert _largest_rectangle(np.ones((2, 9), bool), 3, 1) is None
    assert _largest_rectangle(np.ones((4, 9), bool), 3, 2) == (0, 0, 4, 9)


def _first_bridge(mask, min_side, groups):
    """The enumeration's first largest rectangle overlapping group 0 and another group (boolean masks)."""
    best_area, best = 0, None
    for area, (r0, c0, r1, c1) in _maximal_rectangles(mask, min_side, min_side):
        others = any(g[r0:r1, c0:c1].any() for g in groups[1:])
        if area > best_area and groups[0][r0:r1, c0:c1].any() and others:
            best_area, best = area, (r0, c0, r1, c1)
    return best


def test_the_compiled_bridge_is_the_enumerations_first_largest_bridge():
    rng = np.random.default_rng(11)
    n_found = 0
    for _ in range(400):
        h, w = (int(x) for x in rng.integers(4, 30, 2))
        mask = rng.random((h, w)) < rng.uniform(0.4, 1.0)
        groups = [rng.random((h, w)) < rng.uniform(0.02, 0.3) for _ in range(int(rng.integers(2, 4)))]
        sums = np.stack([_summed(g) for g in groups])
        m = int(rng.integers(1, 4))
        area, r0, c0, r1, c1 = _best_rectangle_nb(mask, m, m, sums)
        want = _first_bridge(mask, m, groups)
        assert (None if area <= 0 else (int(r0), int(c0), int(r1), int(c1))) == want
        n_found += want is not None
    assert n_found > 50
