"""Which map each step of a graph strategy reads: the one place its ``mode`` decides it.

``mode="grid"``: every step reads the accumulated occupancy map (refinement, the door check, the visited
shares, the open frontiers, planning, the final consolidation).

``mode="paper"`` (paper §IV.E, §V): decisions and graph updates see only M̂_topo ⊕ M_laser, the rendering of
the graph with the scan's known cells written over it (:func:`merged`). The prediction is refined on the
crop of this scan's local map (``refine_view="scan"``) or of the rendering of Ĝ_{t-1} with the scan over it
(``"merged"``); the door check of :meth:`boxmap.mapping.topo.TopoGraph.update` reads the
rendering of Ĝ_{t-1} with the scan over it (``check_view="merged"``) or the scan alone (``"scan"``); a room
is visited by a measurement inside it (no seen share); no open frontiers; the frontier fallback goal of a
room reads the frontier cells of the rendering of Ĝ_t with the scan over it (``local_frontiers``). A* plans
on the accumulated map, as in the paper.

``mode="compact"``: as ``paper``, and planning too reads the rendering of Ĝ_t with the scan over it, so
nothing of the map's size is kept from one step to the next.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from boxmap.pathing import find_frontiers
from boxmap.world.grid import FREE, OCCUPIED, UNKNOWN

MODES = ("grid", "paper", "compact")
CHECK_VIEWS = ("merged", "scan")


def merged(base: np.ndarray, local: np.ndarray) -> np.ndarray:
    """M̂_topo ⊕ M_laser: ``base`` (a rendered graph) with the known cells of the scan ``local`` over it."""
    out = np.array(base, dtype=np.uint8, copy=True)
    np.copyto(out, local, where=local != UNKNOWN, casting="unsafe")
    return out


_CROSS = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], dtype=np.uint8)


def drawn_walls_at_scan(render: np.ndarray, local: np.ndarray) -> np.ndarray:
    """The walls the rendered graph ``render`` draws on cells the scan ``local`` left unknown, beside (4
    neighbours) a cell the scan measured free, in the stretches of such walls (8-connected) that touch a
    drawn wall the scan measured free: the scan saw free space reach the box's edge and through the wall
    the graph draws there, so that wall is only the graph's hypothesis. A doorway seen at a grazing angle,
    inside a box the network drew over it, shows this way; a wall the scan grazed along without marking it
    (no free cell beyond it) does not."""
    near = cv2.dilate((local == FREE).astype(np.uint8), _CROSS).astype(bool)
    drawn = render == OCCUPIED
    cand = drawn & (local == UNKNOWN) & near
    if not cand.any():
        return cand
    through = cv2.dilate((drawn & (local == FREE)).astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    n, labels = cv2.connectedComponents(cand.astype(np.uint8), connectivity=8)
    keep = np.zeros(n, dtype=bool)
    keep[np.unique(labels[cand & through])] = True
    keep[0] = False
    return keep[labels]


@dataclass
class UpdateViews:
    """The maps of the graph update: ``refine`` (its crop refines the prediction) and ``check`` (the door
    check and snapping of :meth:`~boxmap.mapping.topo.TopoGraph.update`)."""

    refine: np.ndarray
    check: np.ndarray


@dataclass
class DecisionViews:
    """The maps of the decision, after the update: ``visit`` (visited shares; None: measurements only),
    ``frontiers`` (open, tour and finishing frontiers; None: none), ``fallback`` (whose frontier cells a
    room's frontier fallback takes; None: no such fallback), ``plan`` (path lengths and paths; None: the
    accumulated map, which the strategy reads there only)."""

    visit: np.ndarray | None
    frontiers: np.ndarray | None
    fallback: np.ndarray | None
    plan: np.ndarray | None
    opened: np.ndarray | None = None
    """Where the rendered graph draws a wall the scan did not see and looked through
    (:func:`drawn_walls_at_scan`; None: not asked for): :meth:`facing_frontiers` are the frontiers with
    these cells unknown."""
    _found: dict = field(default_factory=dict, repr=False, compare=False)

    def found_frontiers(self, min_size: int) -> list:
        """``find_frontiers(frontiers, min_size=min_size)``, searched once: the open, tour and finishing
        frontiers of a decision all start from it (the views live for one decision only)."""
        if min_size not in self._found:
            self._found[min_size] = find_frontiers(self.frontiers, min_size=min_size)
        return self._found[min_size]

    def facing_frontiers(self, min_size: int) -> list:
        """The frontiers of ``frontiers`` with the cells of :attr:`opened` unknown that touch one of them
        (4 neighbours), searched once: the scan's frontiers a drawn wall closed. Empty without ``opened``."""
        if self.opened is None or self.frontiers is None:
            return []
        key = ("facing", min_size)
        if key not in self._found:
            view = self.frontiers.copy()
            view[self.opened] = UNKNOWN
            touch = cv2.dilate(self.opened.astype(np.uint8), _CROSS) > 0
            self._found[key] = [f for f in find_frontiers(view, min_size=min_size)
                                if touch[f.cells[:, 0], f.cells[:, 1]].any()]
        return self._found[key]


def update_views(mode: str, grid: np.ndarray | None, local: np.ndarray, prev_render: np.ndarray | None,
                 check_view: str, refine_view: str) -> UpdateViews:
    """The maps of the update in ``mode`` from the accumulated ``grid`` (this scan included), the scan's
    world-frame ``local`` map and ``prev_render`` (the rendering of Ĝ_{t-1}; needed unless ``grid``);
    ``check_view`` and ``refine_view`` are the strategy's settings (no defaults here: one place owns them)."""
    if mode == "grid":
        return UpdateViews(grid, grid)
    both = merged(prev_render, local) if "merged" in (check_view, refine_view) else None
    return UpdateViews(both if refine_view == "merged" else local, both if check_view == "merged" else local)


def decision_views(mode: str, grid: np.ndarray | None, local: np.ndarray, render: np.ndarray,
                   local_frontiers: bool, graph_frontiers: bool,
                   open_drawn_walls: bool = False) -> DecisionViews:
    """The maps of the decision in ``mode`` (``render``: Ĝ_t rendered, after the update, not written to;
    ``grid``: the accumulated map, read in ``grid`` mode only). ``graph_frontiers``: in ``paper``/``compact``
    the open, tour and finishing frontiers are those of M̂_topo ⊕ M_laser (the scan's free space the graph
    does not explain); ``open_drawn_walls``: also mark the walls of :func:`drawn_walls_at_scan`
    (:attr:`DecisionViews.opened`)."""
    if mode == "grid":
        return DecisionViews(grid, grid, grid, grid)
    now = merged(render, local)
    opened = drawn_walls_at_scan(render, local) if graph_frontiers and open_drawn_walls else None
    return DecisionViews(None, now if graph_frontiers else None, now if local_frontiers else None,
                         now if mode == "compact" else None, opened)
