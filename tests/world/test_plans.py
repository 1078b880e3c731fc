"""Plan folders: subfolders are read, names stay unique, and the train / val / test parts are disjoint and
stable."""

from pathlib import Path

import pytest

from boxmap.errors import BoxMapError
from boxmap.world.formats import write_plan
from boxmap.world.generate import generate
from boxmap.world.plans import (
    FOLDER_SPLITS,
    SPLITS,
    MixedSource,
    PlanSource,
    folder_split,
    load_plans,
    plan_files,
)


@pytest.fixture
def nested(tmp_path):
    """40 plans, all named 0001.json, each in its own subfolder (as R2V stores its plans)."""
    for k in range(40):
        (tmp_path / f"d{k:02d}").mkdir()
        write_plan(generate(k, 3), tmp_path / f"d{k:02d}" / "0001.json")
    return tmp_path


def test_subfolders_are_read_and_named_by_their_path(nested):
    files = plan_files(nested)
    assert len(files) == 40
    names = [name for name, _ in load_plans(str(nested), 5)]
    assert names == [f"d{k:02d}-0001" for k in range(5)]
    assert PlanSource(folder=str(nested)).name(3) == "d03-0001"


def test_folder_parts_are_disjoint_cover_everything_and_follow_the_file(nested):
    parts = {s: set(plan_files(nested, s)) for s in FOLDER_SPLITS}
    assert sum(map(len, parts.values())) == 40 and set().union(*parts.values()) == set(plan_files(nested))
    assert all(parts.values())  # 40 files: each part gets some
    # a file's part depends on its own relative path, not on which other files exist
    first_val = plan_files(nested, "val")[0]
    assert folder_split(first_val.relative_to(nested)) == "val"
    train, val = (PlanSource(folder=str(nested), split=s).files for s in ("train", "val"))
    assert set(train) == parts["train"] and not set(train) & set(val)  # training and validation apart
    for f in plan_files(nested, "train")[:5]:
        f.unlink()
    assert plan_files(nested, "val") == sorted(parts["val"])


def test_an_empty_part_and_a_bad_split_are_named(tmp_path):
    f = tmp_path / "only.json"
    write_plan(generate(0, 3), f)
    part = folder_split(Path("only.json"))
    other = next(s for s in FOLDER_SPLITS if s != part)
    with pytest.raises(BoxMapError, match=f"in its {other} part"):
        load_plans(str(tmp_path), None, plans_split=other)
    with pytest.raises(BoxMapError, match="must be all or one of"):
        plan_files(tmp_path, "validation")


def test_a_mix_takes_its_sources_in_turn(nested):
    gen = PlanSource(n_plans=5, seed_start=SPLITS["train"][0], n_rooms=3)
    real = PlanSource(folder=str(nested), split="train")
    mix = MixedSource(gen, real)
    assert len(mix) == 2 * max(len(gen), len(real))
    assert [mix.name(k) for k in range(4)] == [gen.name(0), real.name(0), gen.name(1), real.name(1)]
    assert mix.name(2 * len(gen)) == gen.name(0)  # the shorter source goes around again
    assert mix.get(1) == real.get(0)


def test_office_plans_are_a_generator_of_their_own():
    """``generator="office"`` draws offices from the same disjoint seed ranges; every one is a valid plan
    of many rooms, with its dimensions drawn from the seed; an unknown generator is named."""
    office = PlanSource(n_plans=6, seed_start=SPLITS["val"][0], n_rooms=(8, 30), generator="office")
    plans = [office.get(k) for k in range(len(office))]
    for k, p in enumerate(plans):
        p.validate()
        assert office.name(k).startswith("office-") and len(p.rooms) >= 8
        assert any(r.category == "corridor" for r in p.rooms)
    assert plans[0] == office.get(0)  # deterministic by seed
    corridor_widths = {round(min(r.bbox.width, r.bbox.height), 2) for p in plans for r in p.rooms
                       if r.category == "corridor"}
    assert len(corridor_widths) > 1  # the dimensions vary from plan to plan
    home = PlanSource(n_plans=1, seed_start=SPLITS["val"][0], n_rooms=5)
    assert home.name(0).startswith("gen-")
    names = [n for n, _ in load_plans(None, 2, 20, split="val", generator="office")]
    assert names == [f"office-{SPLITS['val'][0] + k}-20" for k in range(2)]
    with pytest.raises(BoxMapError, match="eval.generator must be one of"):
        load_plans(None, 2, 20, split="val", generator="castle")
    with pytest.raises(BoxMapError, match="generator must be one of"):
        PlanSource(n_plans=1, generator="castle")
