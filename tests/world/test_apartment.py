"""The apartment generator: valid, deterministic plans whose rooms are smaller than the homes', with
closet- and toilet-sized rooms among them (what the R2V apartments hold and the homes lack)."""

import numpy as np

from boxmap.world.apartment import random_apartment
from boxmap.world.generate import generate
from boxmap.world.plans import GENERATORS, load_plans


def _areas(plans):
    return np.array([sum(b.area for b in r.boxes) for p in plans for r in p.rooms])


def test_apartments_are_valid_and_deterministic():
    a, b = random_apartment(7, 8), random_apartment(7, 8)
    assert a == b and a.name == "apt-7-8" and len(a.rooms) == 8
    a.validate()
    assert random_apartment(8, 8) != a


def test_apartment_rooms_are_small_where_home_rooms_are_not():
    seeds = range(40)
    apt = _areas(random_apartment(s, 6 + s % 5) for s in seeds)
    home = _areas(generate(s, 6 + s % 5) for s in seeds)
    assert np.median(apt) < 0.5 * np.median(home)
    assert (apt < 4.0).mean() > 0.3 and (home < 4.0).mean() < 0.05
    assert (apt < 2.0).mean() > 0.05  # closets and toilets


def test_apartment_is_a_named_generator_of_the_splits():
    assert GENERATORS["apartment"] is random_apartment
    plans = load_plans(None, 2, n_rooms=6, split="val", generator="apartment")
    assert [plan.name.split("-")[0] for _, plan in plans] == ["apt", "apt"]
