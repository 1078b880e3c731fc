"""One segmentation of a whole map by a named method: its settings (``conf/segment.yaml``) and the run.

Methods (:data:`METHODS`): ``network`` (the shipped network tiled over the map, :mod:`.network`, its
graph turned into labels, :mod:`.labels`), ``distance``, ``morphological`` and ``voronoi``
(:mod:`.baselines`). Every method returns labels at the input's size; the doors are the measured
openings of the network's grid, and for ``network`` also the open doors of its graph.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
from omegaconf import OmegaConf

from boxmap.configs import compose
from boxmap.errors import BoxMapError
from boxmap.mapping.openings import door_openings
from boxmap.mapping.topo import TopoGraph
from boxmap.segmentation.baselines import distance_labels, morphological_labels, voronoi_labels
from boxmap.segmentation.labels import graph_labels
from boxmap.segmentation.network import network_graph, network_grid
from boxmap.world.grid import DEFAULT_RESOLUTION, FREE, OCCUPIED

METHODS = ("network", "distance", "morphological", "voronoi")


@dataclass(frozen=True)
class SegmentSettings:
    """The ``segment:`` block of ``conf/segment.yaml`` (its comments say what each does)."""

    resolution: float = DEFAULT_RESOLUTION
    stride_px: int = 32
    threshold: float = 0.5
    complete: bool = True
    wall_ring_m: float = 0.3
    consolidate: bool = True
    shut_door_side: tuple[int, int] | None = (3, 16)
    erode_m: float = 0.6
    merge_ratio: float = 0.8
    network_seeds: bool = True
    topo_kwargs: dict = field(default_factory=dict)
    """``conf/mapping/``: the thresholds of Ĝ^topo's merge, exploration's."""
    refine_kwargs: dict = field(default_factory=dict)
    """``conf/refine/``: the refinement of each crop on the map, exploration's."""


def load_settings(overrides: list[str] | None = None) -> SegmentSettings:
    """:class:`SegmentSettings` of ``conf/segment.yaml`` with Hydra ``overrides`` (``segment.stride_px=16``,
    ``mapping.iou_match=0.4``, ...); an unknown key is a :class:`~boxmap.errors.BoxMapError`."""
    try:
        cfg = compose("segment", overrides)
    except Exception as e:  # noqa: BLE001 - Hydra raises several kinds for a bad override
        raise BoxMapError(f"conf/segment.yaml: {str(e).splitlines()[0]}") from None
    own = OmegaConf.to_container(cfg.segment, resolve=True)
    if isinstance(own.get("shut_door_side"), list):
        own["shut_door_side"] = tuple(own["shut_door_side"])
    known = {f.name for f in dataclasses.fields(SegmentSettings)}
    bad = sorted(set(own) - known)
    if bad:
        raise BoxMapError(f"conf/segment.yaml: unknown setting {', '.join(bad)}")
    refine = OmegaConf.to_container(cfg.refine, resolve=True)
    refine = {k: tuple(v) if isinstance(v, list) else v for k, v in refine.items()}
    return SegmentSettings(**own, topo_kwargs=OmegaConf.to_container(cfg.mapping, resolve=True),
                           refine_kwargs=refine)


@dataclass
class Segmentation:
    """A segmentation: ``labels int32 [H, W]`` at the input's size (0 = no room), ``doors`` pixel boxes
    ``[D, 4]`` of the input image, the network's ``grid`` and, for ``network``, its ``graph``."""

    labels: np.ndarray
    doors: np.ndarray
    grid: np.ndarray
    graph: TopoGraph | None = None


def segment(grid: np.ndarray, resolution: float, method: str = "network",
            settings: SegmentSettings | None = None, predictor=None, progress: bool = True) -> Segmentation:
    """Segment an occupancy map ``grid`` (``uint8`` codes) at ``resolution`` m/px with ``method``.
    ``predictor`` (``predict(inputs, pose_rc)``, :mod:`boxmap.mapping.predictors`) is needed for
    ``network``."""
    if method not in METHODS:
        raise BoxMapError(f"unknown segmentation method {method!r} (known: {', '.join(METHODS)})")
    s = settings or SegmentSettings()
    grid = np.asarray(grid)
    free = grid == FREE
    if not free.any():
        raise BoxMapError("the map has no free space to segment")
    net = network_grid(free, resolution, s.resolution, s.complete, s.wall_ring_m, grid == OCCUPIED)
    scale = s.resolution / resolution
    doors = [door_openings(net)[0] * scale]
    topo = None
    if method == "network":
        if predictor is None:
            raise BoxMapError("the network method needs a predictor")
        topo = network_graph(net, predictor, s.stride_px, s.topo_kwargs, s.refine_kwargs, s.consolidate,
                             progress)
        labels = graph_labels(topo, free, net, scale, resolution, s.shut_door_side, s.erode_m, s.merge_ratio,
                              s.network_seeds)
        doors.append(np.array([d.box for d in topo.doors.values() if d.open]).reshape(-1, 4) * scale)
    elif method == "distance":
        labels = distance_labels(free, resolution, s.erode_m)
    elif method == "morphological":
        labels = morphological_labels(free, resolution)
    else:
        labels = voronoi_labels(free, resolution)
    return Segmentation(labels, _unique_doors(np.concatenate(doors)), net, topo)


def _unique_doors(boxes: np.ndarray) -> np.ndarray:
    """``boxes`` without those whose centre lies within half a side of one kept before."""
    kept: list[np.ndarray] = []
    for b in boxes:
        c, half = (b[:2] + b[2:]) / 2, max(b[2] - b[0], b[3] - b[1]) / 2
        if all(np.abs(c - (k[:2] + k[2:]) / 2).max() > half for k in kept):
            kept.append(b)
    return np.array(kept, dtype=np.float64).reshape(-1, 4)
