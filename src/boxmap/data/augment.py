"""Dihedral augmentation of crops (90-degree rotations and flips) that moves the boxes with the pixels."""

from __future__ import annotations

import numpy as np

IMAGE_KEYS = ("input", "tsdf", "sdf")
BOX_KEYS = ("room_boxes", "door_boxes")


def transform_boxes(boxes: np.ndarray, transpose: bool, flip_x: bool, flip_y: bool) -> np.ndarray:
    """Normalised boxes ``[N, 4]`` under: transpose (swap x and y), then mirror x, then mirror y."""
    b = np.asarray(boxes, dtype=np.float32).reshape(-1, 4).copy()
    if transpose:
        b = b[:, [1, 0, 3, 2]]
    if flip_x:
        b[:, [0, 2]] = 1.0 - b[:, [2, 0]]
    if flip_y:
        b[:, [1, 3]] = 1.0 - b[:, [3, 1]]
    return b


def transform_image(img: np.ndarray, transpose: bool, flip_x: bool, flip_y: bool) -> np.ndarray:
    """The same transform on ``[..., H, W]`` (rows are y, columns are x)."""
    out = np.swapaxes(img, -1, -2) if transpose else img
    if flip_x:
        out = out[..., :, ::-1]
    if flip_y:
        out = out[..., ::-1, :]
    return np.ascontiguousarray(out)


def random_dihedral(sample: dict, rng: np.random.Generator) -> dict:
    """One of the 8 symmetries of the square, uniformly, applied to images and boxes alike.

    The pose and the ids are untouched (they are in the plan's frame / not geometric).
    """
    t, fx, fy = (bool(v) for v in rng.integers(0, 2, size=3))
    out = dict(sample)
    for k in IMAGE_KEYS:
        if k in out:
            out[k] = transform_image(out[k], t, fx, fy)
    for k in BOX_KEYS:
        if k in out:
            out[k] = transform_boxes(out[k], t, fx, fy)
    return out
