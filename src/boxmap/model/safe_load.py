"""Loading torch files without running code from them: every weights file, pretrained checkpoint and
``ckpt_path=`` resume goes through :func:`torch_load`.

``torch.load(weights_only=True)`` rebuilds tensors and plain containers only; a pickle that names any other
callable (``os.system``, ``builtins.exec``, a class with a ``__reduce__``) is refused before anything runs.
:data:`SAFE_GLOBALS` adds the few harmless types a Lightning checkpoint may hold besides tensors (OmegaConf
containers in hyper-parameters, paths, ``defaultdict``); :func:`allow_checkpoint_types` registers them with
torch for the loads Lightning does itself (``trainer.fit(ckpt_path=...)``).

Full unpickling runs whatever code the file names, so it is only done when the user asks for it with the
environment variable :data:`UNSAFE_ENV` (``BOXMAP_UNSAFE_LOAD=1``), the one switch for every command.
"""

from __future__ import annotations

import collections
import io
import os
import pathlib
import pickle
import re
import sys
import typing
import zipfile
from pathlib import Path

import torch
from omegaconf import DictConfig, ListConfig
from omegaconf.base import ContainerMetadata, Metadata
from omegaconf.nodes import AnyNode, BooleanNode, BytesNode, FloatNode, IntegerNode, PathNode, StringNode

from boxmap.errors import BoxMapError

UNSAFE_ENV = "BOXMAP_UNSAFE_LOAD"
"""Set to ``1`` to unpickle torch files fully (trusted files only: a pickle can run any code on load)."""

SAFE_GLOBALS: tuple = (
    DictConfig, ListConfig, ContainerMetadata, Metadata,
    AnyNode, BooleanNode, BytesNode, FloatNode, IntegerNode, PathNode, StringNode,
    typing.Any, collections.defaultdict, dict, list, tuple, set, int, float, str, bool, bytes,
    pathlib.Path, pathlib.PosixPath, pathlib.PurePosixPath, pathlib.WindowsPath, pathlib.PureWindowsPath,
)
"""Types besides tensors and plain containers that checkpoints may hold; rebuilding them runs no code of
the file's choosing."""

UNSAFE_HINT = (
    f"full unpickling can run arbitrary code from the file; only if you trust it, rerun with {UNSAFE_ENV}=1"
)


def unsafe_allowed() -> bool:
    """Whether the user opted in to full unpickling (``BOXMAP_UNSAFE_LOAD=1``)."""
    return os.environ.get(UNSAFE_ENV, "").strip() == "1"


def allow_checkpoint_types() -> None:
    """Register :data:`SAFE_GLOBALS` with torch's weights-only unpickler (for Lightning's own loads)."""
    torch.serialization.add_safe_globals(list(SAFE_GLOBALS))


def torch_load(source: str | Path | bytes, path: str | Path | None = None) -> object:
    """The object of a torch file (a path, or its bytes with ``path`` naming it), loaded weights-only.

    A pickle naming a callable outside the allow-list is refused with a :class:`BoxMapError` that names the
    file, the callable and the opt-in; a file torch cannot read at all (truncated, not a torch file) is a
    :class:`BoxMapError` too. With ``BOXMAP_UNSAFE_LOAD=1`` the file is unpickled fully, with a warning.
    """
    name = str(path if path is not None else source if not isinstance(source, bytes) else "<bytes>")
    if not isinstance(source, bytes) and not Path(source).is_file():
        raise BoxMapError(f"{name}: no such file")
    unsafe = unsafe_allowed()
    if unsafe:
        print(f"warning: {name}: loading with full unpickling ({UNSAFE_ENV}=1)", file=sys.stderr)
    allow_checkpoint_types()
    try:
        return torch.load(_file(source), map_location="cpu", weights_only=not unsafe)
    except pickle.UnpicklingError as e:
        if "weights only" in str(e).lower() or "weights_only" in str(e):
            raise BoxMapError(f"{name}: refused: {_refused_what(str(e))}; {UNSAFE_HINT}") from None
        raise BoxMapError(f"{name}: not a readable torch file ({_short(e)})") from None
    except MemoryError:
        raise BoxMapError(f"{name}: not a readable torch file (it asks for more memory than there is)") \
            from None
    except Exception as e:  # noqa: BLE001 - torch raises many types on corrupt files; each is a bad file
        raise BoxMapError(f"{name}: not a readable torch file ({_short(e)})") from None


def _file(source):
    return io.BytesIO(source) if isinstance(source, bytes) else str(source)


def _short(e: Exception) -> str:
    """``Type: first line`` of an exception, at most 160 characters."""
    first = (str(e).strip().splitlines() or [""])[0]
    text = f"{type(e).__name__}: {first}" if first else type(e).__name__
    if isinstance(e, zipfile.BadZipFile):
        text = f"damaged archive: {first}"
    return text[:160]


def _refused_what(message: str) -> str:
    """What torch's weights-only unpickler refused, from its message (``posix.system``, an opcode, ...)."""
    found = re.search(r"GLOBAL ([\w.]+)", message)
    if found:
        return f"the file asks to call {found.group(1)}, which a weights-only load does not allow"
    op = re.search(r"Unsupported operand (\d+)", message)
    if op:
        return f"the file is a pickle with opcode {op.group(1)}, which a weights-only load does not allow"
    return "the file needs more than tensors to load, which a weights-only load does not allow"
