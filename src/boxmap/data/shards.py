"""Pre-built training crops on disk: a folder of compressed shards and a ``manifest.json``.

``python -m data_pipeline.build`` writes such a folder; :class:`ShardDataset` streams it back as the very
sample dicts :class:`~boxmap.data.stream.ExplorationCrops` yields (so :func:`~boxmap.data.stream.collate`
works unchanged).

Layout::

    DIR/manifest.json        counts, split, plan seeds, generator config, per-shard file + samples + sha256
    DIR/shard-00000.npz      np.savez_compressed of one shard (N samples), written before the manifest

Arrays of a shard (``N`` samples, ``R``/``D`` room/door boxes over all of them)::

    input        int8   [N, 2, S, S]  the input channels; their values are -1, 0, +1, so int8 is exact
    sdf_half_px  int16  [N, S, S]     round(2 * sdf): the signed L-infinity distances are k + 0.5 pixels
                                      or the clip ±64, so this is EXACT (float32 ``sdf`` is stored instead
                                      should a sample ever hold other values)
    pose         int64  [N, 2]
    plan_id      int64  [N]
    room_offsets int64  [N + 1]       sample i owns room boxes room_offsets[i]:room_offsets[i + 1]
    room_boxes   float32 [R, 4]   room_ids int64 [R]
    door_offsets int64  [N + 1]   door_boxes float32 [D, 4]   door_rooms int64 [D, 2]

``tsdf`` is not stored: it is recomputed at load time as ``clip(sdf, ±gamma) / gamma`` in float32, the
same expression as :class:`~boxmap.data.crops.CropMaker`, hence bit-for-bit the streamed value (the writer
checks this and stores a float32 ``tsdf`` for any sample where it would not hold). Since the stored ``sdf``
is untruncated (±64 px), any ``gamma_px`` up to 64 can be asked for at load time, exactly.
"""

from __future__ import annotations

import io
import itertools
import json
import os
import warnings
import zipfile
import zlib
from collections.abc import Iterable, Iterator
from pathlib import Path

import numpy as np
from torch.utils.data import IterableDataset, get_worker_info

from boxmap.data.augment import random_dihedral
from boxmap.data.shard_manifest import (
    CHECKSUM_MISMATCH,
    FORMAT,
    FORMAT_VERSION,
    MANIFEST,
    corrupt_shards,
    read_manifest,
    sha256_of,
    verify_checksums,
)
from boxmap.data.stream import shard_index
from boxmap.errors import FormatError
from boxmap.geometry.conventions import GAMMA_PX

SHARD_PATTERN = "shard-{:05d}.npz"
SHARD_GLOB = "shard-*.npz"

ENCODING = {
    "input": "int8 [N,2,S,S], exact (values -1, 0, +1)",
    "sdf_half_px": "int16 [N,S,S] = round(2*sdf), exact (sdf is k+0.5 px or clipped at ±64)",
    "tsdf": "not stored: clip(sdf, ±gamma_px)/gamma_px in float32 at load time, bit-exact",
    "boxes": "float32 concatenated over the shard's samples; room_offsets/door_offsets [N+1] int64",
}

_REQUIRED = ("input", "pose", "plan_id", "room_offsets", "room_boxes", "room_ids", "door_offsets",
             "door_boxes", "door_rooms")


def tsdf_of(sdf: np.ndarray, gamma_px: float) -> np.ndarray:
    """The ``tsdf`` target from the untruncated ``sdf``: the expression of ``CropMaker.sample``."""
    g = float(gamma_px)
    return (np.clip(sdf, -g, g) / g).astype(np.float32)


