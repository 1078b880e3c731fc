"""ShardDataset: exact round trip of ExplorationCrops samples, worker sharding, damage detection."""

import json
import shutil

import numpy as np
import pytest
import torch
from torch.utils.data import DataLoader

from boxmap.data.datamodule import BoxMapDataModule
from boxmap.data.shard_manifest import MANIFEST
from boxmap.data.shards import ShardDataset
from boxmap.data.stream import ExplorationCrops, collate
from boxmap.errors import FormatError
from boxmap.world.plans import SPLITS, PlanSource
from data_pipeline import build

TINY = ["--split", "val", "--plans", "2", "--rooms", "3", "3", "--max-updates", "3", "--no-progress"]


@pytest.fixture(scope="module")
def folders(tmp_path_factory):
    """Two builds of the same samples: 4 per shard (several files) and all in one file."""
    root = tmp_path_factory.mktemp("shards")
    assert build.main([*TINY, "--shard-size", "4", "--out", str(root / "many")]) == 0
    assert build.main([*TINY, "--shard-size", "1000", "--out", str(root / "one")]) == 0
    return root / "many", root / "one"


def key(s):
    return int(s["plan_id"]), tuple(s["pose"].tolist()), float(s["input"].sum())


def test_round_trip_is_exact(folders):
    manifest = json.loads((folders[0] / MANIFEST).read_text())
    assert manifest["stream"]["seed"] == 0
    assert manifest["stream"]["labels"] == {"min_observed": 0.05, "min_observed_door": 0.25}
    stream = ExplorationCrops(PlanSource(n_plans=2, seed_start=SPLITS["val"][0], n_rooms=(3, 3)),
                              gamma_px=4.0, seed=0, explore={"max_updates": 3}, epochs=1,
                              labels=manifest["stream"]["labels"])
    ref = list(stream)
    for folder in folders:
        got = list(ShardDataset(folder, split="val"))
        assert len(got) == len(ref) > 0
        for a, b in zip(ref, got, strict=True):
            assert a.keys() - {"sample_id"} == b.keys()  # the stream's position: not stored in shards
            assert type(b["plan_id"]) is int and a["plan_id"] == b["plan_id"]
            for k in b:
                if k == "plan_id":
                    continue
                assert b[k].dtype == a[k].dtype and b[k].shape == a[k].shape, k
                if k == "tsdf":
                    np.testing.assert_allclose(b[k], a[k], rtol=0, atol=1e-6)
                else:
                    np.testing.assert_array_equal(b[k], a[k], err_msg=k)
    batch = collate(got[:3])
    assert batch["input"].shape == (3, 2, 128, 128) and batch["input"].dtype == torch.float32


@pytest.mark.parametrize("which", [0, 1], ids=["by-file", "by-sample"])
def test_two_workers_share_nothing_and_cover_all(folders, which):
    folder = folders[which]
    single = sorted(key(s) for s in ShardDataset(folder))
    loader = DataLoader(ShardDataset(folder, shuffle=True), batch_size=None, num_workers=2)
    multi = [key(s) for s in loader]
    assert len(multi) == len(set(multi)) == len(single)
    assert sorted(multi) == single


def test_length_shuffle_augment(folders):
    n = len(ShardDataset(folders[0]))
    assert len(list(ShardDataset(folders[0], length=3))) == 3
    assert len(list(ShardDataset(folders[0], length=n + 2))) == n + 2  # goes around again
    a = [key(s) for s in ShardDataset(folders[0], shuffle=True, seed=1)]
    b = [key(s) for s in ShardDataset(folders[0], shuffle=True, seed=1)]
    assert a == b and sorted(a) == sorted(key(s) for s in ShardDataset(folders[0]))
    s = next(iter(ShardDataset(folders[0], augment=True, gamma_px=2.0)))
    assert s["input"].shape == (2, 128, 128) and s["tsdf"].min() >= -1 and s["tsdf"].max() <= 1


