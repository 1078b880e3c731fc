"""File-level checks shared by the readers: JSON loading, typed keys, finite numbers, building a plan, each
failure a :class:`~boxmap.errors.FormatError` naming the file."""

from __future__ import annotations

import contextlib
import json
import math
import os
import sys
from pathlib import Path

from boxmap.errors import FloorplanError, FormatError
from boxmap.world.floorplan import Floorplan


def read_bytes(path) -> bytes:
    """The bytes of the file ``path``; :class:`FormatError` when it is missing or unreadable."""
    p = Path(path)
    if not p.is_file():
        raise FormatError(path, "no such file")
    try:
        return p.read_bytes()
    except OSError as e:
        raise FormatError(path, f"cannot read file: {e.strerror or e}") from None


def decode_text(data: bytes | str, path) -> str:
    """``data`` as UTF-8 text; :class:`FormatError` when it is not."""
    if isinstance(data, str):
        return data
    try:
        return bytes(data).decode("utf-8")
    except UnicodeDecodeError as e:
        raise FormatError(path, f"cannot read as UTF-8 text: {e}") from None


def parse_json(data: bytes | str, path="<bytes>") -> object:
    """Parse JSON text or bytes; every failure (bad syntax, bad encoding, numbers of more than 4300 digits,
    nesting too deep) is a :class:`FormatError` naming ``path``."""
    text = decode_text(data, path)
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise FormatError(path, f"invalid JSON: {e}") from None
    except ValueError as e:  # int() limit on huge numbers
        raise FormatError(path, f"invalid JSON: {e}") from None
    except RecursionError:
        raise FormatError(path, "invalid JSON: nested too deeply") from None


def load_json(path) -> object:
    """Parse a JSON file, turning every failure into :class:`FormatError`."""
    return parse_json(read_bytes(path), path)


def require(path, data: dict, key: str, kind: type | tuple[type, ...], where: str = "") -> object:
    """``data[key]`` checked for presence and type, else :class:`FormatError`."""
    if not isinstance(data, dict) or key not in data:
        raise FormatError(path, f"missing key {key!r}{where}")
    val = data[key]
    if not isinstance(val, kind):
        raise FormatError(path, f"key {key!r}{where} has the wrong type ({type(val).__name__})")
    return val


def numbers(path, seq, n: int | None, what: str, limit: float = 1e6) -> list[float]:
    """A list of ``n`` finite numbers of magnitude at most ``limit`` (any length when ``n`` is None)."""
    if not isinstance(seq, (list, tuple)) or (n is not None and len(seq) != n):
        raise FormatError(path, f"{what} must be a list of {n} numbers, got {seq!r:.80}")
    out = []
    for v in seq:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise FormatError(path, f"{what} must hold finite numbers, got {seq!r:.80}")
        if abs(v) > limit:
            raise FormatError(path, f"{what} holds an implausible coordinate {v!r}")
        out.append(float(v))
    return out


def build_plan(path, rooms, doors=(), name: str = "", meta: dict | None = None) -> Floorplan:
    """Construct (and so validate) a :class:`Floorplan`, turning :class:`FloorplanError` into FormatError."""
    try:
        return Floorplan(tuple(rooms), tuple(doors), name, dict(meta or {}))
    except FloorplanError as e:
        raise FormatError(path, f"not a valid floorplan: {e}") from None


@contextlib.contextmanager
def native_stderr_muted():
    """File descriptor 2 sent to /dev/null for the block: libpng and OpenCV print their own complaints
    about a damaged image there, and the reader's one error line says it instead."""
    try:
        fd = sys.stderr.fileno()
    except (AttributeError, OSError, ValueError):  # no file behind sys.stderr: nothing native to mute
        yield
        return
    sys.stderr.flush()
    saved, devnull = os.dup(fd), os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, fd)
        yield
    finally:
        os.dup2(saved, fd)
        os.close(saved)
        os.close(devnull)
