"""Exploration strategies: each chooses the next goal from the episode state."""

from boxmap.explore.strategies.frontier import FrontierStrategy

__all__ = ["FrontierStrategy"]
