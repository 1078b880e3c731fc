"""Valid inputs of every reader and the Hypothesis strategies that damage them.

Each reader gets (:func:`corrupted`): random bytes, truncations of a valid file, byte flips, spliced
chunks, and, by the reader's own structure, value mutations of a valid file (JSON values replaced by NaN,
infinities, huge or negative numbers, numbers of 5000 digits, values of the wrong type, keys deleted,
values moved between keys; R2V tokens replaced; RPLAN pixels painted; shard arrays of the wrong shape, type
or values; weights blobs with changed configs and tensors).
"""

from __future__ import annotations

import copy
import io
import json
import math
from pathlib import Path

import cv2
import numpy as np
import torch
from hypothesis import strategies as st

from boxmap.data.shards import encode_shard
from boxmap.model.boxmap import BoxMapNet
from boxmap.world.floorplan import Box, Door, Floorplan, Room
from boxmap.world.formats import houseexpo, native
from boxmap.world.generate import generate

HUGE = "__huge__"
"""A JSON value replaced, after dumping, by a number of 5000 digits (Python's ``int`` refuses them)."""
WEIRD = [
    math.nan, math.inf, -math.inf, 1e308, -1e308, 1e-308, 10**30, -(2**63), 2**64, -1, 0, 0.5, True, False,
    None, "", "x" * 300, "wall", [], {}, [[]], [1, 2, 3], [0, 0, 0, 0], {"a": 1}, HUGE,
]
"""Replacement values: NaN/inf, huge numbers, wrong types."""

# ------------------------------------------------------------------------------------------------------
# valid inputs
# ------------------------------------------------------------------------------------------------------
R2V_TEXT = (Path(__file__).parents[1] / "samples" / "r2v_two_rooms.txt").read_text()
"""Two rooms, a door between them and one to the outside."""


def native_dict() -> dict:
    return native.to_dict(generate(3, 3))


def two_rooms() -> Floorplan:
    """Two 2 m rooms and a door: a plan small enough to rasterise in a millisecond."""
    rooms = (Room((Box(0.0, 0.0, 2.0, 2.0),), "bedroom"), Room((Box(2.2, 0.0, 4.0, 2.0),), "kitchen"))
    return Floorplan(rooms, (Door(Box(1.8, 0.6, 2.4, 1.2), (0, 1)),), "two")


def houseexpo_dict() -> dict:
    return houseexpo.to_dict(two_rooms())


def houseganpp_dict() -> dict:
    """Two rooms side by side (the second with an outline of edges), an interior and a front door."""
    return {
        "room_type": [1, 3, 17, 15],
        "boxes": [[10, 10, 40, 40], [44, 10, 70, 40], [40, 20, 44, 30], [20, 40, 28, 44]],
        "edges": [[44, 10, 70, 10, 0], [70, 10, 70, 40, 0], [70, 40, 44, 40, 0], [44, 40, 44, 10, 0]],
        "ed_rm": [[1], [1], [1], [1]],
    }


def rplan_image() -> np.ndarray:
    """A 64 x 64 BGRA RPLAN image: two rooms, an interior door between them, a front door."""
    img = np.zeros((64, 64, 4), np.uint8)
    img[..., 1] = 13
    img[8:56, 4:60, 1] = 16
    img[10:54, 6:30, 1], img[10:54, 6:30, 0] = 0, 1
    img[10:54, 33:58, 1], img[10:54, 33:58, 0] = 3, 2
    img[20:32, 30:33, 1] = 17
    img[54:56, 10:20, 1] = 15
    img[8:56, 4:60, 3] = 255
    return img


def png_bytes(img: np.ndarray) -> bytes:
    ok, buf = cv2.imencode(".png", img)
    assert ok
    return buf.tobytes()


