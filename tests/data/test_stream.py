import numpy as np
import pytest
import torch
from torch.utils.data import DataLoader

from boxmap.data.augment import random_dihedral, transform_boxes, transform_image
from boxmap.data.stream import ExplorationCrops, collate
from boxmap.world.plans import SPLITS, PlanSource


def small_stream(**kw):
    return ExplorationCrops(PlanSource(n_plans=4, seed_start=10, n_rooms=4), explore={"max_updates": 4}, **kw)


def key(s):
    return (int(s["plan_id"]), tuple(np.asarray(s["pose"]).tolist()), float(np.asarray(s["input"]).sum()))


def test_sample_contents():
    s = next(iter(small_stream(length=1)))
    assert s["input"].shape == (2, 128, 128) and s["tsdf"].shape == (128, 128)
    assert set(np.unique(s["input"])) <= {-1.0, 0.0, 1.0}
    assert (s["input"][0] == 0).all()  # before the first scan nothing is known
    assert (s["input"][1] != 0).any()
    assert s["tsdf"].min() >= -1 and s["tsdf"].max() <= 1
    rb = s["room_boxes"]
    assert rb.ndim == 2 and rb.shape[1] == 4 and len(rb) >= 1
    assert (rb >= 0).all() and (rb <= 1).all() and (rb[:, 2] > rb[:, 0]).all()
    assert s["room_ids"].shape == (len(rb),)
    assert set(s["door_rooms"].ravel().tolist()) <= set(s["room_ids"].tolist())
    # the robot stands in free space: crop centre of the ground-truth TSDF is positive
    assert s["tsdf"][64, 64] > 0


def test_fixed_length_and_reproducible():
    a = [key(s) for s in small_stream(length=6)]
    b = [key(s) for s in small_stream(length=6)]
    assert len(a) == 6 and a == b


def _as_is(x):
    return x


def test_workers_share_no_sample_and_cover_the_single_process_pass():
    single = sorted(key(s) for s in small_stream(epochs=1))
    loader = DataLoader(small_stream(epochs=1), batch_size=None, num_workers=2, collate_fn=_as_is)
    multi = [key(s) for s in loader]
    assert len(multi) == len(set(multi))  # no duplicates across workers
    assert sorted(multi) == single


def test_splits_are_disjoint():
    ranges = sorted(SPLITS.values())
    assert all(a[1] <= b[0] for a, b in zip(ranges, ranges[1:], strict=False))


def box_mask(boxes, size=32):
    m = np.zeros((size, size), bool)
    for x0, y0, x1, y1 in boxes:
        m[int(round(y0 * size)) : int(round(y1 * size)), int(round(x0 * size)) : int(round(x1 * size))] = True
    return m


@pytest.mark.parametrize("t,fx,fy", [(t, fx, fy) for t in (0, 1) for fx in (0, 1) for fy in (0, 1)])
def test_dihedral_moves_boxes_with_pixels(t, fx, fy):
    boxes = np.array([[0.125, 0.25, 0.5, 0.375], [0.5, 0.0, 0.75, 1.0]], np.float32)
    img = box_mask(boxes)
    np.testing.assert_array_equal(
        box_mask(transform_boxes(boxes, t, fx, fy)), transform_image(img, t, fx, fy)
    )


def test_random_dihedral_keeps_sample_consistent():
    s = next(iter(small_stream(length=1)))
    out = random_dihedral(s, np.random.default_rng(3))
    assert out["input"].shape == s["input"].shape
    assert np.isclose(out["tsdf"].sum(), s["tsdf"].sum())


def test_collate():
    batch = collate(list(small_stream(length=3)))
    assert batch["input"].shape == (3, 2, 128, 128) and batch["input"].dtype == torch.float32
    assert len(batch["targets"]) == 3 and batch["targets"][0]["room_boxes"].shape[1] == 4


def test_an_unreadable_plan_file_is_skipped_with_a_warning(tmp_path):
    from boxmap.world.formats import write_plan
    from boxmap.world.generate import generate

    write_plan(generate(3, 3), tmp_path / "a.json")
    (tmp_path / "b.json").write_text("{not json")
    write_plan(generate(4, 3), tmp_path / "c.json")
    ds = ExplorationCrops(PlanSource(folder=str(tmp_path)), explore={"max_updates": 2}, epochs=1)
    with pytest.warns(UserWarning, match=r"skipping plan 1: .*b\.json"):
        samples = list(ds)
    assert {int(s["plan_id"]) for s in samples} == {0, 2}


def test_offices_mixed_into_the_training_stream_only():
    """``mix_generated`` interleaves office plans with the training homes; validation stays homes; a
    generator the registry lacks fails when the module is built, naming the key."""
    from boxmap.data.datamodule import BoxMapDataModule
    from boxmap.errors import BoxMapError

    dm = BoxMapDataModule(n_rooms=(3, 4), mix_generated={"generator": "office", "n_rooms": [8, 12]},
                          train={"n_plans": 3}, val={"n_plans": 2, "length": 4})
    train, val = dm.dataset("train").source, dm.dataset("val").source
    names = [train.name(k) for k in range(4)]
    assert names[0].startswith("gen-") and names[1].startswith("office-") and names[2].startswith("gen-")
    assert len(train.get(1).rooms) >= 8
    assert all(val.name(k).startswith("gen-") for k in range(len(val)))
    with pytest.raises(BoxMapError, match="data.mix_generated.generator"):
        BoxMapDataModule(mix_generated={"generator": "castle"})
    with pytest.raises(BoxMapError, match=r"unknown data.mix_generated keys \['rooms'\]"):
        BoxMapDataModule(mix_generated={"generator": "office", "rooms": 5})
