"""Exploration strategies: each chooses the next goal from the episode state.

=============  ====  ===========================================================================
name           C     what
=============  ====  ===========================================================================
``greedy``     C1    BoxMap: nearest unvisited room on Ĝ^nav (:mod:`.greedy`)
``rh``         C2    BoxMap: first room of the shortest tour over all unvisited rooms (:mod:`.rh`)
``frontier``   C3    frontier exploration on the accumulated map (:mod:`.frontier`)
``frontier_nn``  C4  frontier exploration, gain counted on the network's completion (:mod:`.frontier_nn`)
``hybrid``     C5    RH on graphs predicted from the accumulated map (:mod:`.hybrid`)
``oracle``     --    shortest measurement tour on the ground-truth room graph (:mod:`.oracle`)
``greedy_gt``  --    ``greedy`` with ground-truth crop boxes instead of the network (upper bound)
``rh_gt``      --    ``rh`` with ground-truth crop boxes
=============  ====  ===========================================================================
"""

from boxmap.explore.strategies.boxmap_base import TopoStrategy
from boxmap.explore.strategies.frontier import FrontierStrategy
from boxmap.explore.strategies.frontier_nn import FrontierNNStrategy
from boxmap.explore.strategies.greedy import GreedyStrategy
from boxmap.explore.strategies.hybrid import HybridStrategy
from boxmap.explore.strategies.oracle import OracleStrategy
from boxmap.explore.strategies.rh import RHStrategy

STRATEGIES = ("greedy", "rh", "frontier", "frontier_nn", "hybrid", "oracle", "greedy_gt", "rh_gt")
"""Every strategy name :func:`make_strategy` knows."""
DEFAULT_STRATEGIES = ("greedy", "rh", "frontier", "frontier_nn", "hybrid", "oracle")
"""The paper's table (C1-C5) and the oracle."""
NEEDS_MODEL = frozenset({"greedy", "rh", "frontier_nn", "hybrid"})
"""Strategies that run the trained network."""

CLASSES = {"greedy": GreedyStrategy, "rh": RHStrategy, "frontier": FrontierStrategy,
           "frontier_nn": FrontierNNStrategy, "hybrid": HybridStrategy, "oracle": OracleStrategy,
           "greedy_gt": GreedyStrategy, "rh_gt": RHStrategy}
"""The dataclass of each strategy name (its fields: the strategy's settings)."""

MEMORY_CLASS = {"greedy": "O(M^2)", "rh": "O(M^2)", "frontier": "O(N^2)", "frontier_nn": "O(N^2)",
                "hybrid": "O(N^2)", "oracle": "O(M^2)", "greedy_gt": "O(M^2)", "rh_gt": "O(M^2)"}


def make_strategy(name: str, predictor=None, **kw):
    """A fresh strategy by name; ``predictor`` (``predict(inputs, pose_rc)``) for the model strategies."""
    if name == "frontier":
        return FrontierStrategy(**kw)
    if name == "oracle":
        return OracleStrategy(**kw)
    if name == "frontier_nn":
        return FrontierNNStrategy(predictor=predictor, **kw)
    if name in ("greedy", "greedy_gt"):
        return GreedyStrategy(predictor="oracle" if name.endswith("_gt") else predictor, name=name, **kw)
    if name in ("rh", "rh_gt"):
        return RHStrategy(predictor="oracle" if name.endswith("_gt") else predictor, name=name, **kw)
    if name == "hybrid":
        return HybridStrategy(predictor=predictor, **kw)
    raise ValueError(f"unknown strategy {name!r} (known: {', '.join(STRATEGIES)})")


__all__ = [
    "CLASSES",
    "DEFAULT_STRATEGIES",
    "MEMORY_CLASS",
    "NEEDS_MODEL",
    "STRATEGIES",
    "FrontierNNStrategy",
    "FrontierStrategy",
    "GreedyStrategy",
    "HybridStrategy",
    "OracleStrategy",
    "RHStrategy",
    "TopoStrategy",
    "make_strategy",
]


def final_map(strategy):
    """``(graph, map)`` an episode ends with: the graph strategies' final :class:`~boxmap.mapping.topo.
    TopoGraph` (consolidated once) and its rendering; ``(None, map_estimate())`` for a strategy with its own
    map estimate (the oracle); ``(None, None)`` where the accumulated map is the estimate."""
    if hasattr(strategy, "final_graph"):
        graph = strategy.final_graph()
        return graph, graph.render()
    if hasattr(strategy, "map_estimate"):
        return None, strategy.map_estimate()
    return None, None
