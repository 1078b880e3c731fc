"""Every reader, fed damaged input (:mod:`.inputs`), raises only :class:`~boxmap.errors.BoxMapError` naming
the input, never another exception. Fast: a few hundred inputs per reader; slow: 10,000 per reader."""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from boxmap.data.shard_manifest import parse_manifest
from boxmap.data.shards import decode_shard, load_arrays
from boxmap.errors import BoxMapError
from boxmap.model.weights import load_net
from boxmap.world.formats import houseexpo, houseganpp, ipa_map, loads_plan, native, r2v, read_map, rplan_png

from . import inputs

NAME = "fuzzed-input"
"""What every fuzzed input is called: each error message must name it."""


def _weights(b: bytes):
    return load_net(NAME + ".pt", data=b)


def _shard_file(b: bytes):
    return decode_shard(load_arrays(NAME + ".npz", data=b), 4.0, NAME + ".npz")


SCRATCH = Path(tempfile.mkdtemp(prefix="boxmap-fuzz-"))
"""Where the map readers' fuzzed files are written (they read a YAML and the image it names)."""
atexit.register(shutil.rmtree, SCRATCH, ignore_errors=True)


def _ros_map(pair):
    yaml_bytes, image = pair
    (SCRATCH / "m.pgm").write_bytes(image)
    (SCRATCH / f"{NAME}.yaml").write_bytes(yaml_bytes)
    return read_map(SCRATCH / f"{NAME}.yaml")


def _bare_map(image: bytes):
    (SCRATCH / f"{NAME}.pgm").write_bytes(image)
    return read_map(SCRATCH / f"{NAME}.pgm", resolution=0.05)


def _ipa(pair):
    gt, image = pair
    (SCRATCH / f"{NAME}_gt_segmentation.png").write_bytes(gt)
    (SCRATCH / f"{NAME}.png").write_bytes(image)
    return ipa_map(SCRATCH / f"{NAME}_gt_segmentation.png")


def _map_inputs():
    valid_yaml, valid_pgm = inputs.dump_yaml(inputs.ros_yaml()), inputs.pgm_bytes(inputs.map_grid())
    yaml_damage = st.one_of(inputs.byte_damage(valid_yaml), inputs.tree_damage(inputs.ros_yaml()).map(
        inputs.dump_yaml))
    return st.one_of(st.tuples(yaml_damage, st.just(valid_pgm)),
                     st.tuples(st.just(valid_yaml), inputs.gray_damage(inputs.map_grid(), ".pgm")))


def _ipa_inputs():
    gt = inputs.map_grid().copy()
    gt[gt == 205] = 0
    gt[gt == 254] = 255
    valid = inputs.png_bytes(gt)
    return st.one_of(st.tuples(inputs.gray_damage(gt, ".png"), st.just(valid)),
                     st.tuples(st.just(valid), inputs.gray_damage(gt, ".png")))


READERS = {
    "native": (lambda: inputs.json_damage(inputs.native_dict()), lambda b: native.loads(b, NAME + ".json")),
    "houseexpo": (lambda: inputs.json_damage(inputs.houseexpo_dict()),  # same code on a small raster: cheaper
                  lambda b: houseexpo.loads(b, NAME + ".json", resolution=0.2, max_pixels=2e4)),
    "houseganpp": (lambda: inputs.json_damage(inputs.houseganpp_dict()),
                   lambda b: houseganpp.loads(b, NAME + ".json")),
    "r2v": (lambda: inputs.text_damage(inputs.R2V_TEXT), lambda b: r2v.loads(b, NAME + ".txt")),
    "rplan-png": (lambda: inputs.image_damage(inputs.rplan_image()),
                  lambda b: rplan_png.loads(b, NAME + ".png")),
    "read_plan": (  # format detection by extension and content, then the reader
        lambda: st.tuples(st.sampled_from([".json", ".png", ".txt", ".xyz", ""]), st.one_of(
            inputs.json_damage(inputs.native_dict()), inputs.json_damage(inputs.houseganpp_dict()),
            inputs.byte_damage(inputs.R2V_TEXT.encode()))),
        lambda a: loads_plan(a[1], NAME + a[0])),
    "shard-arrays": (lambda: inputs.arrays_damage(inputs.shard_arrays()),
                     lambda a: decode_shard(a, 4.0, NAME + ".npz")),
    "shard-file": (lambda: st.one_of(inputs.byte_damage(inputs.npz_bytes(inputs.shard_arrays())),
                                     inputs.arrays_damage(inputs.shard_arrays()).map(inputs.npz_bytes)),
                   _shard_file),
    "shard-manifest": (lambda: inputs.json_damage(inputs.manifest_dict()),
                       lambda b: parse_manifest(b, NAME + ".json")),
    "weights": (lambda: st.one_of(inputs.byte_damage(inputs.torch_bytes(inputs.weights_blob())),
                                  inputs.blob_damage(inputs.weights_blob()).map(inputs.torch_bytes)),
                _weights),
    "ros-map": (_map_inputs, _ros_map),
    "map-image": (lambda: inputs.gray_damage(inputs.map_grid(), ".pgm"), _bare_map),
    "ipa": (_ipa_inputs, _ipa),
}
"""Reader name -> (strategy of damaged inputs, the reader on one input)."""