def shard_arrays(n: int = 2, size: int = 8) -> dict[str, np.ndarray]:
    """The arrays of a small valid shard (``n`` samples of ``size`` x ``size`` crops)."""
    rng = np.random.default_rng(0)
    samples = []
    for i in range(n):
        sdf = rng.integers(-20, 20, (size, size)).astype(np.float32) + 0.5
        samples.append({
            "input": rng.integers(-1, 2, (2, size, size)).astype(np.float32), "sdf": sdf,
            "tsdf": (np.clip(sdf, -4, 4) / 4).astype(np.float32), "pose": np.array([i, i]), "plan_id": i,
            "room_boxes": np.array([[0.1, 0.1, 0.5, 0.5]] * (i + 1), np.float32),
            "room_ids": np.arange(i + 1),
            "door_boxes": np.array([[0.4, 0.2, 0.6, 0.3]], np.float32), "door_rooms": np.array([[0, 1]]),
        })
    return encode_shard(samples, 4.0)


def npz_bytes(arrays: dict) -> bytes:
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return buf.getvalue()


def manifest_dict() -> dict:
    return {
        "format": "boxmap-shards", "format_version": 1, "split": "val", "gamma_px": 4.0,
        "counts": {"samples": 3, "shards": 2, "plans": 2},
        "shards": [{"file": "shard-00000.npz", "samples": 2, "sha256": "0" * 64, "bytes": 10},
                   {"file": "shard-00001.npz", "samples": 1, "sha256": "1" * 64, "bytes": 10}],
    }


TINY_NET = dict(backbone_channels=[4], d_model=8, nhead=2, num_encoder_layers=1, num_decoder_layers=1,
                dim_feedforward=8, num_queries=2, input_size=16)
"""A BoxMapNet of a few thousand parameters: its weights file is small and quick to load."""


def weights_blob() -> dict:
    net = BoxMapNet(**TINY_NET)
    return {"format": "boxmap-weights", "version": 1, "net": dict(TINY_NET), "state_dict": net.state_dict(),
            "gamma_px": 4.0, "card": {}}


def torch_bytes(obj) -> bytes:
    buf = io.BytesIO()
    torch.save(obj, buf)
    return buf.getvalue()


# ------------------------------------------------------------------------------------------------------
# damage at the byte level
# ------------------------------------------------------------------------------------------------------
def byte_damage(valid: bytes) -> st.SearchStrategy[bytes]:
    """Random bytes, truncations, byte flips and spliced chunks of ``valid``."""
    n = len(valid)

    def flip(edits):
        b = bytearray(valid)
        for pos, val in edits:
            b[pos % n] = val
        return bytes(b)

    def splice(args):
        at, cut, chunk = args
        return valid[: at % n] + chunk + valid[at % n + cut:]

    return st.one_of(
        st.binary(max_size=512),
        st.integers(0, n - 1).map(lambda k: valid[:k]),
        st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, 255)), min_size=1, max_size=8).map(flip),
        st.tuples(st.integers(0, n - 1), st.integers(0, 64), st.binary(max_size=64)).map(splice),
    )


# ------------------------------------------------------------------------------------------------------
# damage at the value level
# ------------------------------------------------------------------------------------------------------
def _paths(tree, prefix=()):
    """Every path (tuple of keys / indices) into a JSON-like tree, the root included."""
    out = [prefix]
    if isinstance(tree, dict):
        for k, v in tree.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(tree, list):
        for i, v in enumerate(tree):
            out += _paths(v, (*prefix, i))
    return out


def _get(tree, path):
    for k in path:
        tree = tree[k]
    return tree


def _edit(tree, path, value, delete=False):
    """``tree`` with the node at ``path`` replaced by ``value`` (or deleted); unchanged when gone."""
    if not path:
        return value
    try:
        parent = _get(tree, path[:-1])
        if delete:
            del parent[path[-1]]
        else:
            parent[path[-1]] = value
    except (KeyError, IndexError, TypeError):
        pass
    return tree


values = st.one_of(
    st.sampled_from(WEIRD), st.floats(allow_nan=True, allow_infinity=True), st.integers(),
    st.text(max_size=8),
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=5),
)
"""A replacement value."""


def tree_damage(valid: dict) -> st.SearchStrategy:
    """``valid`` (a JSON-like tree) with 1-4 edits: a node replaced by :data:`values`, deleted, or given
    another node's value."""
    paths = _paths(valid)
    edit = st.tuples(st.sampled_from(paths), st.sampled_from(["set", "delete", "move"]), values,
                     st.sampled_from(paths))

    def apply(edits):
        tree = copy.deepcopy(valid)
        for path, op, value, other in edits:
            if op == "move":
                try:
                    value = copy.deepcopy(_get(tree, other))
                except (KeyError, IndexError, TypeError):
                    continue
            tree = _edit(tree, path, value, delete=op == "delete")
        return tree

    return st.lists(edit, min_size=1, max_size=4).map(apply)


