"""A training stream resumed after the last sample a worker delivered continues exactly where it stood."""

from itertools import islice

import numpy as np
from torch.utils.data import DataLoader

from boxmap.data.stream import ExplorationCrops, collate
from boxmap.world.plans import PlanSource


def stream():
    return ExplorationCrops(PlanSource(n_plans=3, seed_start=10, n_rooms=3), explore={"max_updates": 3},
                            augment=True, seed=5)


def test_resume_after_any_sample_continues_the_same_samples():
    full = list(islice(iter(stream()), 14))  # more than one pass over the 3 plans
    ids = [s["sample_id"] for s in full]
    assert len(set(ids)) == len(ids) and ids == sorted(ids) and ids[-1][0] == 1  # (epoch, plan, start, i)
    for cut in (1, 4, len(full) - 5):
        ds = stream()
        ds.resume_after({0: ids[cut - 1]})
        rest = list(islice(iter(ds), len(full) - cut))
        assert [s["sample_id"] for s in rest] == ids[cut:]
        for a, b in zip(full[cut:], rest, strict=True):  # augmentation draws included
            np.testing.assert_array_equal(a["input"], b["input"])
            np.testing.assert_array_equal(a["room_boxes"], b["room_boxes"])


def test_two_workers_resume_with_the_next_worker_first():
    def loader(ds):
        return DataLoader(ds, batch_size=2, num_workers=2, collate_fn=collate, multiprocessing_context="fork")

    batches = [b["sample_id"].tolist() for b in islice(iter(loader(stream())), 5)]
    assert {i[1] % 2 for i in batches[0]} == {0} and {i[1] % 2 for i in batches[1]} == {1}
    cut = 3  # worker 0 delivered batches 0 and 2, worker 1 batch 1: worker 1 is next
    last = {0: tuple(batches[2][-1]), 1: tuple(batches[1][-1])}
    ds = stream()
    ds.resume_after(last, rotate=cut % 2)
    assert [b["sample_id"].tolist() for b in islice(iter(loader(ds)), 2)] == batches[cut:]
