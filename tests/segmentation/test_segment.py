"""Segmentation of whole maps: generated plans rendered as complete maps, the label steps, the settings."""

from __future__ import annotations

import dataclasses
import functools

import cv2
import numpy as np
import pytest

from boxmap.errors import BoxMapError
from boxmap.mapping.predictors import ModelPredictor, load_predictor
from boxmap.segmentation.figure import overlay_figure, panels_figure
from boxmap.segmentation.labels import grow, merge_open, relabel
from boxmap.segmentation.network import network_grid, tile_centres
from boxmap.segmentation.outputs import graph_record
from boxmap.segmentation.pipeline import SegmentSettings, load_settings, segment
from boxmap.segmentation.score import segmentation_score
from boxmap.world.formats.map_world import plan_map
from boxmap.world.generate import generate
from boxmap.world.grid import FREE, OCCUPIED

RES = 0.05


@functools.lru_cache(maxsize=4)
def _plan_map(seed: int):
    return plan_map(generate(seed, 5), RES)


@functools.lru_cache(maxsize=1)
def _predictor():
    return ModelPredictor(load_predictor())


def test_code_defaults_are_the_config():
    conf, code = load_settings(), SegmentSettings()
    for f in dataclasses.fields(SegmentSettings):
        if f.name not in ("topo_kwargs", "refine_kwargs"):
            assert getattr(conf, f.name) == getattr(code, f.name), f.name
    assert conf.topo_kwargs and conf.refine_kwargs  # exploration's own groups


def test_unknown_setting_is_an_error():
    with pytest.raises(BoxMapError):
        load_settings(["segment.no_such_knob=1"])


@pytest.mark.parametrize("seed", [1_000_000, 1_000_003])
def test_network_finds_the_rooms_of_a_generated_plan(seed, one_thread):
    m = _plan_map(seed)
    seg = segment(m.grid, m.resolution, "network", load_settings(), _predictor(), progress=False)
    assert seg.labels.shape == m.grid.shape
    assert (seg.labels[m.grid != FREE] == 0).all()  # rooms are free space
    assert (seg.labels[m.grid == FREE] > 0).all()  # every free pixel has a room
    s = segmentation_score(m.rooms, seg.labels, m.resolution)
    assert s["f1_iou50"] >= 0.8 and s["recall"] >= 0.9 and s["precision"] >= 0.9, s
    assert seg.graph is not None and len(seg.graph.rooms) > 0
    assert len(seg.doors) >= 1


def test_baselines_label_free_space_only():
    m = _plan_map(1_000_001)
    for method in ("distance", "morphological", "voronoi"):
        seg = segment(m.grid, m.resolution, method, load_settings(), progress=False)
        assert (seg.labels[m.grid != FREE] == 0).all() and (seg.labels[m.grid == FREE] > 0).all()
        assert segmentation_score(m.rooms, seg.labels, m.resolution)["recall"] >= 0.8


def test_unknown_method_and_empty_map_are_errors():
    m = _plan_map(1_000_001)
    with pytest.raises(BoxMapError, match="method"):
        segment(m.grid, m.resolution, "graph-cut")
    with pytest.raises(BoxMapError, match="free space"):
        segment(np.full((50, 50), OCCUPIED, np.uint8), RES, "distance")


def test_network_grid_keeps_walls_and_size():
    free = np.zeros((70, 100), bool)
    free[5:65, 5:48] = True
    free[5:65, 50:95] = True  # a 2-px wall between two rooms at 0.05 m/px
    g = network_grid(free, RES, 0.14)
    assert g.shape == (25, 36)  # ceil(70 * 0.05 / 0.14), ceil(100 * 0.05 / 0.14)
    assert (g[5:20, 17] == OCCUPIED).all() or (g[5:20, 18] == OCCUPIED).all()  # the thin wall survives
    assert (g == FREE).sum() > 0.7 * free.sum() * (RES / 0.14) ** 2


