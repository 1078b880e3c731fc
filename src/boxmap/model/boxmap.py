"""BoxMapNet: backbone + transformer + room and door heads (paper Fig. 2), and its size presets."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from torch import Tensor, nn

from boxmap.model.backbone import Backbone
from boxmap.model.heads import DoorHead, RoomHead
from boxmap.model.transformer import PositionEmbeddingLearned, Transformer

__all__ = ["BoxMapNet", "PRESETS", "build_boxmap_net", "count_parameters", "load_weights", "QUERY_PARAMS"]

QUERY_PARAMS: tuple[str, ...] = ("query_embed.weight", "room_head.reference")
"""Parameters with one row per query: :func:`load_weights` copies them across query counts."""

PRESETS: dict[str, dict[str, Any]] = {
    # the paper's sizes (Sec. III-A): 32/64/128/256 backbone, 4 + 4 layers, M = 6 (five-room plans)
    "paper": dict(
        backbone_channels=(32, 64, 128, 256),
        d_model=256,
        nhead=8,
        num_encoder_layers=4,
        num_decoder_layers=4,
        dim_feedforward=1024,
        num_queries=6,
        decoder="paper",
    ),
    # the ~1 M-parameter prototype of DESIGN.md
    "small": dict(
        backbone_channels=(16, 32, 64, 128),
        d_model=128,
        nhead=8,
        num_encoder_layers=2,
        num_decoder_layers=2,
        dim_feedforward=256,
        num_queries=8,
        decoder="detr",
    ),
}
"""Keyword presets of :class:`BoxMapNet`; :func:`build_boxmap_net` merges overrides into one."""


class BoxMapNet(nn.Module):
    """DETR-style network predicting room boxes and doors from two stacked local maps.

    Args:
        in_channels: input channels (2: accumulated / topological map, current scan map; free +1,
            occupied -1, unknown 0).
        input_size: side of the square input crop in pixels (sizes the positional embeddings).
        backbone_channels: channels of the backbone stages (output stride ``2 ** len``).
        d_model, nhead, num_encoder_layers, num_decoder_layers, dim_feedforward, dropout: transformer.
        num_queries: ``M``, the number of box queries.
        decoder: ``"detr"`` (self + cross attention in every layer) or ``"paper"`` (first layer cross,
            the rest self; :mod:`boxmap.model.transformer`).
        query_init: ``"random"`` or ``"spread"`` reference boxes
            (:func:`~boxmap.model.heads.reference_boxes`).
        door_size_range, adjacency_tol, adjacency_min_overlap, detach_door_frame, door_max_offset: of
            :class:`~boxmap.model.heads.DoorHead` (``max_offset``; normalised units).
        negative_slope: LeakyReLU slope of the backbone.
        aux_outputs: in training mode, also return the room heads' outputs of every earlier decoder
            layer (``aux_outputs``: DETR's auxiliary decoding losses; the heads are shared).

    ``forward(x [B, in_channels, H, W])`` returns a dict (boxes normalised ``(x0, y0, x1, y1)``):

    * ``pred_logits [B, M]``: room-box existence logits ``q = sigmoid(logit)``.
    * ``pred_boxes [B, M, 4]``.
    * ``door_logits [B, M, M]``: door existence logits of each pair, ``mask_value`` (-1e4) where the two
      predicted boxes are not adjacent; symmetric.
    * ``door_logits_raw [B, M, M]``: the same before masking (what the matched loss trains).
    * ``door_boxes [B, M, M, 4]``: square door boxes on the pair's shared edge; symmetric.
    * ``adjacency bool [B, M, M]``: room-box adjacency (paper Fig. 3).
    * ``door_edge long [B, M, M]``: which edges face (code into :data:`boxmap.geometry.EDGE_PAIRS`).
    * ``aux_outputs`` (training with ``aux_outputs=True`` and more than one decoder layer): a list, one
      dict ``{"pred_logits", "pred_boxes"}`` per earlier decoder layer.
    """

    def __init__(
        self,
        in_channels: int = 2,
        input_size: int = 128,
        backbone_channels: Sequence[int] = (32, 64, 128, 256),
        d_model: int = 256,
        nhead: int = 8,
        num_encoder_layers: int = 4,
        num_decoder_layers: int = 4,
        dim_feedforward: int = 1024,
        dropout: float = 0.1,
        num_queries: int = 6,
        decoder: str = "paper",
        query_init: str = "random",
        door_size_range: Sequence[float] = (0.02, 0.15),
        adjacency_tol: float = 0.05,
        adjacency_min_overlap: float = 0.02,
        detach_door_frame: bool = True,
        door_max_offset: float = 0.0,
        negative_slope: float = 0.01,
        aux_outputs: bool = False,
    ):
        super().__init__()
        self.num_queries = int(num_queries)
        self.aux_outputs = bool(aux_outputs)
        self.backbone = Backbone(in_channels, tuple(backbone_channels), negative_slope)
        self.input_proj = nn.Conv2d(self.backbone.out_channels, d_model, kernel_size=1)
        feat = -(-int(input_size) // self.backbone.stride)
        self.pos_embed = PositionEmbeddingLearned(d_model, max_size=max(feat, 1))
        self.query_embed = nn.Embedding(self.num_queries, d_model)
        self.transformer = Transformer(
            d_model=d_model,
            nhead=nhead,
            num_encoder_layers=num_encoder_layers,
            num_decoder_layers=num_decoder_layers,
            dim_feedforward=dim_feedforward,
            dropout=dropout,
            decoder=decoder,
        )
        self.room_head = RoomHead(d_model, self.num_queries, query_init)
        self.door_head = DoorHead(
            d_model,
            size_range=(float(door_size_range[0]), float(door_size_range[1])),
            adjacency_tol=adjacency_tol,
            adjacency_min_overlap=adjacency_min_overlap,
            detach_frame=detach_door_frame,
            max_offset=door_max_offset,
        )

    def forward(self, x: Tensor) -> dict[str, Tensor]:
        f = self.input_proj(self.backbone(x))  # [B, d, h, w]
        h, w = f.shape[-2:]
        src = f.flatten(2).transpose(1, 2)  # [B, h*w, d]
        aux = self.aux_outputs and self.training and len(self.transformer.decoder) > 1
        hs = self.transformer(src, self.pos_embed(h, w), self.query_embed.weight, return_intermediate=aux)
        if aux:
            *earlier, hs = hs
        logits, boxes = self.room_head(hs)  # hs [B, M, d]
        out = {"pred_logits": logits, "pred_boxes": boxes}
        out.update(self.door_head(hs, boxes))
        if aux:
            out["aux_outputs"] = [
                dict(zip(("pred_logits", "pred_boxes"), self.room_head(e), strict=True)) for e in earlier
            ]
        return out


def build_boxmap_net(preset: str | None = "small", **overrides: Any) -> BoxMapNet:
    """:class:`BoxMapNet` from a :data:`PRESETS` entry (``None``: the class defaults) with overrides.

    Hydra: ``_target_: boxmap.model.build_boxmap_net``, ``preset: small``, plus any keyword to override.
    """
    kwargs: dict[str, Any] = {}
    if preset is not None:
        if preset not in PRESETS:
            raise ValueError(f"unknown preset {preset!r}; choose from {sorted(PRESETS)}")
        kwargs.update(PRESETS[preset])
    kwargs.update(overrides)
    return BoxMapNet(**kwargs)


def count_parameters(model: nn.Module, trainable_only: bool = True) -> int:
    """Number of (trainable) parameters."""
    return sum(p.numel() for p in model.parameters() if p.requires_grad or not trainable_only)


def load_weights(net: nn.Module, state: dict[str, Tensor]) -> list[str]:
    """Load ``state`` into ``net`` strictly, except that the per-query rows (:data:`QUERY_PARAMS`) may
    differ in number: the first ``min(M_src, M)`` rows are copied, further queries keep their
    initialisation (warm-starting a net with more queries). Returns the names resized that way.

    Raises ``RuntimeError`` (as ``load_state_dict``) on missing/unexpected keys or other shape mismatches.
    """
    own = net.state_dict()
    state = dict(state)
    resized = []
    for name in QUERY_PARAMS:
        if name in state and name in own and state[name].shape != own[name].shape:
            src, dst = state[name], own[name].clone()
            if src.shape[1:] != dst.shape[1:]:
                raise RuntimeError(f"size mismatch for {name}: {tuple(src.shape)} vs {tuple(dst.shape)}")
            k = min(src.shape[0], dst.shape[0])
            dst[:k] = src[:k]
            state[name] = dst
            resized.append(name)
    net.load_state_dict(state)
    return resized
