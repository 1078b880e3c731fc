"""Errors that the command-line tools turn into one-line messages (exit code 2)."""

from __future__ import annotations


class BoxMapError(Exception):
    """Base class of every error the project raises on purpose for bad input."""


class FloorplanError(BoxMapError, ValueError):
    """A floorplan is malformed: degenerate or overlapping boxes, a misplaced door, an unreachable room."""


class FormatError(BoxMapError, ValueError):
    """A file could not be read: corrupt, of an unknown format, or missing the fields its format requires."""

    def __init__(self, path, problem: str):
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")


class PoseError(BoxMapError, ValueError):
    """A robot pose lies outside the map or inside a wall."""
