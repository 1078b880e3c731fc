"""CNN backbone of BoxMapNet (paper Sec. III-A.1)."""

from __future__ import annotations

from collections.abc import Sequence

from torch import Tensor, nn

__all__ = ["Backbone", "conv_bn_act"]


def conv_bn_act(c_in: int, c_out: int, stride: int, negative_slope: float) -> nn.Sequential:
    """3x3 convolution (no bias), BatchNorm, LeakyReLU."""
    return nn.Sequential(
        nn.Conv2d(c_in, c_out, kernel_size=3, stride=stride, padding=1, bias=False),
        nn.BatchNorm2d(c_out),
        nn.LeakyReLU(negative_slope, inplace=True),
    )


class Backbone(nn.Module):
    """Stages of (stride-2 conv, conv), each conv with BatchNorm and LeakyReLU.

    Args:
        in_channels: input channels (2: previous topological map, current scan map).
        channels: output channels of each stage (paper: ``(32, 64, 128, 256)``); the output stride is
            ``2 ** len(channels)``.
        negative_slope: LeakyReLU slope.

    Shapes: ``[B, in_channels, H, W] -> [B, channels[-1], H / 2**S, W / 2**S]``.
    """

    def __init__(
        self, in_channels: int = 2, channels: Sequence[int] = (32, 64, 128, 256), negative_slope: float = 0.01
    ):
        super().__init__()
        layers, c = [], in_channels
        for c_out in channels:
            layers.append(
                nn.Sequential(
                    conv_bn_act(c, c_out, 2, negative_slope), conv_bn_act(c_out, c_out, 1, negative_slope)
                )
            )
            c = c_out
        self.stages = nn.Sequential(*layers)
        self.out_channels = int(c)
        self.stride = 2 ** len(channels)

    def forward(self, x: Tensor) -> Tensor:
        return self.stages(x)

    def features(self, x: Tensor) -> list[Tensor]:
        """Every stage's output, finest first (stage ``k`` at stride ``2 ** (k + 1)``)."""
        out = []
        for stage in self.stages:
            x = stage(x)
            out.append(x)
        return out
