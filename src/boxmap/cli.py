"""Shared command-line plumbing: bad input ends with one line naming the problem and exit code 2."""

from __future__ import annotations

import argparse
import os
import sys
import traceback
from collections.abc import Callable, Sequence

from boxmap.errors import BoxMapError


def run(main: Callable[[Sequence[str] | None], int | None], argv: Sequence[str] | None = None) -> int:
    """Call ``main(argv)``; turn expected failures into ``error: ...`` on stderr and exit code 2."""
    try:
        return int(main(argv) or 0)
    except BoxMapError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except (FileNotFoundError, IsADirectoryError, PermissionError) as e:
        print(f"error: {e.filename}: {e.strerror}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader of stdout left (``| head``): nothing of ours failed
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no second error at exit's flush
        return 0


def positive_int(text: str) -> int:
    """An argparse ``type``: an integer >= 1 (argparse then exits 2 naming the option for anything else)."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {n}")
    return n


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """argparse's defaults formatter that leaves out ``(default: ...)`` where the help already says what
    the default is, or where there is none to say (None, False, an empty list)."""

    def _get_help_string(self, action):
        text = action.help or ""
        d = action.default
        if "default" in text.lower() or d is None or d is False or d is argparse.SUPPRESS or \
                (isinstance(d, list) and not d):
            return text
        return super()._get_help_string(action)


def parser(prog: str, description: str) -> argparse.ArgumentParser:
    return argparse.ArgumentParser(prog=prog, description=description, formatter_class=HelpFormatter)


class _WithoutJobErrorLine:
    """``sys.stderr`` less the line Hydra writes before re-raising a job's exception ("Error executing job
    with overrides: [...]"): the error's own line, or a bug's traceback, follows it."""

    def __init__(self, stream):
        self._stream = stream

    def write(self, text: str) -> int:
        if text.startswith("Error executing job with overrides"):
            return len(text)
        return self._stream.write(text)

    def __getattr__(self, name):
        return getattr(self._stream, name)


def run_hydra(main: Callable[[], object], config: str) -> int:
    """Call a ``@hydra.main`` function; a config that does not compose (a misspelled key or group option,
    an unparsable override) ends with one line naming ``config`` and the problem and exit code 2 instead of
    Hydra's report and exit code 1, as does a :class:`BoxMapError` raised inside a ``_target_`` Hydra
    builds. ``HYDRA_FULL_ERROR=1`` set by the user keeps Hydra's full tracebacks."""
    if os.environ.get("HYDRA_FULL_ERROR") == "1":
        main()
        return 0
    os.environ["HYDRA_FULL_ERROR"] = "1"  # Hydra re-raises instead of printing its report and exiting 1
    stderr = sys.stderr
    sys.stderr = _WithoutJobErrorLine(stderr)  # ... after writing "Error executing job with overrides"
    try:
        main()
    except Exception as e:  # noqa: BLE001 - only composition errors and BoxMapErrors are reported here
        line = composition_error(e)
        if line is None:
            raise
        print(f"error: {line if boxmap_error_of(e) is not None else f'{config}: {line}'}", file=stderr)
        return 2
    finally:
        sys.stderr = stderr
    return 0


COMPOSING = ("hydra/_internal/config_loader_impl.py", "hydra/_internal/defaults_list.py",
             "hydra/core/override_parser/", "hydra/_internal/config_repository.py")
"""Hydra's files that compose a config: an exception raised through them is a bad config or override."""


def composition_error(e: BaseException) -> str | None:
    """One line for an exception of a config that does not compose (a HydraException, or the ValueError /
    TypeError Hydra raises for some malformed group overrides) or of a BoxMapError behind ``e``; None for
    anything else (a bug: its traceback is wanted)."""
    from hydra.errors import HydraException  # deferred: Hydra is only needed by the Hydra entry points

    err = boxmap_error_of(e)
    if err is not None:
        return str(err)
    frames = [f.filename.replace("\\", "/") for f in traceback.extract_tb(e.__traceback__)]
    if isinstance(e, HydraException) or any(c in f for f in frames for c in COMPOSING):
        return hydra_problem(e)
    return None


def boxmap_error_of(e: BaseException) -> BoxMapError | None:
    """The :class:`BoxMapError` behind ``e`` (``e`` itself or its chain of causes), or None."""
    seen = 0
    while e is not None and seen < 16:
        if isinstance(e, BoxMapError):
            return e
        e, seen = e.__cause__ or e.__context__, seen + 1
    return None


def hydra_problem(e: BaseException) -> str:
    """One line of a Hydra error and its cause, e.g. ``Could not override 'traner.max_steps': unknown key
    'traner' (a new key needs a leading +)``."""
    cause = e.__cause__
    lines = [ln.strip() for ln in str(e).splitlines() if ln.strip()] or [type(e).__name__]
    if not isinstance(e, Exception) or type(e).__module__.startswith("builtins"):
        lines[0] = f"{type(e).__name__}: {lines[0]}" if lines[0] != type(e).__name__ else lines[0]
    text = lines[0].rstrip(".")
    if "Available options" in str(e):
        k = next(i for i, ln in enumerate(lines) if ln.startswith("Available options"))
        options = [ln for ln in lines[k + 1:] if not ln.endswith(":") and "=" not in ln]
        text += f" (available: {', '.join(options)})"
    full_key = getattr(cause, "full_key", None)
    if full_key and "not in struct" in str(cause):
        text += f": unknown key {full_key!r} (a new key needs a leading +)"
    elif cause is not None and str(cause).strip():
        text += f": {str(cause).strip().splitlines()[0]}"
    return text[:400]
