"""Goal cells of the graph strategies (``room_goals.CellSearch``): none near a past measurement."""

import numpy as np

from boxmap.explore.strategies.room_goals import CellSearch


def test_a_cell_next_to_a_past_measurement_is_no_goal():
    costs = np.zeros((10, 10))
    search = CellSearch(costs, np.array([[5.0, 5.0]]), revisit_px=2.0, target_uv=(5.5, 5.5))
    mask = np.zeros((10, 10), bool)
    mask[4:7, 4:7] = True  # every cell within 2 px of the measurement
    assert search.nearest(mask) is None and search.spent
    mask[5, 8] = True  # 3 px away
    assert search.nearest(mask) == (5, 8)
