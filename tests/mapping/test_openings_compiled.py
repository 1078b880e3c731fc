"""The compiled opening search (``openings._wall_runs``) finds what the numpy formulation of the same rules
finds, on random maps and on walls with gaps."""

import numpy as np

from boxmap.mapping import openings
from boxmap.world.grid import FREE, OCCUPIED, UNKNOWN


def _reference_runs(o: np.ndarray, f: np.ndarray, t: int, side) -> list[tuple[int, int, int]]:
    """The rules of :func:`boxmap.mapping.openings.door_openings` as numpy masks and a loop over runs."""
    s, w = o.shape
    n = w - t - 1
    if n <= 0:
        return []
    wf, wo = np.ones((s, n), bool), np.ones((s, n), bool)
    for k in range(t):
        wf &= f[:, 1 + k:1 + k + n]
        wo &= o[:, 1 + k:1 + k + n]
    clear = ~o[:, :n] & ~o[:, 1 + t:1 + t + n]
    seen = f[:, :n] & f[:, 1 + t:1 + t + n]
    wf &= clear
    pad = np.zeros((s + 2, n), np.int8)
    pad[1:-1] = wf
    d = np.diff(pad, axis=0).T
    js, starts = np.nonzero(d == 1)
    _, ends = np.nonzero(d == -1)
    out = []
    for j, a, b in zip(js.tolist(), starts.tolist(), ends.tolist(), strict=True):
        c = j + 1
        if not (side[0] <= b - a <= side[1]) or a == 0 or b >= s:
            continue
        if not (wo[a - 1, j] and wo[b, j]) or not (_jamb(o, f, a - 1, j, t) or _jamb(o, f, b, j, t)):
            continue
        through = seen[a - 1, j] or seen[b, j] or seen[a:b, j].any()
        if not (f[a:b, j].any() and f[a:b, c + t].any()) or not through:
            continue
        out.append((j, a, b))
    return out


def _jamb(o, f, e: int, j: int, t: int) -> bool:
    """No wall right beside the end row ``e`` of the wall, free for ``JAMB_REACH_PX`` from it on a side."""
    n, r = openings.JAMB_REACH_PX, j + 1 + t
    if o[e, j] or o[e, r]:
        return False
    left = j - n + 1 >= 0 and f[e, j - n + 1:j + 1].all()
    return bool(left or (r + n <= o.shape[1] and f[e, r:r + n].all()))


def _maps(rng, n: int):
    for _ in range(n):  # random cells
        h, w = rng.integers(5, 50, size=2)
        yield rng.choice([FREE, OCCUPIED, UNKNOWN], size=(h, w), p=rng.dirichlet([1, 1, 1])).astype(np.uint8)
    for _ in range(n):  # free space crossed by walls 1-3 px thick with gaps, some cells unseen
        m = np.full((64, 64), FREE, np.uint8)
        for _ in range(rng.integers(1, 6)):
            t, c = rng.integers(1, 4), rng.integers(1, 60)
            r0, r1 = sorted(rng.integers(0, 64, 2))
            g, length = rng.integers(0, 64), rng.integers(2, 14)
            if rng.random() < 0.5:
                m[r0:r1, c:c + t] = OCCUPIED
                m[g:g + length, c:c + t] = FREE
            else:
                m[c:c + t, r0:r1] = OCCUPIED
                m[c:c + t, g:g + length] = FREE
        m[rng.random((64, 64)) < rng.random() * 0.3] = UNKNOWN
        yield m


def test_compiled_runs_match_the_numpy_rules():
    rng = np.random.default_rng(0)
    found = 0
    for m in _maps(rng, 400):
        for o, f in ((m == OCCUPIED, m == FREE), ((m == OCCUPIED).T, (m == FREE).T)):
            for t in (3, 2, 1):
                want = _reference_runs(o, f, t, (3, 12))
                got = openings._wall_runs(np.ascontiguousarray(o), np.ascontiguousarray(f), t, 3, 12).tolist()
                assert [tuple(r) for r in got] == want
                found += len(want)
    assert found > 100  # the maps hold openings, so equality says something