def test_split_mismatch_warns(folders):
    with pytest.warns(UserWarning, match="split 'val' used as split 'train'"):
        ShardDataset(folders[0], split="train")


def corrupt(src, dst, name="shard-00001.npz"):
    shutil.copytree(src, dst)
    f = dst / name
    raw = bytearray(f.read_bytes())
    for i in range(200, 208):  # inside the compressed input array (the first member)
        raw[i] ^= 0xFF
    f.write_bytes(bytes(raw))
    return f


def test_corrupt_shard_is_named_and_skipped_or_a_format_error_when_strict(folders, tmp_path):
    whole = ShardDataset(folders[0])
    bad = corrupt(folders[0], tmp_path / "bad")
    with pytest.warns(UserWarning, match="shard-00001.npz: sha256 checksum mismatch.*skipped"):
        ds = ShardDataset(bad.parent)
    assert ds.files == [f for f in (bad.parent / w.name for w in whole.files) if f != bad]
    assert len(list(ds)) == whole.n_samples - whole.counts[1]
    with pytest.raises(FormatError, match="shard-00001.npz.*sha256"):
        ShardDataset(bad.parent, verify="strict")
    ds = ShardDataset(bad.parent, verify=False)  # damage is still caught when the file is read
    with pytest.raises(FormatError, match="shard-00001.npz"):
        list(ds)


def test_truncated_shards_are_skipped_and_none_left_is_a_format_error(folders, tmp_path):
    cut = tmp_path / "cut"
    shutil.copytree(folders[0], cut)
    files = sorted(cut.glob("shard-*.npz"))
    files[0].write_bytes(files[0].read_bytes()[:100])
    with pytest.warns(UserWarning, match=files[0].name):
        assert ShardDataset(cut).files == files[1:]
    for f in files[1:]:
        f.write_bytes(f.read_bytes()[:-10])
    with pytest.raises(FormatError, match="every shard fails its sha256"), pytest.warns(UserWarning):
        ShardDataset(cut)


def test_missing_files_are_format_errors(folders, tmp_path):
    gone = tmp_path / "gone"
    shutil.copytree(folders[0], gone)
    (gone / "shard-00000.npz").unlink()
    with pytest.raises(FormatError, match="shard-00000.npz"):
        ShardDataset(gone)
    (gone / MANIFEST).unlink()
    with pytest.raises(FormatError, match=MANIFEST):
        ShardDataset(gone)


def test_datamodule_reads_shards(folders):
    dm = BoxMapDataModule(batch_size=2, num_workers=0, shards=str(folders[0]), val={"length": 3},
                          train={"augment": True})
    val = dm.dataset("val")
    assert isinstance(val, ShardDataset) and len(list(val)) == 3
    with pytest.warns(UserWarning, match="used as split 'train'"):
        batch = next(iter(dm.train_dataloader()))
    assert batch["input"].shape == (2, 2, 128, 128) and len(batch["targets"]) == 2


def test_bench_data_smoke():
    from boxmap.benches.data import bench_data

    res = bench_data(seconds=0.2, batch=2, train_steps=1, keep=8, shard_size=4, n_rooms=(3, 3), max_updates=3)
    for k in ("stream_samples_per_s_per_worker", "shard_samples_per_s", "train_samples_per_s_small",
              "stream_over_train"):
        assert res[k] > 0


@pytest.mark.parametrize("dtype", [np.complex64, object, "U3"])
def test_arrays_that_are_not_numbers_are_named_not_cast(folders, dtype):
    import warnings

    from boxmap.data.shards import decode_shard, load_arrays

    shard = sorted(folders[0].glob("shard-*.npz"))[0]
    arrays = dict(load_arrays(shard))
    arrays["pose"] = arrays["pose"].astype(dtype)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no ComplexWarning on the way
        with pytest.raises(FormatError, match=r"\['pose'\] are not numbers"):
            decode_shard(arrays, 4.0, shard)
