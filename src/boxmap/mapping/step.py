"""One update of Ĝ^topo (paper §IV.E): input -> predict -> refine -> merge. Exploration and the
fine-tuning rollouts both call :func:`graph_step`, so the graph a model is trained on is built as
exploration builds it."""

from __future__ import annotations

import numpy as np

from boxmap.mapping.refine import refine_prediction
from boxmap.mapping.topo import TopoGraph
from boxmap.model.postprocess import CropPrediction
from boxmap.world.grid import crop_centered


def graph_step(topo: TopoGraph, predictor, inputs: np.ndarray, pose_rc, measured: np.ndarray,
               refine: bool = True, refine_kwargs: dict | None = None,
               check_map: np.ndarray | None = None) -> CropPrediction:
    """Predict the rooms and doors of the crop at ``pose_rc`` from ``inputs [2, S, S]``, refine them on the
    crop of ``measured`` (the world map measured so far, this scan included; :func:`refine_prediction`),
    and merge them into ``topo`` with its door check on ``check_map`` (default ``measured``; the paper's
    protocol passes the rendered graph with the scan over it). Returns the merged prediction.

    ``predictor``: anything with ``predict(inputs, pose_rc) -> CropPrediction``
    (:mod:`boxmap.mapping.predictors`)."""
    pred = predictor.predict(inputs, pose_rc)
    if refine:
        crop = crop_centered(measured, pose_rc, topo.crop_size)
        pred = refine_prediction(pred, crop, **(refine_kwargs or {}))
    topo.update(pred, pose_rc, check_map=measured if check_map is None else check_map)
    return pred
