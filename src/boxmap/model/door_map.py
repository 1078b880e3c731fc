"""A door head that regresses door boxes directly, densely, on a finer feature map (CenterNet-style).

The paper's door head (:class:`boxmap.model.heads.DoorHead`) places each door on the shared edge of two
predicted room boxes, so a door is only as good as the two rooms' edges, and it reads the stride-16
features in which a 6-pixel doorway is a fraction of one cell. :class:`DoorMapHead` reads a finer backbone
stage (stride 8 by default: 16 x 16 cells on a 128-pixel crop) with the coarsest stage upsampled onto it
(context: which side is a room), and predicts in every cell a door-centre logit, the centre's offset
inside the cell and the door's two sides. Cells that are not the most probable of their 3 x 3
neighbourhood are suppressed in the output (the usual peak picking), so every cell above the threshold is
one door. Its loss (``door_map_*``, :func:`boxmap.objectives.door_map_loss.door_map_terms`) is the
penalty-reduced focal loss on a Gaussian centre heat map plus L1 and GIoU of the box at each door's
centre cell. Which rooms a door joins is decided afterwards from the geometry
(:func:`boxmap.model.postprocess.pair_doors_with_rooms`).

With ``stem_channels > 0`` the head also reads the input through convolutions of its own (one stride-2
convolution per halving down to its stride), so it can be trained on a frozen net whose features were
learnt for rooms (``model.train_only=[door_map_head.]``).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from boxmap.geometry.boxes import box_cxcywh_to_xyxy
from boxmap.model.backbone import conv_bn_act

__all__ = ["DoorMapHead", "door_map_stage", "HEAT_PRIOR", "SUPPRESSED"]

HEAT_PRIOR = 0.05
"""Initial door probability of a cell (the focal-loss prior: the logit bias starts at its logit)."""
SUPPRESSED = -1e4
"""Output logit of a cell that is not the peak of its 3 x 3 neighbourhood."""


def door_map_stage(backbone_channels, stride: int) -> int:
    """Index of the backbone stage at ``stride`` (one of the strides finer than the last stage's)."""
    strides = [2 ** (k + 1) for k in range(len(backbone_channels))]
    if int(stride) not in strides[:-1]:
        raise ValueError(f"door_map_stride must be one of the backbone's finer strides {strides[:-1]}, "
                         f"got {stride}")
    return strides.index(int(stride))


class DoorMapHead(nn.Module):
    """Dense door prediction on a stride-``s`` grid.

    Args:
        fine_channels, coarse_channels: channels of the stage it reads and of the backbone's last stage.
        channels: width of its two convolutions.
        side_range: ``(min, max)`` of each door side, normalised (sigmoid between them).
        negative_slope: LeakyReLU slope.
        stem_channels: width of the head's own view of the input (0: none); then ``forward`` takes the
            input ``x`` too.
        in_channels, stride: the input's channels and the head's stride (with a stem).

    ``forward(fine [B, Cf, h, w], coarse [B, Cc, h', w'])`` returns ``(raw [B, h, w], logits [B, h*w],
    boxes [B, h*w, 4])``: the centre logits before peak picking (what the loss trains), after it
    (non-peaks :data:`SUPPRESSED`, row-major cells), and each cell's box ``(x0, y0, x1, y1)`` normalised.
    """

    def __init__(
        self,
        fine_channels: int,
        coarse_channels: int,
        channels: int = 64,
        side_range: tuple[float, float] = (0.02, 0.09),
        negative_slope: float = 0.01,
        stem_channels: int = 0,
        in_channels: int = 2,
        stride: int = 8,
    ):
        super().__init__()
        self.stem = None
        if stem_channels:
            layers, c = [], in_channels
            for _ in range(max(int(stride).bit_length() - 1, 1)):
                layers.append(conv_bn_act(c, stem_channels, 2, negative_slope))
                c = stem_channels
            self.stem = nn.Sequential(*layers)
        self.body = nn.Sequential(
            conv_bn_act(fine_channels + coarse_channels + int(stem_channels), channels, 1, negative_slope),
            conv_bn_act(channels, channels, 1, negative_slope),
        )
        self.out = nn.Conv2d(channels, 5, kernel_size=1)
        nn.init.normal_(self.out.weight, std=1e-3)
        nn.init.zeros_(self.out.bias)
        with torch.no_grad():
            self.out.bias[0] = float(torch.logit(torch.tensor(HEAT_PRIOR)))
        self.side_min, self.side_max = float(side_range[0]), float(side_range[1])

    def forward(self, fine: Tensor, coarse: Tensor, x: Tensor | None = None) -> tuple[Tensor, Tensor, Tensor]:
        b, _, h, w = fine.shape
        up = F.interpolate(coarse, size=(h, w), mode="nearest")
        parts = [fine, up]
        if self.stem is not None:
            parts.append(self.stem(x))
        o = self.out(self.body(torch.cat(parts, dim=1)))
        raw = o[:, 0]
        peak = F.max_pool2d(raw.unsqueeze(1), 3, stride=1, padding=1).squeeze(1) == raw
        logits = torch.where(peak, raw, torch.full_like(raw, SUPPRESSED)).flatten(1)
        jj = torch.arange(w, device=o.device, dtype=o.dtype).view(1, 1, w)
        ii = torch.arange(h, device=o.device, dtype=o.dtype).view(1, h, 1)
        cx = (jj + torch.sigmoid(o[:, 1])) / w
        cy = (ii + torch.sigmoid(o[:, 2])) / h
        side = self.side_min + torch.sigmoid(o[:, 3:5]) * (self.side_max - self.side_min)
        cxcywh = torch.stack([cx, cy, side[:, 0], side[:, 1]], dim=-1).flatten(1, 2)
        return raw, logits, box_cxcywh_to_xyxy(cxcywh)