FAST_EXAMPLES = {"houseexpo": 40, "rplan-png": 60, "weights": 60, "ros-map": 60}
"""Fast-test examples of the slower readers (the others: :data:`FAST_DEFAULT`)."""
FAST_DEFAULT = 100
SLOW_EXAMPLES = int(os.environ.get("BOXMAP_FUZZ_EXAMPLES", "10000"))
"""Inputs per reader of the slow tests (the issue's target: 10,000)."""


def check_reader(name: str, data) -> None:
    """The reader either succeeds or raises a BoxMapError whose message names the input."""
    try:
        READERS[name][1](data)
    except BoxMapError as e:  # a map YAML's error may name the image it points to
        assert NAME in str(e) or str(SCRATCH) in str(e), f"{type(e).__name__} does not name the input: {e}"


DEEP, HUGE_NUMBER = b"[" * 1200, b'{"verts": ' + b"9" * 5000 + b"}"
"""Always tried besides the drawn inputs: nesting past the recursion limit, a number of 5000 digits."""
EXAMPLES = {
    **{k: [DEEP, HUGE_NUMBER] for k in ("native", "houseexpo", "houseganpp", "shard-manifest")},
    "read_plan": [(".json", DEEP), (".json", HUGE_NUMBER)],
    "ros-map": [(DEEP, inputs.pgm_bytes(inputs.map_grid())),
                (b"resolution: " + b"9" * 5000, inputs.pgm_bytes(inputs.map_grid()))],
}


def fuzz(name: str, n: int) -> int:
    """Run ``n`` damaged inputs (and :data:`EXAMPLES`) through reader ``name``; return how many ran."""
    count = [0]

    @settings(max_examples=n, deadline=None, database=None, derandomize=True,
              suppress_health_check=list(HealthCheck))
    @given(data=READERS[name][0]())
    def run(data):
        count[0] += 1
        check_reader(name, data)

    for ex in EXAMPLES.get(name, []):
        run = example(data=ex)(run)
    run()
    return count[0]


@pytest.mark.parametrize("name", sorted(READERS))
def test_reader_raises_only_boxmap_errors(name):
    n = FAST_EXAMPLES.get(name, FAST_DEFAULT)
    assert fuzz(name, n) >= n


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(READERS))
def test_reader_raises_only_boxmap_errors_10k(name):
    ran = fuzz(name, SLOW_EXAMPLES)
    print(f"fuzz {name}: {ran} inputs, 0 tracebacks")
    assert ran >= SLOW_EXAMPLES


@pytest.mark.parametrize("name", ["native", "houseexpo", "houseganpp", "r2v", "rplan-png", "weights",
                                  "ros-map", "map-image", "ipa"])
def test_valid_inputs_are_read(name):
    """The undamaged inputs read (so the damage starts from files the readers accept)."""
    valid = {
        "native": lambda: inputs.dump_json(inputs.native_dict()),
        "houseexpo": lambda: inputs.dump_json(inputs.houseexpo_dict()),
        "houseganpp": lambda: inputs.dump_json(inputs.houseganpp_dict()),
        "r2v": lambda: inputs.R2V_TEXT.encode(),
        "rplan-png": lambda: inputs.png_bytes(inputs.rplan_image()),
        "weights": lambda: inputs.torch_bytes(inputs.weights_blob()),
        "ros-map": lambda: (inputs.dump_yaml(inputs.ros_yaml()), inputs.pgm_bytes(inputs.map_grid())),
        "map-image": lambda: inputs.pgm_bytes(inputs.map_grid()),
        "ipa": lambda: (inputs.png_bytes(inputs.map_grid()),) * 2,
    }[name]()
    READERS[name][1](valid)
