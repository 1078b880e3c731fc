"""BoxMapNet: backbone + transformer + room and door heads (paper Fig. 2).

Its sizes live in ``conf/model/*.yaml`` (``small``, ``paper``); :func:`boxmap.configs.net_kwargs` reads them.
"""

from __future__ import annotations

from collections.abc import Sequence

from torch import Tensor, nn

from boxmap.model.backbone import Backbone
from boxmap.model.door_map import DoorMapHead, door_map_stage
from boxmap.model.heads import DoorHead, RoomHead
from boxmap.model.transformer import PositionEmbeddingLearned, Transformer

__all__ = ["BoxMapNet", "count_parameters"]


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
        door_map: also a :class:`~boxmap.model.door_map.DoorMapHead`, which regresses door boxes
            directly and densely; the doors used downstream are then its
            (:func:`boxmap.model.postprocess.door_candidates`). False: the pairwise head only (the paper's).
        door_map_stride: the backbone stride the door map reads (8: one stage finer than the rooms').
        door_map_channels: width of its convolutions.
        door_map_stem_channels: width of the door map's own convolutions on the input (0: it reads the
            backbone only).

    ``forward(x [B, in_channels, H, W])`` returns a dict (boxes normalised ``(x0, y0, x1, y1)``):

    * ``pred_logits [B, M]``: room-box existence logits ``q = sigmoid(logit)``.
    * ``pred_boxes [B, M, 4]``.
    * ``door_logits [B, M, M]``: door existence logits of each pair, ``mask_value`` (-1e4) where the two
      predicted boxes are not adjacent; symmetric.
    * ``door_logits_raw [B, M, M]``: the same before masking (what the matched loss trains).
    * ``door_boxes [B, M, M, 4]``: square door boxes on the pair's shared edge; symmetric.
    * ``adjacency bool [B, M, M]``: room-box adjacency (paper Fig. 3).
    * ``door_edge long [B, M, M]``: which edges face (code into :data:`boxmap.geometry.EDGE_PAIRS`).
    * ``door_map_raw [B, h, w]``, ``door_map_logits [B, h*w]``, ``door_map_boxes [B, h*w, 4]`` (with
      ``door_map``): the direct door head's centre logits before and after peak picking, and its boxes.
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
        door_map: bool = False,
        door_map_stride: int = 8,
        door_map_channels: int = 64,
        door_map_stem_channels: int = 0,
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
            adjacency_tol=adjacency_tol, adjacency_min_overlap=adjacency_min_overlap,
            detach_frame=detach_door_frame, max_offset=door_max_offset)
        self.door_map_head, self._door_stage = None, -1
        if door_map:
            self._door_stage = door_map_stage(backbone_channels, door_map_stride)
            lo, hi = (float(v) for v in door_size_range)
            self.door_map_head = DoorMapHead(
                int(backbone_channels[self._door_stage]), int(backbone_channels[-1]),
                channels=int(door_map_channels), side_range=(lo / 2, hi), negative_slope=negative_slope,
                stem_channels=int(door_map_stem_channels), in_channels=int(in_channels),
                stride=int(door_map_stride),
            )

    def forward(self, x: Tensor) -> dict[str, Tensor]:
        stages = self.backbone.features(x)
        f = self.input_proj(stages[-1])  # [B, d, h, w]
        h, w = f.shape[-2:]
        src = f.flatten(2).transpose(1, 2)  # [B, h*w, d]
        aux = self.aux_outputs and self.training and len(self.transformer.decoder) > 1
        hs = self.transformer(src, self.pos_embed(h, w), self.query_embed.weight, return_intermediate=aux)
        if aux:
            *earlier, hs = hs
        logits, boxes = self.room_head(hs)  # hs [B, M, d]
        out = {"pred_logits": logits, "pred_boxes": boxes}
        out.update(self.door_head(hs, boxes))
        if self.door_map_head is not None:
            out["door_map_raw"], out["door_map_logits"], out["door_map_boxes"] = self.door_map_head(
                stages[self._door_stage], stages[-1], x
            )
        if aux:
            out["aux_outputs"] = [
                dict(zip(("pred_logits", "pred_boxes"), self.room_head(e), strict=True)) for e in earlier
            ]
        return _float32(out)


def _float32(out):
    """The outputs in float32 (under bf16 autocast the heads give bfloat16; losses, matching and
    post-processing read float32); a float32 tensor is returned as it is."""
    if isinstance(out, Tensor):
        return out.float() if out.is_floating_point() else out
    if isinstance(out, dict):
        return {k: _float32(v) for k, v in out.items()}
    if isinstance(out, list):
        return [_float32(v) for v in out]
    return out


def count_parameters(model: nn.Module, trainable_only: bool = True) -> int:
    """Number of (trainable) parameters."""
    return sum(p.numel() for p in model.parameters() if p.requires_grad or not trainable_only)
