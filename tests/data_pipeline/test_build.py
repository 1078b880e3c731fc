"""data_pipeline.build / stats: tiny builds (2 plans of 3 rooms, 3 map updates) into tmp_path."""

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

from boxmap import cli
from boxmap.data.shard_manifest import MANIFEST, sha256_of
from boxmap.data.shards import ShardDataset
from boxmap.world.plans import SPLITS
from data_pipeline import build, stats

TINY = ["--split", "val", "--plans", "2", "--rooms", "3", "3", "--max-updates", "3", "--shard-size", "4",
        "--no-progress"]


@pytest.fixture(scope="module")
def shards(tmp_path_factory):
    out = tmp_path_factory.mktemp("shards")
    assert build.main([*TINY, "--out", str(out), "--overwrite"]) == 0
    return out


def test_help():
    cmd = [sys.executable, "-m", "data_pipeline.build", "--help"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0 and "--split" in r.stdout and "--shard-size" in r.stdout
    r = subprocess.run([sys.executable, "-m", "data_pipeline"], capture_output=True, text=True)
    assert r.returncode == 0 and "build" in r.stdout and "stats" in r.stdout


def test_manifest_counts_match_files(shards):
    m = json.loads((shards / MANIFEST).read_text())
    files = sorted(p.name for p in shards.glob("shard-*.npz"))
    assert [s["file"] for s in m["shards"]] == files and m["counts"]["shards"] == len(files) >= 2
    n = 0
    for s in m["shards"]:
        with np.load(shards / s["file"]) as z:
            assert len(z["input"]) == s["samples"] and z["input"].dtype == np.int8
            assert z["sdf_half_px"].dtype == np.int16 and "tsdf" not in z.files  # exact encodings
        assert sha256_of(shards / s["file"]) == s["sha256"]
        n += s["samples"]
    c = m["counts"]
    assert c["samples"] == n == sum(p["samples"] for p in m["plans"])
    assert c["plans"] == 2 and c["rooms"] == 6 and c["doors"] == sum(p["doors"] for p in m["plans"])
    first = SPLITS["val"][0]
    assert m["split"] == "val" and m["seeds"]["plan_seeds"] == [first, first + 1]
    assert m["generator"]["n_rooms"] == [3, 3] and m["generator"]["explore"]["max_updates"] == 3
    assert m["generator"]["gamma_px"] == 4.0 and m["version"] and "--plans 2" in m["command"]


def test_rerun_is_refused_unless_overwrite(shards, capsys):
    assert cli.run(build.main, [*TINY, "--out", str(shards)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and "--overwrite" in err and len(err.strip().splitlines()) == 1


def test_bad_arguments_exit_2(tmp_path, capsys):
    assert cli.run(build.main, ["--plans", "0", "--out", str(tmp_path / "x")]) == 2
    assert "--plans" in capsys.readouterr().err


def test_workers_build_the_same_samples(shards, tmp_path):
    out = tmp_path / "w2"
    assert build.main([*TINY, "--out", str(out), "--workers", "2"]) == 0
    a, b = list(ShardDataset(shards)), list(ShardDataset(out))
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        for k in x:
            np.testing.assert_array_equal(x[k], y[k])


def test_stats_counts_and_json(shards, capsys):
    m = json.loads((shards / MANIFEST).read_text())
    assert stats.main([str(shards)]) == 0
    out = capsys.readouterr().out
    assert f"samples        {m['counts']['samples']}" in out and "plans          2" in out
    assert "channel 0" in out and "checksums      ok" in out
    assert stats.main([str(shards), "--json"]) == 0
    st = json.loads(capsys.readouterr().out)
    assert st["plans"] == 2 and st["samples"] == m["counts"]["samples"]
    assert st["shards"] == m["counts"]["shards"]
    assert st["rooms_per_plan"] == {"mean": 3.0, "min": 3, "max": 3}
    for c in ("channel0", "channel1"):
        assert sum(st["input_shares"][c].values()) == pytest.approx(1.0)
    assert st["input_shares"]["channel1"]["free"] > 0


def test_stats_names_a_corrupt_shard(shards, tmp_path, capsys):
    bad = tmp_path / "bad"
    shutil.copytree(shards, bad)
    f = bad / "shard-00001.npz"
    raw = bytearray(f.read_bytes())
    raw[len(raw) // 2] ^= 0xFF
    f.write_bytes(bytes(raw))
    assert cli.run(stats.main, [str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error:") and "shard-00001.npz" in err and "sha256" in err and "\n" not in err
