"""One update of Ĝ^topo (paper §IV.E): input -> predict -> refine -> merge. Exploration and the
fine-tuning rollouts both call :func:`graph_step`, so the graph a model is trained on is built as
exploration builds it."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from boxmap.geometry.pixel_boxes import observed_fraction
from boxmap.mapping.refine import refine_prediction
from boxmap.mapping.topo import TopoGraph
from boxmap.model.postprocess import CropPrediction
from boxmap.world.grid import FREE, crop_centered


def graph_step(topo: TopoGraph, predictor, inputs: np.ndarray, pose_rc, measured: np.ndarray,
               refine: bool = True, refine_kwargs: dict | None = None,
               check_map: np.ndarray | None = None, exact_evidence: np.ndarray | None = None,
               exact_share: float = 0.5) -> CropPrediction:
    """Predict the rooms and doors of the crop at ``pose_rc`` from ``inputs [2, S, S]``, refine them on the
    crop of ``measured`` (the world map measured so far, this scan included; :func:`refine_prediction`),
    and merge them into ``topo`` with its door check on ``check_map`` (default ``measured``; the paper's
    protocol passes the rendered graph with the scan over it). Returns the merged prediction.

    ``exact_evidence``: where ``measured`` holds more than measurements (the paper's protocol refines on the
    rendered graph with the scan over it, where every room of the graph looks closed), a room is measured
    whole (exact) only when ``exact_share`` of its box is free on this map (the scan): the graph cannot
    confirm its own hypotheses.

    ``predictor``: anything with ``predict(inputs, pose_rc) -> CropPrediction``
    (:mod:`boxmap.mapping.predictors`)."""
    pred = predictor.predict(inputs, pose_rc)
    if refine:
        crop = crop_centered(measured, pose_rc, topo.crop_size)
        pred = refine_prediction(pred, crop, **(refine_kwargs or {}))
        if exact_evidence is not None and pred.room_exact is not None and len(pred.room_boxes):
            seen = crop_centered(exact_evidence, pose_rc, topo.crop_size) == FREE
            whole = observed_fraction(np.asarray(pred.room_boxes), seen) >= exact_share
            pred = replace(pred, room_exact=np.asarray(pred.room_exact, bool) & whole)
    topo.update(pred, pose_rc, check_map=measured if check_map is None else check_map)
    return pred