def dump_json(tree) -> bytes:
    return json.dumps(tree, allow_nan=True).replace(json.dumps(HUGE), "9" * 5000).encode()


def json_damage(valid: dict) -> st.SearchStrategy[bytes]:
    return st.one_of(byte_damage(dump_json(valid)), tree_damage(valid).map(dump_json))


def text_damage(valid: str) -> st.SearchStrategy[bytes]:
    """Tab-separated text with tokens replaced (numbers by NaN, inf, huge, words by numbers) or lines
    dropped and repeated."""
    lines = [ln.split("\t") for ln in valid.splitlines()]
    tokens = st.sampled_from(["nan", "inf", "-inf", "1e308", "-1e308", "1e-300", "0", "-0", "9" * 400,
                              "wall", "door", "bedroom", "", " ", "x", "1e400", "0x10"])
    edit = st.tuples(st.integers(0, len(lines) - 1), st.integers(0, 6), tokens)

    def apply(args):
        edits, drop, repeat = args
        rows = [list(r) for r in lines]
        for i, j, tok in edits:
            if j < len(rows[i]):
                rows[i][j] = tok
        rows = [r for k, r in enumerate(rows) if k not in drop] + [rows[k % len(rows)] for k in repeat]
        return "\n".join("\t".join(r) for r in rows).encode()

    sets = st.sets(st.integers(0, len(lines) - 1), max_size=3)
    return st.one_of(byte_damage(valid.encode()),
                     st.tuples(st.lists(edit, min_size=1, max_size=6), sets, st.lists(st.integers(0, 99),
                                                                                       max_size=3)).map(apply))


def image_damage(img: np.ndarray) -> st.SearchStrategy[bytes]:
    """Valid PNGs of damaged RPLAN images: rectangles painted with any channel value, other shapes,
    channel counts and bit depths."""
    h, w = img.shape[:2]
    paint = st.tuples(st.integers(0, 3), st.integers(0, 255), st.integers(0, h - 1), st.integers(0, w - 1),
                      st.integers(1, h), st.integers(1, w))

    def apply(edits):
        out = img.copy()
        for c, v, r, col, dh, dw in edits:
            out[r:r + dh, col:col + dw, c] = v
        return png_bytes(out)

    shapes = st.sampled_from([
        img[..., :3], img[..., 0], img[:1, :1], img.astype(np.uint16) * 256, np.zeros((1, 300, 4), np.uint8),
        np.full((16, 16, 4), 17, np.uint8),
    ]).map(png_bytes)
    return st.one_of(byte_damage(png_bytes(img)), st.lists(paint, min_size=1, max_size=6).map(apply), shapes)


def array_values() -> st.SearchStrategy[np.ndarray]:
    """Arrays of the wrong shape, type or values."""
    return st.sampled_from([
        np.zeros(()), np.zeros((0,)), np.zeros((3, 3)), np.full((2, 4), np.nan, np.float32),
        np.full((2, 2, 8, 8), np.inf), np.array(["a", "b"]), np.zeros((2, 2, 8, 8), np.complex64),
        np.array([5, -3, 9]), np.array([0, 10**9, 2**62]), np.arange(3) * -1, np.zeros((2, 2, 8, 8), bool),
        np.zeros((1, 2, 8, 8), np.int8), np.zeros((2, 2, 8), np.int8), np.array([[0, 1, 2]]),
        np.zeros((2, 2, 1 << 9), np.int16),
    ])


def arrays_damage(valid: dict) -> st.SearchStrategy[dict]:
    """``valid`` (a shard's arrays) with arrays replaced, deleted or swapped."""
    keys = sorted(valid)
    edit = st.tuples(st.sampled_from(keys), st.sampled_from(["set", "delete", "move"]), array_values(),
                     st.sampled_from(keys))

    def apply(edits):
        out = dict(valid)
        for k, op, arr, other in edits:
            if op == "delete":
                out.pop(k, None)
            else:
                out[k] = arr if op == "set" else valid[other]
        return out

    return st.lists(edit, min_size=1, max_size=4).map(apply)


