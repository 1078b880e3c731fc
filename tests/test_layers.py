"""The package's structure: one-way layers (import-linter) and no import cycles."""

from pathlib import Path

import grimp
import networkx as nx
from importlinter import cli as importlinter_cli

ROOT = Path(__file__).resolve().parents[1]


def test_layers_contract_is_kept(monkeypatch):
    monkeypatch.chdir(ROOT)  # the contract lives in pyproject.toml
    assert importlinter_cli.lint_imports(no_cache=True) == 0


def test_no_import_cycles_between_modules():
    graph = grimp.build_graph("boxmap", "data_pipeline", include_external_packages=False, cache_dir=None)
    g = nx.DiGraph()
    for m in graph.modules:
        for dep in graph.find_modules_directly_imported_by(m):
            g.add_edge(m, dep)
    # grimp counts imports made inside functions too
    assert [c for c in nx.strongly_connected_components(g) if len(c) > 1] == []