def test_tiles_cover_the_free_space():
    g = np.zeros((100, 200), np.uint8)
    g[10:90, 10:190] = FREE
    centres = tile_centres(g, 32)
    assert all(g[r, c] == FREE for r, c in centres)
    rr, cc = np.nonzero(g == FREE)
    d = np.min([np.maximum(abs(rr - r), abs(cc - c)) for r, c in centres], axis=0)
    assert d.max() <= 32  # every free cell within a stride of a crop centre


def _corridor_and_room():
    """A corridor 40 px wide cut by seeds into two halves, and a room off it through a 16-px door."""
    free = np.zeros((120, 200), bool)
    free[10:50, 10:190] = True  # corridor
    free[60:110, 60:140] = True  # room
    free[50:60, 92:108] = True  # door
    seeds = np.zeros(free.shape, np.int32)
    seeds[20:40, 20:40], seeds[20:40, 160:180], seeds[80:90, 90:110] = 1, 2, 3
    return free, seeds


def test_growth_stays_in_free_space_and_reaches_it_all():
    free, seeds = _corridor_and_room()
    lab = grow(seeds, free)
    assert (lab[~free] == 0).all() and (lab[free] > 0).all()
    assert set(np.unique(lab[free])) == {1, 2, 3}


def test_merge_joins_a_cut_corridor_not_a_room_behind_a_door():
    free, seeds = _corridor_and_room()
    lab = merge_open(grow(seeds, free), free, 0.8)
    assert lab[30, 30] == lab[30, 170]  # the two halves of the corridor: one room
    assert lab[85, 100] != lab[30, 100]  # the room behind the door stays apart


def test_relabel_numbers_rows_first():
    lab = np.array([[0, 7, 7], [3, 3, 0]])
    assert relabel(lab).tolist() == [[0, 1, 1], [2, 2, 0]]


def test_graph_record_in_metres():
    m = _plan_map(1_000_002)
    seg = segment(m.grid, m.resolution, "distance", load_settings(), progress=False)
    rec = graph_record(seg.labels, seg.doors, m.spec, {"method": "distance"})
    x0, y0, x1, y1 = m.spec.extent
    assert len(rec["rooms"]) == seg.labels.max()
    for r in rec["rooms"]:
        bx = r["bbox"]
        assert x0 <= bx[0] < bx[2] <= x1 + 1e-9 and y0 <= bx[1] < bx[3] <= y1 + 1e-9
        assert r["boxes"] and r["area_m2"] > 0
    ids = {r["id"] for r in rec["rooms"]}
    assert all(set(d["rooms"]) <= ids and d["rooms"][0] != d["rooms"][1] for d in rec["doors"])
    assert all(set(a["rooms"]) <= ids for a in rec["adjacency"])


def test_overlay_and_panels_figures_are_written(tmp_path):
    m = _plan_map(1_000_002)
    seg = segment(m.grid, m.resolution, "distance", load_settings(), progress=False)
    rec = graph_record(seg.labels, seg.doors, m.spec, {})
    one = overlay_figure(m.grid, seg.labels, m.spec, rec["doors"], "plan", tmp_path / "o.png")
    two = panels_figure([(m.grid, seg.labels, m.spec, rec["doors"], "a")] * 3, tmp_path / "p.png", "plans")
    for p in (one, two):
        img = cv2.imread(str(p))
        assert img is not None and img.std() > 10  # drawn, not blank


def test_voronoi_cuts_at_a_doorway_not_along_an_even_corridor():
    from boxmap.segmentation.baselines import voronoi_labels

    free = np.zeros((120, 220), bool)  # two 4 x 4.5 m rooms (0.05 m/px) joined by a 0.9 m doorway
    free[10:110, 10:100] = free[10:110, 120:210] = True
    free[50:68, 100:120] = True
    two = voronoi_labels(free, RES)
    assert len(np.unique(two[free])) == 2 and two[60, 50] != two[60, 170] and (two[~free] == 0).all()
    corridor = np.zeros((40, 400), bool)  # a 1.2 m x 19 m corridor of even width stays one room
    corridor[10:34, 5:395] = True
    assert len(np.unique(voronoi_labels(corridor, RES)[corridor])) == 1