def tensor_values() -> st.SearchStrategy:
    return st.sampled_from([
        torch.zeros(()), torch.zeros(3), torch.full((8, 8), float("nan")),
        torch.zeros(2, 2, dtype=torch.int64),
        torch.zeros(4, 2, 3, 3), torch.zeros(1, dtype=torch.complex64), torch.zeros(3, 8, dtype=torch.bool),
        "x", None, 1.5, [1, 2],
    ])


def blob_damage(valid: dict) -> st.SearchStrategy[dict]:
    """A weights blob with its config values, tensors and keys changed."""
    state_keys = sorted(valid["state_dict"])
    net_keys = sorted(valid["net"]) + ["bogus", "num_encoder_layers", "d_model"]
    top = sorted(valid) + ["hyper_parameters"]
    edit = st.one_of(
        st.tuples(st.just("net"), st.sampled_from(net_keys), values),
        st.tuples(st.just("state"), st.sampled_from(state_keys), tensor_values()),
        st.tuples(st.just("top"), st.sampled_from(top), values),
        st.tuples(st.just("drop"), st.sampled_from(state_keys + top), st.none()),
    )

    def apply(edits):
        blob = {**valid, "net": dict(valid["net"]), "state_dict": dict(valid["state_dict"])}
        for where, key, value in edits:
            if where == "net" and isinstance(blob.get("net"), dict):
                blob["net"][key] = value if value != HUGE else 10**40
            elif where == "state" and isinstance(blob.get("state_dict"), dict):
                blob["state_dict"][key] = value
            elif where == "top":
                blob[key] = value
            else:
                blob.pop(key, None)
                if isinstance(blob.get("state_dict"), dict):
                    blob["state_dict"].pop(key, None)
        return blob

    return st.lists(edit, min_size=1, max_size=4).map(apply)


# ------------------------------------------------------------------------------------------------------
# occupancy maps (ROS map YAML + image, bare PGM, ipa ground truth): read from files in a scratch folder
# ------------------------------------------------------------------------------------------------------
def map_grid() -> np.ndarray:
    """A 24 x 32 trinary PGM image: two free rooms in walls, unknown around."""
    img = np.full((24, 32), 205, np.uint8)
    img[2:22, 2:30] = 0
    img[4:20, 4:15] = 254
    img[4:20, 17:28] = 254
    img[10:14, 15:17] = 254
    return img


def ros_yaml() -> dict:
    return {"image": "m.pgm", "resolution": 0.05, "origin": [0.0, 0.0, 0.0], "negate": 0,
            "occupied_thresh": 0.65, "free_thresh": 0.196, "mode": "trinary"}


def pgm_bytes(img: np.ndarray) -> bytes:
    ok, buf = cv2.imencode(".pgm", img)
    assert ok
    return buf.tobytes()


def dump_yaml(tree) -> bytes:
    import yaml  # deferred: only the map inputs need it

    try:
        text = yaml.safe_dump(tree, default_flow_style=None)
    except yaml.YAMLError:
        text = "image: [unclosed"
    return text.replace(f"'{HUGE}'", "9" * 5000).replace(HUGE, "9" * 5000).encode()


def gray_damage(img: np.ndarray, fmt: str) -> st.SearchStrategy[bytes]:
    """Byte damage of the encoded image, and valid images of painted, reshaped or re-typed pixels."""
    h, w = img.shape[:2]
    enc = png_bytes if fmt == ".png" else pgm_bytes
    paint = st.tuples(st.integers(0, 255), st.integers(0, h - 1), st.integers(0, w - 1), st.integers(1, h),
                      st.integers(1, w))

    def apply(edits):
        out = img.copy()
        for v, r, c, dh, dw in edits:
            out[r:r + dh, c:c + dw] = v
        return enc(out)

    shapes = st.sampled_from([img[:1, :1], img.astype(np.uint16) * 257, np.zeros((1, 1), np.uint8),
                              np.dstack([img] * 3), np.full_like(img, 255)]).map(png_bytes)
    return st.one_of(byte_damage(enc(img)), st.lists(paint, min_size=1, max_size=4).map(apply), shapes)
