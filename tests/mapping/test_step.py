"""graph_step: a room is exact only where the evidence map shows it, not where the measured map draws it."""

import numpy as np

from boxmap.mapping.step import graph_step
from boxmap.mapping.topo import TopoGraph
from boxmap.model.postprocess import CropPrediction
from boxmap.world.grid import FREE, OCCUPIED, UNKNOWN


class OneRoom:
    """A predictor that always sees one room: crop pixels 40..80 in both axes."""

    def predict(self, inputs, pose_rc):
        box = np.array([[40, 40, 80, 80]], np.float32) / 128
        return CropPrediction(box, np.ones(1, np.float32), np.zeros((0, 4), np.float32),
                              np.zeros((0, 2), np.int64), np.zeros(0, np.float32))


def closed_room_map(shape=(200, 200), pose=(100, 100)):
    """A measured map showing the predicted room whole: free inside, a wall ring around it."""
    m = np.full(shape, UNKNOWN, np.uint8)
    r0, c0 = pose[0] - 64, pose[1] - 64
    m[r0 + 39:r0 + 81, c0 + 39:c0 + 81] = OCCUPIED
    m[r0 + 40:r0 + 80, c0 + 40:c0 + 80] = FREE
    return m


def test_a_room_the_map_shows_whole_is_exact_only_where_the_evidence_shows_it():
    pose, measured = (100, 100), closed_room_map()
    inputs = np.zeros((2, 128, 128), np.float32)
    plain = graph_step(TopoGraph(measured.shape), OneRoom(), inputs, pose, measured)
    assert plain.room_exact is not None and plain.room_exact.all()
    seen = graph_step(TopoGraph(measured.shape), OneRoom(), inputs, pose, measured, exact_evidence=measured)
    assert seen.room_exact.all()
    blind = graph_step(TopoGraph(measured.shape), OneRoom(), inputs, pose, measured,
                       exact_evidence=np.full(measured.shape, UNKNOWN, np.uint8))
    assert not blind.room_exact.any()
    topo = TopoGraph(measured.shape)
    graph_step(topo, OneRoom(), inputs, pose, measured, exact_evidence=np.zeros_like(measured))
    assert topo.rooms and not any(r.exact for r in topo.rooms.values())


def test_a_room_not_entered_whose_walls_the_scan_did_not_show_is_not_exact():
    """The scan shows most of the room free but not its far strip and wall (the rendered graph draws a wall
    there): with ``exact_ring`` the room stays a hypothesis unless a measurement was taken inside it."""
    pose, measured = (100, 100), closed_room_map()
    inputs = np.zeros((2, 128, 128), np.float32)
    scan = measured.copy()
    r0, c0 = pose[0] - 64, pose[1] - 64
    scan[r0 + 39:r0 + 81, c0 + 72:c0 + 81] = UNKNOWN  # the far strip and its wall in shadow
    assert (scan[r0 + 40:r0 + 80, c0 + 40:c0 + 80] == FREE).mean() > 0.5

    def exact(evidence, poses=()):
        pred = graph_step(TopoGraph(measured.shape), OneRoom(), inputs, pose, measured,
                          exact_evidence=evidence, exact_ring=0.7, poses=poses)
        return bool(pred.room_exact.all())

    assert not exact(scan)  # seen from outside, a wall missing: a hypothesis
    assert not exact(scan, poses=[(10, 10)])  # a measurement elsewhere changes nothing
    assert exact(scan, poses=[(r0 + 60, c0 + 60)])  # measured from inside it: exact as before
    assert exact(measured)  # its ring seen whole
