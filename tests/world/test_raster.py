import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from boxmap.world.floorplan import Box, Floorplan, Room
from boxmap.world.grid import FREE, OCCUPIED, GridSpec, crop_centered
from boxmap.world.raster import grid_for, rasterize, tsdf_from_occupancy


def analytic_box_tsdf(box_px, shape, gamma):
    """Paper eq. (2)-(3), written independently of boxmap.geometry, at pixel centres."""
    u0, v0, u1, v1 = box_px
    h, w = shape
    uu, vv = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
    relu = lambda z: np.maximum(z, 0.0)  # noqa: E731

    def f1(x, a, b):
        return np.minimum(
            relu(x - a + gamma) - relu(x - a - gamma) - gamma,
            -relu(x - b + gamma) + relu(x - b - gamma) + gamma,
        )

    return np.minimum(f1(uu, u0, u1), f1(vv, v0, v1)) / gamma


@settings(max_examples=60, deadline=None)
@given(
    x0=st.integers(0, 30),
    y0=st.integers(0, 30),
    w=st.integers(1, 40),
    h=st.integers(1, 40),
    gamma=st.sampled_from([1.0, 2.5, 4.0, 8.0, 16.0]),
    res=st.sampled_from([0.05, 0.14, 0.2]),
)
def test_lone_rectangle_tsdf_equals_analytic(x0, y0, w, h, gamma, res):
    plan = Floorplan((Room((Box(x0 * res, y0 * res, (x0 + w) * res, (y0 + h) * res),)),))
    ras = rasterize(plan, resolution=res)
    gt = ras.tsdf(gamma)
    an = analytic_box_tsdf(ras.room_boxes[0], gt.shape, gamma)
    np.testing.assert_allclose(gt, an, atol=1e-5)
    assert gt.max() <= 1 and gt.min() >= -1


def test_tsdf_sign_and_truncation():
    occ = np.full((20, 20), OCCUPIED, np.uint8)
    occ[5:15, 5:15] = FREE
    t = tsdf_from_occupancy(occ, 2.0)
    assert (t[occ == FREE] > 0).all() and (t[occ == OCCUPIED] < 0).all()
    assert t[10, 10] == 1.0 and t[0, 0] == -1.0
    assert t[5, 10] == 0.25  # half a pixel from the wall, / gamma


def test_raster_free_cells_and_boxes():
    res = 0.14
    a = Box(0, 0, 20 * res, 20 * res)
    plan = Floorplan((Room((a,), "living"),))
    spec = grid_for(plan)
    ras = rasterize(plan, spec)
    assert (ras.occupancy == FREE).sum() == 400
    assert ras.room_boxes.shape == (1, 4)
    assert spec.origin == (-4 * res, -4 * res) or np.allclose(spec.origin, (-4 * res, -4 * res))


def test_grid_frame_round_trip():
    spec = GridSpec((50, 60), 0.14, (1.0, -2.0))
    rc = np.array([[3, 7], [49, 59]])
    np.testing.assert_array_equal(spec.world_to_cell(spec.cell_to_world(rc)), rc)
    assert tuple(spec.world_to_cell((1.0 + 0.15, -2.0))) == (0, 1)


def test_crop_centered_pads_with_fill():
    g = np.arange(100, dtype=np.int32).reshape(10, 10)
    c = crop_centered(g, (0, 0), size=4, fill=-1)
    assert c.shape == (4, 4)
    assert c[2, 2] == g[0, 0] and c[0, 0] == -1
