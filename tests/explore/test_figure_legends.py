"""The progression figures say what their marks mean: one legend entry per mark, the shared ones once."""

import pytest

from boxmap.explore.figures import _legend
from boxmap.explore.plots import track_legend


@pytest.mark.parametrize("frontiers", [False, True])
def test_track_legend_pairs_each_mark_with_a_label(frontiers):
    handles, labels = track_legend(frontiers=frontiers)
    assert len(handles) == len(labels) == len(set(labels))
    assert {"A* path", "goal", "robot", "measurement poses so far"} <= set(labels)
    assert ("frontier cell" in labels) is frontiers


@pytest.mark.parametrize(("kind", "final"), [("topo", True), ("topo", False), ("frontier_nn", False)])
def test_progression_legend_names_the_rows_marks(kind, final):
    handles, labels = _legend(kind, final)
    assert len(handles) == len(labels) == len(set(labels))
    assert ("navigation graph edge" in labels) is (kind == "topo")
    assert ("frontier cell" in labels) is (kind != "topo")
    assert ("final room measured whole" in labels) is final
