"""The strategy, mapping and refine config groups equal the code's defaults, and reach the strategies."""

import dataclasses
import inspect

import pytest
from hydra.errors import ConfigCompositionException
from omegaconf import OmegaConf

from boxmap.configs import compose
from boxmap.errors import BoxMapError
from boxmap.explore.settings import (
    NESTED,
    conf_settings,
    frontier_size_field,
    mapping_names,
    refine_names,
    setting_names,
    strategy_settings,
)
from boxmap.explore.strategies import CLASSES, DEFAULT_STRATEGIES, make_strategy
from boxmap.mapping.refine import refine_prediction, snap_box, snap_doors
from boxmap.mapping.topo import TopoGraph
from boxmap.pathing import DEFAULT_MIN_FRONTIER


def _default(f: dataclasses.Field):
    return f.default_factory() if f.default is dataclasses.MISSING else f.default


def _same(conf: dict, code: dict) -> None:
    """Same keys in the same order, same values of the same types (YAML 2 is not 2.0)."""
    assert list(conf) == list(code)
    for k, v in code.items():
        c = tuple(conf[k]) if isinstance(v, tuple) else conf[k]
        assert c == v and type(c) is type(v), (k, conf[k], v)


@pytest.fixture(scope="module")
def e():
    return OmegaConf.to_container(compose("evaluate").eval, resolve=True)


@pytest.mark.parametrize("name", DEFAULT_STRATEGIES)
def test_strategy_group_is_the_dataclass_defaults(e, name):
    shared = ("topo_kwargs", "refine_kwargs", frontier_size_field(name))  # from eval.mapping, ... below
    fields = [f for f in dataclasses.fields(CLASSES[name]) if f.name not in ("predictor", "name")]
    code = {f.name: _default(f) for f in fields if f.name not in shared}
    _same(e["strategies_cfg"][name], code)


@pytest.mark.parametrize("name", [s for s in DEFAULT_STRATEGIES if s != "oracle"])
def test_one_minimum_frontier_size_for_every_strategy(e, name):
    field = {f.name: f for f in dataclasses.fields(CLASSES[name])}[frontier_size_field(name)]
    assert e["min_frontier"] == DEFAULT_MIN_FRONTIER == field.default
    kw = strategy_settings(name, e["strategies_cfg"], e["mapping"], e["refine"], min_frontier=7)
    assert kw[frontier_size_field(name)] == 7


def test_mapping_group_is_the_graph_defaults(e):
    state = {"shape", "rooms", "doors", "same_room", "n_updates", "_next_room", "_next_door"}
    code = {f.name: _default(f) for f in dataclasses.fields(TopoGraph) if f.name not in state}
    assert list(code) == mapping_names()
    _same(e["mapping"], code)


def test_refine_group_is_the_refine_defaults(e):
    def defaults(fn, skip):
        return {k: p.default for k, p in inspect.signature(fn).parameters.items()
                if k not in skip and p.default is not inspect.Parameter.empty}

    code = {**defaults(refine_prediction, ()), **defaults(snap_box, ()),
            **defaults(snap_doors, ("room_boxes", "door_boxes", "door_rooms", "door_scores", "measured",
                                    "openings"))}  # found by refine_prediction, no setting
    assert list(code) == refine_names()
    _same(e["refine"], code)


@pytest.mark.parametrize("name", ["greedy", "rh", "hybrid", "greedy_gt", "frontier", "frontier_nn", "oracle"])
def test_configured_strategy_equals_the_default_one(e, name):
    kw = strategy_settings(name, e["strategies_cfg"], e["mapping"], e["refine"],
                           min_frontier=e["min_frontier"])
    assert set(kw) == set(setting_names(name))
    a, b = make_strategy(name, predictor="oracle", **kw), make_strategy(name, predictor="oracle")
    for f in dataclasses.fields(a):
        if f.name not in ("topo_kwargs", "refine_kwargs"):
            assert getattr(a, f.name) == getattr(b, f.name), f.name
    if "topo_kwargs" in kw:  # the groups are what the empty defaults meant
        assert TopoGraph((8, 8), **a.topo_kwargs) == TopoGraph((8, 8))
        assert list(a.refine_kwargs) == refine_names()
    assert conf_settings(name) == kw


def test_overrides_update_settings_and_keyword_dicts(e):
    kw = strategy_settings("rh", e["strategies_cfg"], e["mapping"], e["refine"],
                           {"final_refine": False, "topo_kwargs": {"iou_match": 0.4}})
    assert kw["final_refine"] is False and kw["planner"] == "rh"
    assert kw["topo_kwargs"]["iou_match"] == 0.4 and kw["topo_kwargs"]["nms_iomin"] == 0.95
    assert set(NESTED) <= set(setting_names("greedy"))


@pytest.mark.parametrize("over,named", [
    ({"alhpa": 0.6}, "alhpa"),
    ({"topo_kwargs": {"iou_mach": 0.4}}, "iou_mach"),
    ({"refine_kwargs": {"snap_pz": 3}}, "snap_pz"),
    ({"predictor": "oracle"}, "predictor"),
])
def test_a_misspelled_setting_fails_naming_it(e, over, named):
    with pytest.raises(BoxMapError, match=named):
        strategy_settings("greedy", e["strategies_cfg"], e["mapping"], e["refine"], over)


def test_a_misspelled_strategy_fails_naming_it(e):
    with pytest.raises(BoxMapError, match="gredy"):
        strategy_settings("gredy", e["strategies_cfg"])


def test_a_misspelled_group_key_fails_at_composition():
    with pytest.raises(ConfigCompositionException, match="alhpa"):
        compose("evaluate", ["eval.strategies_cfg.greedy.alhpa=0.6"])
    with pytest.raises(ConfigCompositionException, match="iou_mach"):
        compose("evaluate", ["eval.mapping.iou_mach=0.4"])
