"""Exploration: the episode loop, strategies, metrics and pictures."""
