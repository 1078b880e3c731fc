"""Pictures of predictions for TensorBoard: input channels, TSDFs, boxes over the input."""

from __future__ import annotations

import cv2
import numpy as np

ROOM_BGR = [
    (230, 120, 40),
    (60, 180, 60),
    (40, 40, 220),
    (200, 80, 200),
    (40, 190, 220),
    (160, 160, 40),
    (120, 60, 20),
    (20, 120, 240),
    (140, 140, 140),
    (90, 30, 160),
]


def signed_to_rgb(x: np.ndarray) -> np.ndarray:
    """``[-1, 1]`` map -> RGB uint8: negative red, zero white, positive blue."""
    x = np.clip(np.asarray(x, dtype=np.float32), -1, 1)
    pos, neg = np.clip(x, 0, 1), np.clip(-x, 0, 1)
    rgb = np.stack([1 - pos, 1 - 0.85 * np.maximum(pos, neg), 1 - neg], axis=-1)
    return (rgb * 255).astype(np.uint8)


def draw_boxes(rgb: np.ndarray, boxes: np.ndarray, color=(255, 0, 0), thickness: int = 1) -> np.ndarray:
    """Normalised boxes ``[N, 4]`` drawn on an RGB uint8 image (a copy)."""
    out = np.ascontiguousarray(rgb.copy())
    h, w = out.shape[:2]
    for k, (x0, y0, x1, y1) in enumerate(np.asarray(boxes).reshape(-1, 4)):
        c = color if color is not None else ROOM_BGR[k % len(ROOM_BGR)][::-1]
        cv2.rectangle(out, (int(x0 * w), int(y0 * h)), (int(x1 * w) - 1, int(y1 * h) - 1), c, thickness)
    return out


def prediction_panel(
    inputs: np.ndarray,
    gt_tsdf: np.ndarray,
    pred_tsdf: np.ndarray,
    room_boxes: np.ndarray,
    door_boxes: np.ndarray,
    gt_room_boxes: np.ndarray | None = None,
    scale: int = 2,
) -> np.ndarray:
    """One row ``uint8 [H*scale, 5*W*scale, 3]``: input ch0 | ch1 | GT TSDF | predicted TSDF | boxes.

    The last panel draws the predicted room boxes (one colour each) and doors (black) over channel 1 (the
    scan) with channel 0 greyed beneath, and the ground-truth room boxes dashed in grey when given.
    """
    big = lambda a: cv2.resize(a, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)  # noqa: E731
    ch = [signed_to_rgb(inputs[0]), signed_to_rgb(inputs[1])]
    base = np.clip(0.5 * inputs[0] + inputs[1], -1, 1)
    over = big(signed_to_rgb(base * 0.6))
    if gt_room_boxes is not None:
        over = draw_boxes(over, gt_room_boxes, (150, 150, 150), 1)
    over = draw_boxes(over, room_boxes, None, 2)
    over = draw_boxes(over, door_boxes, (0, 0, 0), 2)
    panels = [big(c) for c in ch] + [big(signed_to_rgb(gt_tsdf)), big(signed_to_rgb(pred_tsdf)), over]
    sep = np.full((panels[0].shape[0], 2, 3), 255, np.uint8)
    row = []
    for p in panels:
        row += [p, sep]
    return np.concatenate(row[:-1], axis=1)