# --- encoding ------------------------------------------------------------------------------------------
def encode_shard(samples: list[dict], gamma_px: float) -> dict[str, np.ndarray]:
    """Sample dicts -> the arrays of one shard (see the module docstring); lossless."""
    if not samples:
        raise ValueError("a shard needs at least one sample")
    inp = np.stack([np.asarray(s["input"]) for s in samples])
    enc = inp.astype(np.int8)
    if not np.array_equal(enc.astype(np.float32), inp):
        raise ValueError("input channels hold values other than -1, 0, +1; int8 would not be exact")
    sdf = np.stack([np.asarray(s["sdf"], dtype=np.float32) for s in samples])
    half = np.round(2.0 * sdf)
    out: dict[str, np.ndarray] = {"input": enc}
    if np.abs(half).max() < 2**15 and np.array_equal(half.astype(np.float32) * np.float32(0.5), sdf):
        out["sdf_half_px"] = half.astype(np.int16)
    else:  # not on the half-pixel lattice: keep it as it is
        out["sdf"] = sdf
    tsdf = np.stack([np.asarray(s["tsdf"], dtype=np.float32) for s in samples])
    if not np.array_equal(tsdf_of(sdf, gamma_px), tsdf):
        out["tsdf"] = tsdf
    out["pose"] = np.stack([np.asarray(s["pose"], dtype=np.int64).reshape(2) for s in samples])
    out["plan_id"] = np.array([int(s["plan_id"]) for s in samples], dtype=np.int64)
    for kind, ids_key, ids_w in (("room", "room_ids", None), ("door", "door_rooms", 2)):
        boxes = [np.asarray(s[f"{kind}_boxes"], dtype=np.float32).reshape(-1, 4) for s in samples]
        ids = [np.asarray(s[ids_key], dtype=np.int64) for s in samples]
        ids = [i.reshape(-1) if ids_w is None else i.reshape(-1, ids_w) for i in ids]
        if any(len(b) != len(i) for b, i in zip(boxes, ids, strict=True)):
            raise ValueError(f"{kind} boxes and {ids_key} differ in length")
        out[f"{kind}_offsets"] = np.concatenate([[0], np.cumsum([len(b) for b in boxes])]).astype(np.int64)
        out[f"{kind}_boxes"] = np.concatenate(boxes).astype(np.float32)
        out[ids_key] = np.concatenate(ids).astype(np.int64)
    return out


def decode_shard(arrays, gamma_px: float, path: str | Path = "<shard>") -> list[dict]:
    """The arrays of one shard -> sample dicts exactly as ``ExplorationCrops`` yields them."""
    missing = [k for k in _REQUIRED if k not in arrays]
    if missing or ("sdf_half_px" not in arrays and "sdf" not in arrays):
        raise FormatError(path, f"not a BoxMap shard: missing arrays {missing or ['sdf_half_px']}")
    odd = [k for k in arrays if np.asarray(arrays[k]).dtype.kind not in "biuf"]
    if odd:  # complex, object or string arrays would be cast (or fail) below
        raise FormatError(path, f"not a BoxMap shard: arrays {sorted(odd)} are not numbers")
    try:
        inp = np.asarray(arrays["input"])
        sdf = (
            np.asarray(arrays["sdf_half_px"]).astype(np.float32) * np.float32(0.5)
            if "sdf_half_px" in arrays else np.asarray(arrays["sdf"], dtype=np.float32)
        )
        tsdf = np.asarray(arrays["tsdf"], dtype=np.float32) if "tsdf" in arrays else tsdf_of(sdf, gamma_px)
        pose, plan_id = np.asarray(arrays["pose"]), np.asarray(arrays["plan_id"])
        ro, do = np.asarray(arrays["room_offsets"]), np.asarray(arrays["door_offsets"])
        rb, ri = np.asarray(arrays["room_boxes"]), np.asarray(arrays["room_ids"])
        db, dr = np.asarray(arrays["door_boxes"]), np.asarray(arrays["door_rooms"])
    except (ValueError, TypeError, OSError, EOFError, zipfile.BadZipFile) as e:  # a damaged member
        raise FormatError(path, f"corrupt shard ({str(e)[:120]})") from None
    ints, floats = (inp, pose, plan_id, ro, do, ri, dr), (rb, db)
    if inp.ndim != 4 or ri.ndim != 1 or not all(a.dtype.kind in "iub" for a in ints) or not all(
            a.dtype.kind in "iuf" for a in floats):
        raise FormatError(path, "not a BoxMap shard: arrays of the wrong rank or type")
    n = len(inp)
    ok = (
        inp.ndim == 4 and inp.shape[1] == 2 and sdf.shape == (n, *inp.shape[2:]) and tsdf.shape == sdf.shape
        and pose.shape == (n, 2) and plan_id.shape == (n,) and ro.shape == (n + 1,) and do.shape == (n + 1,)
        and rb.ndim == 2 and rb.shape[1] == 4 and len(ri) == len(rb) == ro[-1]
        and db.ndim == 2 and db.shape[1] == 4 and dr.shape == (len(db), 2) and len(db) == do[-1]
    )
    if not ok or np.any(np.diff(ro) < 0) or np.any(np.diff(do) < 0) or ro[0] != 0 or do[0] != 0:
        raise FormatError(path, "inconsistent array shapes in shard")
    if not (np.isfinite(sdf).all() and np.isfinite(tsdf).all() and np.isfinite(rb).all()
            and np.isfinite(db).all()):
        raise FormatError(path, "shard holds NaN or infinite values")
    inp = inp.astype(np.float32)
    samples = []
    for i in range(n):
        r0, r1, d0, d1 = int(ro[i]), int(ro[i + 1]), int(do[i]), int(do[i + 1])
        samples.append({
            "input": inp[i],
            "tsdf": tsdf[i],
            "sdf": sdf[i],
            "room_boxes": rb[r0:r1].astype(np.float32),
            "room_ids": ri[r0:r1].astype(np.int64),
            "door_boxes": db[d0:d1].astype(np.float32),
            "door_rooms": dr[d0:d1].astype(np.int64).reshape(-1, 2),
            "pose": pose[i].astype(np.int64),
            "plan_id": int(plan_id[i]),
        })
    return samples


