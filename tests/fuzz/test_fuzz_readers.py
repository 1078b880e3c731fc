"""Every reader, fed damaged input (:mod:`.inputs`), raises only :class:`~boxmap.errors.BoxMapError` naming
the input, never another exception. Fast: a few hundred inputs per reader; slow: 10,000 per reader."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from boxmap.data.shards import decode_shard, load_arrays, parse_manifest
from boxmap.errors import BoxMapError
from boxmap.model.weights import load_net
from boxmap.world.formats import houseexpo, houseganpp, loads_plan, native, r2v, rplan_png

from . import inputs

NAME = "fuzzed-input"
"""What every fuzzed input is called: each error message must name it."""


def _weights(b: bytes):
    return load_net(NAME + ".pt", data=b)


def _shard_file(b: bytes):
    return decode_shard(load_arrays(NAME + ".npz", data=b), 4.0, NAME + ".npz")


READERS = {
    "native": (lambda: inputs.json_damage(inputs.native_dict()), lambda b: native.loads(b, NAME + ".json")),
    "houseexpo": (lambda: inputs.json_damage(inputs.houseexpo_dict()),  # a coarse raster: same code, cheaper
                  lambda b: houseexpo.loads(b, NAME + ".json", resolution=0.2)),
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
}
"""Reader name -> (strategy of damaged inputs, the reader on one input)."""

FAST_EXAMPLES = {"houseexpo": 60, "rplan-png": 80, "weights": 80}
"""Fast-test examples of the slower readers (the others: :data:`FAST_DEFAULT`)."""
FAST_DEFAULT = 150
SLOW_EXAMPLES = 10_000


def check_reader(name: str, data) -> None:
    """The reader either succeeds or raises a BoxMapError whose message names the input."""
    try:
        READERS[name][1](data)
    except BoxMapError as e:
        assert NAME in str(e), f"{type(e).__name__} does not name the input: {e}"


def fuzz(name: str, n: int) -> int:
    """Run ``n`` damaged inputs through reader ``name``; return how many ran."""
    count = [0]

    @settings(max_examples=n, deadline=None, database=None, derandomize=True,
              suppress_health_check=list(HealthCheck))
    @given(data=READERS[name][0]())
    def run(data):
        count[0] += 1
        check_reader(name, data)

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


@pytest.mark.parametrize("name", ["native", "houseexpo", "houseganpp", "r2v", "rplan-png", "weights"])
def test_valid_inputs_are_read(name):
    """The undamaged inputs read (so the damage starts from files the readers accept)."""
    valid = {
        "native": lambda: inputs.dump_json(inputs.native_dict()),
        "houseexpo": lambda: inputs.dump_json(inputs.houseexpo_dict()),
        "houseganpp": lambda: inputs.dump_json(inputs.houseganpp_dict()),
        "r2v": lambda: inputs.R2V_TEXT.encode(),
        "rplan-png": lambda: inputs.png_bytes(inputs.rplan_image()),
        "weights": lambda: inputs.torch_bytes(inputs.weights_blob()),
    }[name]()
    READERS[name][1](valid)
