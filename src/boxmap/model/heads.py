"""Prediction heads of BoxMapNet (paper Sec. III-A.3): room boxes and doors between pairs of rooms."""

from __future__ import annotations

import math

import torch
from torch import Tensor, nn

from boxmap.geometry.boxes import box_cxcywh_to_xyxy, door_boxes_from_edges, room_adjacency

__all__ = ["MLP", "RoomHead", "DoorHead", "reference_boxes"]


class MLP(nn.Module):
    """``num_layers`` linear layers with ReLU between them (DETR's box MLP)."""

    def __init__(self, d_in: int, d_hidden: int, d_out: int, num_layers: int):
        super().__init__()
        dims = [d_in] + [d_hidden] * (num_layers - 1) + [d_out]
        self.layers = nn.ModuleList(nn.Linear(a, b) for a, b in zip(dims[:-1], dims[1:], strict=True))

    def forward(self, x: Tensor) -> Tensor:
        for k, layer in enumerate(self.layers):
            x = layer(x)
            if k < len(self.layers) - 1:
                x = torch.relu(x)
        return x


def _logit(p: Tensor) -> Tensor:
    p = p.clamp(1e-4, 1 - 1e-4)
    return torch.log(p) - torch.log1p(-p)


def reference_boxes(
    num_queries: int, query_init: str = "random", generator: torch.Generator | None = None
) -> Tensor:
    """Initial reference boxes ``[M, 4]`` as ``(cx, cy, w, h)`` in ``(0, 1)``.

    ``"random"``: centres uniform in ``[0.1, 0.9]``, sides 0.3 (the paper's randomly initialised queries).
    ``"spread"``: centres on a ``ceil(sqrt(M))``-square grid over the crop, sides one grid cell
    (docs/design.md: a mitigation against boxes collapsing onto the outline).
    """
    if query_init == "random":
        c = torch.rand(num_queries, 2, generator=generator) * 0.8 + 0.1
        wh = torch.full((num_queries, 2), 0.3)
    elif query_init == "spread":
        g = math.ceil(math.sqrt(num_queries))
        k = torch.arange(num_queries)
        c = torch.stack([(k % g + 0.5) / g, (k // g + 0.5) / g], dim=-1)
        wh = torch.full((num_queries, 2), 1.0 / g)
    else:
        raise ValueError(f"query_init must be 'random' or 'spread', got {query_init!r}")
    return torch.cat([c, wh], dim=-1)


class RoomHead(nn.Module):
    """Existence logit and box of each decoder embedding.

    The box MLP predicts offsets in logit space from a learned reference box per query (initialised by
    :func:`reference_boxes`; the MLP's last layer starts at zero so the first boxes are the references):
    ``(cx, cy, w, h) = sigmoid(ref + mlp(e))``, converted to ``(x0, y0, x1, y1)``. So ``x0 < x1`` and
    ``y0 < y1`` always; a box may reach past the crop by up to half its size (rooms leave the crop).

    ``forward(hs [B, M, d]) -> (logits [B, M], boxes [B, M, 4])``.
    """

    def __init__(self, d_model: int, num_queries: int, query_init: str = "random", box_layers: int = 3):
        super().__init__()
        self.class_embed = nn.Linear(d_model, 1)
        self.box_embed = MLP(d_model, d_model, 4, box_layers)
        nn.init.zeros_(self.box_embed.layers[-1].weight)
        nn.init.zeros_(self.box_embed.layers[-1].bias)
        self.reference = nn.Parameter(_logit(reference_boxes(num_queries, query_init)))

    def forward(self, hs: Tensor) -> tuple[Tensor, Tensor]:
        logits = self.class_embed(hs).squeeze(-1)
        cxcywh = torch.sigmoid(self.box_embed(hs) + self.reference)
        return logits, box_cxcywh_to_xyxy(cxcywh)


class DoorHead(nn.Module):
    """Doors on every pair of room embeddings (paper: outer sums ``e_i + e_j``).

    For each pair the class MLP gives an existence logit and the box MLP the door's position along the
    pair's shared edge (fraction in ``(0, 1)``) and its side in ``size_range``; the door is the square of
    that side centred on the shared edge (:func:`~boxmap.geometry.boxes.door_boxes_from_edges`). The logit is
    masked by the room adjacency of the predicted room boxes (:func:`~boxmap.geometry.boxes.room_adjacency`):
    non-adjacent pairs (and the diagonal) get ``mask_value``; adjacent pairs keep their logit and gradient.
    Everything is symmetric in ``(i, j)``.

    Args:
        d_model: embedding width.
        size_range: ``(min, max)`` door side, normalised.
        adjacency_tol, adjacency_min_overlap: of :func:`room_adjacency`, normalised.
        detach_frame: take the room boxes that define the door frame out of the graph, so door losses do
            not move rooms (the paper's hierarchical view: doors assume accurate rooms).
        mask_value: logit of non-adjacent pairs.
        max_offset: when > 0, a third box output shifts the door across the wall by up to this much
            (normalised), so doors can sit on the real wall when the predicted room edges miss it a little.

    ``forward(hs [B, M, d], room_boxes [B, M, 4])`` returns a dict: ``door_logits [B, M, M]`` (masked),
    ``door_logits_raw [B, M, M]`` (unmasked), ``door_boxes [B, M, M, 4]``, ``adjacency bool [B, M, M]``,
    ``door_edge long [B, M, M]`` (edge pair code, -1 where not adjacent).
    """

    def __init__(
        self,
        d_model: int,
        size_range: tuple[float, float] = (0.02, 0.15),
        adjacency_tol: float = 0.05,
        adjacency_min_overlap: float = 0.02,
        detach_frame: bool = True,
        mask_value: float = -1e4,
        class_layers: int = 2,
        box_layers: int = 3,
        max_offset: float = 0.0,
    ):
        super().__init__()
        self.max_offset = float(max_offset)
        self.class_embed = MLP(d_model, d_model, 1, class_layers)
        self.box_embed = MLP(d_model, d_model, 3 if self.max_offset > 0 else 2, box_layers)
        self.size_min, self.size_max = float(size_range[0]), float(size_range[1])
        self.adjacency_tol, self.adjacency_min_overlap = adjacency_tol, adjacency_min_overlap
        self.detach_frame, self.mask_value = detach_frame, mask_value

    def forward(self, hs: Tensor, room_boxes: Tensor) -> dict[str, Tensor]:
        pair = hs.unsqueeze(2) + hs.unsqueeze(1)  # [B, M, M, d]
        raw = self.class_embed(pair).squeeze(-1)
        box = self.box_embed(pair)
        along, s = torch.sigmoid(box[..., :2]).unbind(-1)
        across = None
        if self.max_offset > 0:  # symmetric in (i, j): average the pair's two predictions
            a = torch.tanh(box[..., 2])
            across = self.max_offset * 0.5 * (a + a.transpose(1, 2))
        size = self.size_min + s * (self.size_max - self.size_min)
        frame = room_boxes.detach() if self.detach_frame else room_boxes
        adj = room_adjacency(frame, tol=self.adjacency_tol, min_overlap=self.adjacency_min_overlap)
        boxes = door_boxes_from_edges(adj.segment, adj.edge, along, size, across)
        logits = torch.where(adj.adjacent, raw, torch.full_like(raw, self.mask_value))
        return {
            "door_logits": logits,
            "door_logits_raw": raw,
            "door_boxes": boxes,
            "adjacency": adj.adjacent,
            "door_edge": adj.edge,
        }
