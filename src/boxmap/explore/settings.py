"""The settings of each strategy: ``conf/strategy/<name>.yaml``, with ``conf/mapping/`` and ``conf/refine/``
as the graph strategies' ``topo_kwargs`` and ``refine_kwargs``, and per-strategy overrides on top.

:func:`strategy_settings` turns those into the keywords of :func:`~boxmap.explore.strategies.make_strategy`
and rejects a name or key the strategies do not have (a misspelled override must not be ignored).
"""

from __future__ import annotations

import dataclasses
import inspect

from omegaconf import OmegaConf

from boxmap.configs import compose
from boxmap.errors import BoxMapError
from boxmap.explore.strategies import CLASSES, STRATEGIES, TopoStrategy
from boxmap.explore.strategies.views import MODES
from boxmap.mapping.refine import refine_prediction, snap_box, snap_doors
from boxmap.mapping.topo import TopoGraph

GROUP_OF = {"greedy_gt": "greedy", "rh_gt": "rh"}
"""Strategies configured by another's group (the ground-truth variants)."""
NOT_SETTINGS = ("predictor", "name")
"""Strategy fields that are no settings: the predictor comes from ``eval.predictor``, the name is the key."""
GRAPH_STATE = ("shape", "rooms", "doors", "same_room", "n_updates", "_next_room", "_next_door")
"""Fields of :class:`~boxmap.mapping.topo.TopoGraph` that are its state, not thresholds."""
NESTED = ("topo_kwargs", "refine_kwargs", "final_kwargs")
"""Keyword-dict settings: an override updates them key by key."""
FRONTIER_SIZE = {"frontier": "min_frontier", "frontier_nn": "min_frontier"}
"""Each strategy's field for the minimum frontier size (the graph strategies': ``finish_min_frontier``),
which ``eval.min_frontier`` sets for all of them."""


def frontier_size_field(name: str) -> str:
    """The field of strategy ``name`` that takes the shared minimum frontier size."""
    return FRONTIER_SIZE.get(name, "finish_min_frontier")


def setting_names(name: str) -> list[str]:
    """The settings of strategy ``name``: its dataclass fields, in order, but the predictor and the name."""
    return [f.name for f in dataclasses.fields(CLASSES[name]) if f.name not in NOT_SETTINGS]


def mapping_names() -> list[str]:
    """The thresholds of :class:`~boxmap.mapping.topo.TopoGraph` (its fields but its state)."""
    return [f.name for f in dataclasses.fields(TopoGraph) if f.name not in GRAPH_STATE]


def refine_names() -> list[str]:
    """The keywords of :func:`~boxmap.mapping.refine.refine_prediction`, with those it passes on to
    :func:`~boxmap.mapping.refine.snap_box` and :func:`~boxmap.mapping.refine.snap_doors`."""
    own = list(inspect.signature(refine_prediction).parameters)[2:-1]  # after pred, measured; before **kw
    room = list(inspect.signature(snap_box).parameters)[2:]  # after box, grid
    door = list(inspect.signature(snap_doors).parameters)[5:]  # after the boxes, pairs, scores, measured
    return own + room + [k for k in door if k != "openings"]  # openings: found by refine_prediction itself


def _check_name(name: str) -> None:
    if name not in STRATEGIES:
        raise BoxMapError(f"unknown strategy {name!r} (known: {', '.join(STRATEGIES)})")


def _check(where: str, keys, known) -> None:
    bad = [k for k in keys if k not in known]
    if bad:
        raise BoxMapError(f"{where}: unknown setting {', '.join(map(repr, bad))} (known: {', '.join(known)})")


def strategy_settings(name: str, groups: dict, mapping: dict | None = None, refine: dict | None = None,
                      overrides: dict | None = None, mode: str | None = None,
                      min_frontier: int | None = None) -> dict:
    """The keywords of ``make_strategy(name, ...)``: its group's settings (``groups[name]``, the ground-truth
    variants reading their base's), ``mapping`` and ``refine`` as a graph strategy's ``topo_kwargs`` and
    ``refine_kwargs``, ``mode`` (``eval.mode``, None: the group's) as a graph strategy's ``mode``,
    ``min_frontier`` (``eval.min_frontier``) as its minimum frontier size (:func:`frontier_size_field`), then
    ``overrides`` (the keyword dicts updated key by key). Unknown strategy names, keys and modes raise
    :class:`~boxmap.errors.BoxMapError` naming them."""
    _check_name(name)
    kw = dict(groups.get(GROUP_OF.get(name, name)) or {})
    if issubclass(CLASSES[name], TopoStrategy):
        kw["topo_kwargs"] = dict(mapping or {})
        kw["refine_kwargs"] = dict(refine or {})
        if mode is not None:
            if mode not in MODES:
                raise BoxMapError(f"unknown mode {mode!r} (known: {', '.join(MODES)})")
            kw["mode"] = mode
    if min_frontier is not None and name != "oracle":
        kw[frontier_size_field(name)] = int(min_frontier)
    for k, v in (overrides or {}).items():
        kw[k] = {**kw.get(k, {}), **v} if k in NESTED and isinstance(v, dict) else v
    _check(f"strategy {name}", kw, setting_names(name))
    if "topo_kwargs" in kw:
        _check(f"strategy {name}: topo_kwargs", kw["topo_kwargs"], mapping_names())
    if "refine_kwargs" in kw:
        _check(f"strategy {name}: refine_kwargs", kw["refine_kwargs"], refine_names())
        kw["refine_kwargs"] = {k: tuple(v) if isinstance(v, list) else v  # door_side: a tuple in the code
                               for k, v in kw["refine_kwargs"].items()}
    return kw


def conf_group(group: str, option: str = "default") -> dict:
    """``conf/<group>/<option>.yaml`` composed (its defaults list applied) as a plain dict."""
    return OmegaConf.to_container(compose(f"{group}/{option}")[group], resolve=True)


def conf_settings(name: str, overrides: dict | None = None, mode: str | None = None) -> dict:
    """:func:`strategy_settings` of ``name`` from ``conf/`` alone (what ``python -m boxmap.explore`` runs),
    with the evaluation's shared ``eval.min_frontier``."""
    _check_name(name)
    group = GROUP_OF.get(name, name)
    min_frontier = compose("evaluate").eval.min_frontier
    return strategy_settings(name, {group: conf_group("strategy", group)}, conf_group("mapping"),
                             conf_group("refine"), overrides, mode, min_frontier)
