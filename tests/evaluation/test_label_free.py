"""The reference boxes of python -m boxmap.evaluation.label_free: the ground truth explains its TSDF."""

import torch

from boxmap.evaluation.label_free import reference_outputs
from boxmap.objectives.losses import LOSS_TERMS, BoxMapCriterion
from boxmap.world.floorplan import Box, Door, Floorplan, Room
from boxmap.world.grid import GridSpec
from boxmap.world.raster import rasterize

RES, N = 0.14, 64


def _b(u0, v0, u1, v1):
    return Box(u0 * RES, v0 * RES, u1 * RES, v1 * RES)


def test_ground_truth_boxes_explain_the_tsdf_and_one_box_covers_the_free_space():
    plan = Floorplan((Room((_b(4, 4, 30, 40),)), Room((_b(32, 4, 60, 40),))),
                     (Door(_b(28, 10, 34, 16), (0, 1)),))
    r = rasterize(plan, GridSpec((N, N), RES, (0.0, 0.0)))
    tsdf = torch.from_numpy(r.tsdf(4.0))
    batch = {"input": torch.zeros(1, 2, N, N), "tsdf": tsdf[None],
             "targets": [{"room_boxes": torch.from_numpy(r.room_boxes / N).float(),
                          "door_boxes": torch.from_numpy(r.door_boxes / N).float()}]}
    outs = reference_outputs(batch, m=6)
    crit = BoxMapCriterion("paper", dict.fromkeys(LOSS_TERMS, 1.0), log_all=False)
    target = [{"tsdf": tsdf, "input": batch["input"][0]}]
    gt = crit(outs["ground-truth rooms and doors"], target)
    one = crit(outs["one box over the free space"], target)
    assert float(gt["loss/l2"]) < 0.2 * float(one["loss/l2"])  # the interior wall is what one box misses
    assert torch.allclose(outs["one box over the free space"]["pred_boxes"][0, 0],
                          torch.tensor([4 / N, 4 / N, 60 / N, 40 / N]))
    assert float(gt["loss/gate"]) > float(one["loss/gate"])  # two open gates against one


def test_help_explains_the_command(capsys):
    import pytest

    from boxmap.evaluation.label_free import main

    with pytest.raises(SystemExit) as e:
        main(["--help"])
    assert e.value.code == 0 and "one box over the free space" in capsys.readouterr().out
