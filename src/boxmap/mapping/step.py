"""One update of Ĝ^topo (paper §IV.E): input -> predict -> refine -> merge. Exploration and the
fine-tuning rollouts both call :func:`graph_step`, so the graph a model is trained on is built as
exploration builds it."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from boxmap.geometry.pixel_boxes import cells_in_boxes, observed_fraction, ring_fraction
from boxmap.mapping.refine import refine_prediction
from boxmap.mapping.topo import TopoGraph
from boxmap.mapping.whole_rooms import mend_walls
from boxmap.model.postprocess import CropPrediction
from boxmap.world.grid import FREE, UNKNOWN, crop_centered


def graph_step(topo: TopoGraph, predictor, inputs: np.ndarray, pose_rc, measured: np.ndarray,
               refine: bool = True, refine_kwargs: dict | None = None,
               check_map: np.ndarray | None = None, exact_evidence: np.ndarray | None = None,
               exact_share: float = 0.5, exact_ring: float = 0.0, poses=()) -> CropPrediction:
    """Predict the rooms and doors of the crop at ``pose_rc`` from ``inputs [2, S, S]``, refine them on the
    crop of ``measured`` (the world map measured so far, this scan included; :func:`refine_prediction`),
    and merge them into ``topo`` with its door check on ``check_map`` (default ``measured``; the paper's
    protocol passes the rendered graph with the scan over it). Returns the merged prediction.

    ``exact_evidence``: where ``measured`` holds more than measurements (the paper's protocol refines on the
    rendered graph with the scan over it, where every room of the graph looks closed), a room is measured
    whole (exact) only when ``exact_share`` of its box is free on this map (the scan): the graph cannot
    confirm its own hypotheses. A room no measurement of ``poses`` (world cells) was taken in must also show
    ``exact_ring`` of the one-pixel ring around its box measured there (wall, a grazed wall's dots
    mended, or free space through a doorway): the rendering draws a wall around every box, and a room
    counted exact from a doorway counts as visited. The graph also records from it how much of each room box
    was measured (:attr:`boxmap.mapping.topo.TopoGraph.keep_measured`).

    ``predictor``: anything with ``predict(inputs, pose_rc) -> CropPrediction``
    (:mod:`boxmap.mapping.predictors`)."""
    pred = predictor.predict(inputs, pose_rc)
    if refine:
        crop = crop_centered(measured, pose_rc, topo.crop_size)
        pred = refine_prediction(pred, crop, **(refine_kwargs or {}))
        if exact_evidence is not None and pred.room_exact is not None and len(pred.room_boxes):
            scan = crop_centered(exact_evidence, pose_rc, topo.crop_size)
            boxes = np.asarray(pred.room_boxes, dtype=np.float64)
            whole = observed_fraction(boxes, scan == FREE) >= exact_share
            if exact_ring > 0:
                whole &= _entered(boxes, poses, pose_rc, scan.shape[0]) | (
                    ring_fraction(boxes, mend_walls(scan) != UNKNOWN) >= exact_ring)
            pred = replace(pred, room_exact=np.asarray(pred.room_exact, bool) & whole)
    topo.update(pred, pose_rc, check_map=measured if check_map is None else check_map, scan=exact_evidence)
    return pred


def _entered(boxes: np.ndarray, poses, pose_rc, size: int) -> np.ndarray:
    """Per normalised crop box ``[N, 4]`` of the crop of ``size`` centred at ``pose_rc``: whether one of
    the world cells ``poses`` lies in it."""
    r0, c0 = pose_rc[0] - size // 2, pose_rc[1] - size // 2  # crop_centered's corner
    world = np.asarray(boxes, dtype=np.float64) * size + np.array([c0, r0, c0, r0], dtype=np.float64)
    return cells_in_boxes(poses, world).any(axis=1)