def load_arrays(path: str | Path, data: bytes | None = None) -> dict[str, np.ndarray]:
    """Every array of a shard file (``data``: its bytes, ``path`` naming it), read now; any damage ->
    :class:`FormatError` naming the file."""
    path = Path(path)
    if data is None and not path.is_file():
        raise FormatError(path, "shard file missing")
    try:
        with np.load(path if data is None else io.BytesIO(data), allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except (ValueError, OSError, EOFError, KeyError, TypeError, AttributeError, IndexError, OverflowError,
            MemoryError, RuntimeError, NotImplementedError, zipfile.BadZipFile, zlib.error) as e:
        raise FormatError(path, f"corrupt shard ({type(e).__name__}: {str(e)[:120]})") from None


# --- writing -------------------------------------------------------------------------------------------
class ShardWriter:
    """Collects samples and writes ``shard-NNNNN.npz`` files of ``shard_size`` samples, then the manifest.

    Every file is written to a temporary name and renamed, and the manifest comes last: a folder without
    ``manifest.json`` is an unfinished build.
    """

    def __init__(self, folder: str | Path, shard_size: int = 256, gamma_px: float = GAMMA_PX):
        if shard_size <= 0:
            raise ValueError(f"shard_size must be positive, got {shard_size}")
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.shard_size = int(shard_size)
        self.gamma_px = float(gamma_px)
        self.pending: list[dict] = []
        self.shards: list[dict] = []
        self.samples = 0

    def add(self, sample: dict) -> None:
        self.pending.append(sample)
        self.samples += 1
        if len(self.pending) >= self.shard_size:
            self.flush()

    def extend(self, samples: Iterable[dict]) -> None:
        for s in samples:
            self.add(s)

    def flush(self) -> None:
        if not self.pending:
            return
        name = SHARD_PATTERN.format(len(self.shards))
        path = self.folder / name
        tmp = self.folder / f".{name}.tmp"
        with open(tmp, "wb") as f:
            np.savez_compressed(f, **encode_shard(self.pending, self.gamma_px))
        os.replace(tmp, path)
        self.shards.append({
            "file": name, "samples": len(self.pending), "sha256": sha256_of(path),
            "bytes": path.stat().st_size,
        })
        self.pending = []

    def close(self, **meta) -> dict:
        """Write the last shard and ``manifest.json`` (``meta`` merged in); return the manifest."""
        self.flush()
        counts = {**meta.pop("counts", {}), "samples": self.samples, "shards": len(self.shards)}
        manifest = {
            "format": FORMAT, "format_version": FORMAT_VERSION, **meta, "counts": counts,
            "gamma_px": meta.get("gamma_px", self.gamma_px), "encoding": ENCODING, "shards": self.shards,
        }
        tmp = self.folder / f".{MANIFEST}.tmp"
        tmp.write_text(json.dumps(manifest, indent=1) + "\n")
        os.replace(tmp, self.folder / MANIFEST)
        return manifest


def _without_corrupt(folder: Path, manifest: dict) -> dict:
    """``manifest`` without the shards whose checksum fails, each named in a warning."""
    bad = {p.name for p in corrupt_shards(folder, manifest)}
    for name in sorted(bad):
        warnings.warn(f"{folder / name}: {CHECKSUM_MISMATCH}; skipped (rebuild it with "
                      "python -m data_pipeline.build)", UserWarning, stacklevel=3)
    kept = [s for s in manifest["shards"] if s["file"] not in bad]
    if not kept:
        raise FormatError(folder, f"every shard fails its sha256 checksum ({len(bad)} of {len(bad)})")
    return {**manifest, "shards": kept}


class ShardDataset(IterableDataset):
    """Streams a folder written by ``python -m data_pipeline.build`` as ``ExplorationCrops`` samples.

    Args:
        path: the shard folder (``manifest.json`` + ``shard-*.npz``).
        split: the split it is used as; a manifest of another split only warns (the smoke run trains on
            validation shards on purpose).
        length: at most this many samples per pass (over all workers together); ``None``: every sample.
            A length above the folder's sample count goes around again, as ``ExplorationCrops`` does.
        seed: base of the shuffle and augmentation draws.
        shuffle: a fresh order of the shard files and of the samples within each shard on every pass.
        augment: a random dihedral transform per sample (:func:`~boxmap.data.augment.random_dihedral`).
        gamma_px: truncation of the ``tsdf`` targets (recomputed exactly from the stored ``sdf``);
            ``None``: the one the shards were built with.
        verify: check every shard's sha256 now: a shard that fails is named in a warning and left out
            (every shard failing -> :class:`FormatError`); ``"strict"``: the first that fails ->
            :class:`FormatError` naming it. Shards are checked for damage when read either way.

    Sharding: with at least as many shard files as workers (DataLoader workers x DDP ranks), worker ``w``
    of ``n`` reads the files ``w, w + n, ...`` of the pass's file order; with fewer files every worker reads
    every file and keeps samples ``w, w + n, ...``. Either way no sample is read twice in a pass and the
    workers together cover them all. Without shuffle the order is the build's, so a validation set is the
    same at every pass.
    """

    def __init__(
        self,
        path: str | Path,
        split: str | None = None,
        length: int | None = None,
        seed: int = 0,
        shuffle: bool = False,
        augment: bool = False,
        gamma_px: float | None = None,
        verify: bool | str = True,
    ):
        super().__init__()
        self.path = Path(path)
        self.manifest = read_manifest(self.path)
        if verify == "strict":
            verify_checksums(self.path, self.manifest)
        elif verify:
            self.manifest = _without_corrupt(self.path, self.manifest)
        built = self.manifest.get("split")
        if split is not None and built is not None and built != split:
            warnings.warn(
                f"{self.path}: shards of split {built!r} used as split {split!r}", UserWarning, stacklevel=2
            )
        self.split = split
        self.length = None if length is None else int(length)
        if self.length is not None and self.length < 0:
            raise ValueError(f"length must be >= 0, got {length}")
        self.seed = int(seed)
        self.shuffle = bool(shuffle)
        self.augment = bool(augment)
        self.gamma_px = float(self.manifest["gamma_px"] if gamma_px is None else gamma_px)
        if not 0 < self.gamma_px <= 64:
            raise ValueError(f"gamma_px must be in (0, 64], got {self.gamma_px}")
        self.files = [self.path / s["file"] for s in self.manifest["shards"]]
        self.counts = [int(s["samples"]) for s in self.manifest["shards"]]
        self.n_samples = sum(self.counts)
        self.epoch = 0
        self._passes = 0

    def __len__(self) -> int:
        return self.n_samples if self.length is None else self.length

    def set_epoch(self, epoch: int) -> None:
        self.epoch = int(epoch)

    def _iter_key(self) -> int:
        """Differs between iterators: in a worker torch's per-iterator base seed (the same in every worker
        of one iterator, reproducible under a seeded torch RNG), in the main process a counter."""
        info = get_worker_info()
        if info is not None:
            return int(info.seed - info.id) % (2**63)
        self._passes += 1
        return self._passes - 1

    def read(self, k: int) -> list[dict]:
        """All samples of shard file ``k`` in stored order."""
        path = self.files[k]
        samples = decode_shard(load_arrays(path), self.gamma_px, path)
        if len(samples) != self.counts[k]:
            raise FormatError(path, f"holds {len(samples)} samples, {MANIFEST} says {self.counts[k]}")
        return samples

    def _one_pass(self, me: int, n: int, key: list[int]) -> Iterator[tuple[int, dict]]:
        """(global sample index, sample) of this worker's share of one pass."""
        n_files = len(self.files)
        starts = np.concatenate([[0], np.cumsum(self.counts)])
        order = np.arange(n_files)
        if self.shuffle:
            order = np.random.default_rng([self.seed, self.epoch, *key]).permutation(n_files)
        by_file = n_files >= n
        for k in (order[me::n] if by_file else order):
            k = int(k)
            idx = np.arange(self.counts[k])
            if self.shuffle:
                idx = np.random.default_rng([self.seed, self.epoch, *key, k]).permutation(self.counts[k])
            if not by_file:
                idx = idx[(int(starts[k]) + idx) % n == me]
                if not len(idx):
                    continue
            samples = self.read(k)
            for i in idx:
                yield int(starts[k] + i), samples[int(i)]

    def __iter__(self) -> Iterator[dict]:
        me, n = shard_index()
        limit = None
        if self.length is not None:
            limit = self.length // n + (1 if me < self.length % n else 0)
            if limit == 0:
                return
        produced, base = 0, self._iter_key()
        for p in itertools.count():
            key = [base, p]
            before = produced
            for g, sample in self._one_pass(me, n, key):
                if self.augment:
                    sample = random_dihedral(sample, np.random.default_rng([self.seed, self.epoch, *key, g]))
                yield sample
                produced += 1
                if limit is not None and produced >= limit:
                    return
            if limit is None or produced == before:
                return
