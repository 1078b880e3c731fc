"""A shard folder's ``manifest.json``: its format, its checks and the shards' sha256 checksums
(:mod:`boxmap.data.shards` reads and writes the shards themselves)."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from boxmap.errors import FormatError

FORMAT = "boxmap-shards"
FORMAT_VERSION = 1
MANIFEST = "manifest.json"


def sha256_of(path: str | Path, chunk: int = 1 << 20) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        while block := f.read(chunk):
            h.update(block)
    return h.hexdigest()


def read_manifest(folder: str | Path) -> dict:
    """``folder/manifest.json``, checked: format, shard list, counts; every shard file present."""
    folder = Path(folder)
    path = folder / MANIFEST
    if not folder.is_dir():
        raise FormatError(folder, "no such shard folder (build one with python -m data_pipeline.build)")
    if not path.is_file():
        raise FormatError(path, "missing: not a finished shard folder (python -m data_pipeline.build)")
    m = parse_manifest(path.read_bytes(), path)
    for s in m["shards"]:
        if not (folder / s["file"]).is_file():
            raise FormatError(folder / s["file"], f"shard file missing (listed in {MANIFEST})")
    return m


def parse_manifest(data: bytes, path: str | Path = MANIFEST) -> dict:
    """The checked manifest of a ``manifest.json``'s bytes (format, shard list, counts)."""
    try:
        m = json.loads(data.decode("utf-8"))
    except (ValueError, UnicodeDecodeError, RecursionError) as e:
        raise FormatError(path, f"not valid JSON ({str(e)[:120]})") from None
    if not isinstance(m, dict) or m.get("format") != FORMAT:
        raise FormatError(path, f"not a {FORMAT} manifest")
    if m.get("format_version") != FORMAT_VERSION:
        raise FormatError(path, f"format_version {m.get('format_version')!r}, not {FORMAT_VERSION}")
    shards = m.get("shards")
    try:
        if not isinstance(shards, list) or not shards:
            raise TypeError("no shards")
        total = 0
        for s in shards:
            if not (isinstance(s["file"], str) and isinstance(s["sha256"], str) and int(s["samples"]) > 0):
                raise TypeError(f"bad shard entry {s!r}")
            if Path(s["file"]).name != s["file"]:
                raise TypeError(f"shard file {s['file']!r} outside the folder")
            total += int(s["samples"])
        if int(m["counts"]["samples"]) != total or int(m["counts"]["shards"]) != len(shards):
            raise TypeError("counts disagree with the shard list")
        if not 0 < float(m["gamma_px"]) <= 64:
            raise ValueError(f"gamma_px {m['gamma_px']!r} outside (0, 64]")
    except (TypeError, KeyError, ValueError, OverflowError) as e:
        raise FormatError(path, f"malformed manifest: {str(e)[:160]}") from None
    return m


def verify_checksums(folder: str | Path, manifest: dict | None = None) -> int:
    """Check every shard's sha256 against the manifest; the first mismatch -> :class:`FormatError`."""
    bad = corrupt_shards(folder, manifest)
    if bad:
        raise FormatError(bad[0], CHECKSUM_MISMATCH)
    return len((manifest if manifest is not None else read_manifest(folder))["shards"])


CHECKSUM_MISMATCH = "sha256 checksum mismatch: the shard is corrupt or was modified"


def corrupt_shards(folder: str | Path, manifest: dict | None = None) -> list[Path]:
    """The shard files whose sha256 differs from the manifest's (a missing one -> :class:`FormatError`)."""
    folder = Path(folder)
    manifest = manifest if manifest is not None else read_manifest(folder)
    bad = []
    for s in manifest["shards"]:
        path = folder / s["file"]
        if not path.is_file():
            raise FormatError(path, f"shard file missing (listed in {MANIFEST})")
        if sha256_of(path) != s["sha256"]:
            bad.append(path)
    return bad
