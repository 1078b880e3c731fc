"""Training objectives of BoxMapNet: the paper's label-free map losses and a DETR-style matched loss.

Targets are a list (length ``B``) of dicts, tensors on any device (moved to the outputs' device):

* ``tsdf`` ``float [H, W]``: ground-truth TSDF in ``[-1, 1]``, truncated at the criterion's ``gamma_px``
  (:func:`boxmap.world.raster.tsdf_from_occupancy` with the same gamma);
* ``input`` ``float [2, H, W]``: the network input (free +1, occupied -1, unknown 0), for the door-loss
  weight on input walls (optional);
* ``room_boxes`` ``float [R, 4]`` normalised ``(x0, y0, x1, y1)``; ``room_ids`` ``long [R]``;
  ``door_boxes`` ``float [D, 4]``; ``door_rooms`` ``long [D, 2]`` (``room_ids`` values); optional
  ``door_box_pairs`` ``long [D, 2]`` (see :mod:`boxmap.objectives.matcher`). Only the matched loss reads
  these.

Outputs are :class:`boxmap.model.BoxMapNet`'s dict. Every loss term is a scalar; :class:`BoxMapCriterion`
returns them all, unweighted, under ``loss/<name>`` beside the weighted ``loss/total``.
"""

from __future__ import annotations

from collections.abc import Mapping

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from boxmap.geometry.boxes import box_iou, generalized_box_iou, upper_pairs
from boxmap.geometry.conventions import GAMMA_PX
from boxmap.geometry.tsdf import composite_diamond, composite_tsdf
from boxmap.objectives.door_map_loss import door_map_terms
from boxmap.objectives.matcher import HungarianMatcher, door_pair_targets

__all__ = [
    "TSDFLoss",
    "IoULoss",
    "GateLoss",
    "MatchedBoxLoss",
    "BoxMapCriterion",
    "PAPER_TERMS",
    "MATCHED_TERMS",
    "LOSS_TERMS",
]

PAPER_TERMS: tuple[str, ...] = ("l2", "wall", "door", "iou", "gate")
MATCHED_TERMS: tuple[str, ...] = (
    "match_l1",
    "match_giou",
    "match_ce",
    "match_door_l1",
    "match_door_giou",
    "match_door_ce",
    "door_map_heat",
    "door_map_l1",
    "door_map_giou",
    "match_aux",
)
LOSS_TERMS: tuple[str, ...] = PAPER_TERMS + MATCHED_TERMS
"""Every term :class:`BoxMapCriterion` weighs; their weights live in ``conf/loss/matched.yaml``."""


def _door_pairs(outputs: Mapping[str, Tensor], drop_closed: bool = False) -> tuple[Tensor, Tensor]:
    """Door boxes ``[B, P, 4]`` and probabilities ``[B, P]`` of the ``P = M(M-1)/2`` pairs ``i < j``
    (masked logits: non-adjacent pairs have probability exactly 0).

    ``drop_closed`` keeps only the ``K`` most probable pairs, ``K`` the most pairs with a non-zero
    probability in any sample: the rest have probability 0 and change neither the composite TSDF nor the
    diamonds, nor receive gradient, so dropping them is exact (and saves most of the rendering).
    """
    boxes, probs = upper_pairs(outputs["door_boxes"]), upper_pairs(outputs["door_logits"]).sigmoid()
    if drop_closed and probs.shape[-1] > 0:
        k = int((probs > 0).sum(dim=-1).max())
        if k < probs.shape[-1]:
            idx = probs.topk(k, dim=-1).indices
            probs = probs.gather(-1, idx)
            boxes = boxes.gather(-2, idx.unsqueeze(-1).expand(*idx.shape, 4))
    return boxes, probs


class TSDFLoss(nn.Module):
    """Map-based loss of the paper (Sec. III-C): ``(1/P) sum_p l2 + l2_W + l_diamond``.

    * ``l2``: ``(y - y_hat)^2`` with ``y_hat`` eq. (4) over room boxes (gates ``q``) and, if
      ``doors_in_map``, door boxes (gates = door probabilities);
    * ``wall``: the same on the ground-truth wall region only: with ``wall_region="nonfree"`` every pixel
      that is not free (``y <= 0``: walls and the outside of the building, which the occupancy codes do
      not tell apart), with ``"band"`` the non-free pixels within ``gamma`` of free space (``-1 < y <= 0``:
      the walls themselves, interior walls included, and not the outside beyond them);
    * ``door``: ``W~ * (y~_doors - max_i p_i diamond_i)^2`` with ``y~_doors = relu(y - y_hat_rooms)``
      (room-only prediction, detached: the door term assumes the rooms and does not move them) and
      ``W~ = 1 + door_weight * [|y_hat_rooms| < near_zero or an input wall]``.

    Each term is a sum over pixels divided by ``P = H * W``, averaged over the batch. All TSDFs in
    ``/gamma`` units. ``forward(outputs, tsdf [B, H, W], inputs [B, 2, H, W] | None) -> dict`` with keys
    ``l2``, ``wall``, ``door`` and the rendered ``pred_tsdf [B, H, W]`` (not a loss).
    """

    def __init__(
        self,
        gamma_px: float = GAMMA_PX,
        door_weight: float = 4.0,
        near_zero: float = 0.25,
        doors_in_map: bool = True,
        wall_region: str = "nonfree",
    ):
        super().__init__()
        if wall_region not in ("nonfree", "band"):
            raise ValueError(f"wall_region must be 'nonfree' or 'band', got {wall_region!r}")
        self.wall_region = wall_region
        self.gamma_px, self.door_weight, self.near_zero = (
            float(gamma_px),
            float(door_weight),
            float(near_zero),
        )
        self.doors_in_map = doors_in_map

    def forward(
        self, outputs: Mapping[str, Tensor], tsdf: Tensor, inputs: Tensor | None = None
    ) -> dict[str, Tensor]:
        h, w = tsdf.shape[-2:]
        q = outputs["pred_logits"].sigmoid()
        rooms = composite_tsdf(outputs["pred_boxes"], q, h, w, self.gamma_px)
        db, dp = _door_pairs(outputs, drop_closed=True)
        # eq. (4) is a max over boxes: rooms and doors together = max(rooms, doors)
        pred = (
            torch.maximum(rooms, composite_tsdf(db, dp, h, w, self.gamma_px)) if self.doors_in_map else rooms
        )
        err = (tsdf - pred) ** 2
        l2 = err.mean(dim=(-2, -1))
        walls = (tsdf <= 0) & (tsdf > -1) if self.wall_region == "band" else tsdf <= 0
        wall = (err * walls).mean(dim=(-2, -1))
        rooms_d = rooms.detach()
        y_doors = F.relu(tsdf - rooms_d)
        diamonds = composite_diamond(db, dp, h, w, self.gamma_px)
        emph = rooms_d.abs() < self.near_zero
        if inputs is not None:
            emph = emph | (inputs < -0.5).any(dim=1)
        weight = 1.0 + self.door_weight * emph.to(tsdf.dtype)
        door = (weight * (y_doors - diamonds) ** 2).mean(dim=(-2, -1))
        return {"l2": l2.mean(), "wall": wall.mean(), "door": door.mean(), "pred_tsdf": pred}


class IoULoss(nn.Module):
    """Paper's ``L_IoU``: ``1 / (M (M-1)) sum_{A != B} q_A q_B IoU(A, B)``, averaged over the batch.

    Gates weight each pair so closed boxes do not count (a differentiable "existing boxes").
    """

    def forward(self, outputs: Mapping[str, Tensor]) -> Tensor:
        boxes, q = outputs["pred_boxes"], outputs["pred_logits"].sigmoid()
        m = boxes.shape[-2]
        if m < 2:
            return boxes.sum() * 0
        iou = box_iou(boxes, boxes) * (q.unsqueeze(-1) * q.unsqueeze(-2))
        off = 1.0 - torch.eye(m, dtype=iou.dtype, device=iou.device)
        return ((iou * off).sum(dim=(-2, -1)) / (m * (m - 1))).mean()


class GateLoss(nn.Module):
    """Paper's ``L_Gate``: ``mean(q (1 - q)) + mean(q)`` (bimodality plus sparsity)."""

    def forward(self, outputs: Mapping[str, Tensor]) -> Tensor:
        q = outputs["pred_logits"].sigmoid()
        return (q * (1 - q)).mean() + q.mean()


class MatchedBoxLoss(nn.Module):
    """DETR-style supervised loss on Hungarian-matched rooms and doors.

    Rooms: ``match_l1`` (sum over coordinates of matched boxes / number of target boxes), ``match_giou``
    (``1 - GIoU`` / number of target boxes), ``match_ce`` (existence BCE over all ``M`` queries: 1 for
    matched, 0 for the rest weighted by ``eos_coef``).

    Doors (targets through the room matching, :func:`boxmap.objectives.matcher.door_pair_targets`):
    ``match_door_l1`` and ``match_door_giou`` on the door boxes of target pairs / number of door targets,
    ``match_door_ce`` the BCE over all pairs ``i < j`` on the *unmasked* logits ``door_logits_raw`` (the
    adjacency mask would stop the gradient where the predicted rooms do not touch yet), negatives weighted
    by ``door_neg_weight``.

    Direct doors (``door_map_*``, when the outputs carry the maps of the dense door head,
    :class:`boxmap.model.door_map.DoorMapHead`, else 0):
    :func:`~boxmap.objectives.door_map_loss.door_map_terms` against ``door_boxes``.

    ``match_aux``: when the outputs carry ``aux_outputs`` (earlier decoder layers, DETR's auxiliary
    decoding losses), the mean over those layers of ``w_l1 * l1 + w_giou * giou + w_ce * ce`` of their
    rooms, each layer matched on its own (``aux_weights = (w_l1, w_giou, w_ce)``, the criterion passes its
    room weights); 0 without.

    ``forward(outputs, targets, indices=None) -> dict`` of the ten terms; ``indices`` from the matcher
    (computed when None).
    """

    def __init__(
        self,
        matcher: HungarianMatcher | None = None,
        eos_coef: float = 1.0,
        door_neg_weight: float = 1.0,
        *,
        aux_weights: tuple[float, float, float],
    ):
        super().__init__()
        self.matcher = matcher or HungarianMatcher()
        self.eos_coef, self.door_neg_weight = float(eos_coef), float(door_neg_weight)
        self.aux_weights = tuple(float(v) for v in aux_weights)

    def pair_door_terms(self, outputs, targets, indices) -> tuple[Tensor, Tensor, Tensor]:
        """(L1, 1 - GIoU, BCE) of the pairwise door head, its targets through the room matching."""
        boxes, raw = outputs["pred_boxes"], outputs["door_logits_raw"]
        dev, m = boxes.device, raw.shape[-1]
        door_t = door_pair_targets(indices, targets)
        dt = torch.zeros_like(raw)
        pb, pi, pj, dboxes = [], [], [], []
        for b, ((pairs, didx), t) in enumerate(zip(door_t, targets, strict=True)):
            if len(didx):
                pb.append(torch.full((len(didx),), b, dtype=torch.long))
                pi.append(pairs[:, 0])
                pj.append(pairs[:, 1])
                dboxes.append(t["door_boxes"][didx].to(boxes))
        iu = torch.triu_indices(m, m, offset=1, device=dev)
        if pb:
            pb_, pi_, pj_ = (torch.cat(x).to(dev) for x in (pb, pi, pj))
            dt[pb_, pi_, pj_] = 1.0
            dsrc = outputs["door_boxes"][pb_, pi_, pj_]
            dtgt = torch.cat(dboxes)
            nd = dtgt.shape[0]
            d_l1 = (dsrc - dtgt).abs().sum() / nd
            d_giou = (1 - torch.diagonal(generalized_box_iou(dsrc, dtgt))).sum() / nd
        else:
            d_l1 = outputs["door_boxes"].sum() * 0
            d_giou = outputs["door_boxes"].sum() * 0
        if m > 1:
            rl, rt = raw[:, iu[0], iu[1]], dt[:, iu[0], iu[1]]
            rw = torch.where(rt > 0, torch.ones_like(rt), torch.full_like(rt, self.door_neg_weight))
            d_ce = F.binary_cross_entropy_with_logits(rl, rt, weight=rw)
        else:
            d_ce = raw.sum() * 0
        return d_l1, d_giou, d_ce

    def room_terms(self, logits: Tensor, boxes: Tensor, targets, indices) -> tuple[Tensor, Tensor, Tensor]:
        """(L1, 1 - GIoU, existence BCE) of the matched rooms (see the class docstring)."""
        dev = boxes.device
        bi = torch.cat([torch.full_like(s, b) for b, (s, _) in enumerate(indices)]).to(dev)
        si = torch.cat([s for s, _ in indices]).to(dev)
        src = boxes[bi, si]
        tgt = torch.cat([t["room_boxes"][j] for t, (_, j) in zip(targets, indices, strict=True)]).to(src)
        n_boxes = max(tgt.shape[0], 1)
        l1 = (src - tgt).abs().sum() / n_boxes
        giou = (1 - torch.diagonal(generalized_box_iou(src, tgt))).sum() / n_boxes
        cls_t = torch.zeros_like(logits)
        cls_t[bi, si] = 1.0
        cls_w = torch.where(cls_t > 0, torch.ones_like(cls_t), torch.full_like(cls_t, self.eos_coef))
        ce = F.binary_cross_entropy_with_logits(logits, cls_t, weight=cls_w)
        return l1, giou, ce

    def forward(
        self,
        outputs: Mapping[str, Tensor],
        targets: list[dict[str, Tensor]],
        indices: list[tuple[Tensor, Tensor]] | None = None,
    ) -> dict[str, Tensor]:
        logits, boxes = outputs["pred_logits"], outputs["pred_boxes"]
        if indices is None:
            indices = self.matcher(outputs, targets)
        l1, giou, ce = self.room_terms(logits, boxes, targets, indices)
        aux = boxes.sum() * 0
        layers = outputs.get("aux_outputs") or []
        for a in layers:
            w1, wg, wc = self.aux_weights
            a_l1, a_giou, a_ce = self.room_terms(
                a["pred_logits"], a["pred_boxes"], targets, self.matcher(a, targets)
            )
            aux = aux + (w1 * a_l1 + wg * a_giou + wc * a_ce) / len(layers)

        d_l1, d_giou, d_ce = self.pair_door_terms(outputs, targets, indices)
        heat, m_l1, m_giou = door_map_terms(outputs, targets)
        return {
            "match_l1": l1,
            "match_giou": giou,
            "match_ce": ce,
            "match_door_l1": d_l1,
            "match_door_giou": d_giou,
            "match_door_ce": d_ce,
            "door_map_heat": heat,
            "door_map_l1": m_l1,
            "door_map_giou": m_giou,
            "match_aux": aux,
        }


class BoxMapCriterion(nn.Module):
    """All BoxMap losses, combined by ``mode``.

    Args:
        mode: ``"paper"``: ``L_TSDF + L_IoU + L_Gate`` (label-free; matching never contributes);
            ``"matched"``: the :class:`MatchedBoxLoss` terms; ``"hybrid"``: the matched terms always, plus
            the paper's from step ``hybrid_switch_step`` on, while the matched terms fade linearly over
            ``hybrid_fade_steps`` to ``hybrid_floor`` of their weight (the TSDF terms take over; the floor
            keeps the boxes anchored to labels, without which they collapse, docs/design.md).
        weights: the weight of every term of :data:`LOSS_TERMS` (``conf/loss/matched.yaml``'s
            ``weights``: the one place they are set).
        gamma_px: TSDF truncation in pixels; must match the targets' ``tsdf``.
        hybrid_switch_step, hybrid_fade_steps, hybrid_floor: see ``mode``.
        door_weight, near_zero, doors_in_map, wall_region: of :class:`TSDFLoss`.
        cost_class, cost_bbox, cost_giou: of :class:`~boxmap.objectives.matcher.HungarianMatcher`.
        eos_coef, door_neg_weight: of :class:`MatchedBoxLoss`.
        log_all: also compute the inactive terms (without gradient) for logging; matched terms need the
            box targets and are skipped when a target lacks ``room_boxes``.

    ``forward(outputs, targets, step=None) -> dict``: ``loss/total`` (weighted sum of the active terms,
    with gradient) and ``loss/<term>`` for every computed term (unweighted; inactive ones detached).
    ``step`` is the global training step for ``"hybrid"`` (None: count calls in training mode).
    """

    def __init__(
        self,
        mode: str,
        weights: Mapping[str, float],
        gamma_px: float = GAMMA_PX,
        hybrid_switch_step: int = 0,
        hybrid_fade_steps: int = 1000,
        hybrid_floor: float = 0.1,
        door_weight: float = 4.0,
        near_zero: float = 0.25,
        doors_in_map: bool = True,
        wall_region: str = "nonfree",
        cost_class: float = 1.0,
        cost_bbox: float = 5.0,
        cost_giou: float = 2.0,
        eos_coef: float = 1.0,
        door_neg_weight: float = 1.0,
        log_all: bool = True,
    ):
        super().__init__()
        if mode not in ("paper", "matched", "hybrid"):
            raise ValueError(f"mode must be 'paper', 'matched' or 'hybrid', got {mode!r}")
        unknown, missing = set(weights) - set(LOSS_TERMS), set(LOSS_TERMS) - set(weights)
        if unknown or missing:
            raise ValueError(
                f"loss weights: unknown {sorted(unknown)}, missing {sorted(missing)}; "
                f"terms: {list(LOSS_TERMS)}"
            )
        self.mode = mode
        self.weights = {k: float(weights[k]) for k in LOSS_TERMS}
        self.gamma_px = float(gamma_px)
        self.hybrid_switch_step = int(hybrid_switch_step)
        self.hybrid_fade_steps = max(int(hybrid_fade_steps), 1)
        self.hybrid_floor = float(hybrid_floor)
        self.log_all = log_all
        self.tsdf_loss = TSDFLoss(gamma_px, door_weight, near_zero, doors_in_map, wall_region)
        self.iou_loss = IoULoss()
        self.gate_loss = GateLoss()
        self.matched_loss = MatchedBoxLoss(
            HungarianMatcher(cost_class, cost_bbox, cost_giou),
            eos_coef,
            door_neg_weight,
            aux_weights=(self.weights["match_l1"], self.weights["match_giou"], self.weights["match_ce"]),
        )
        self._calls = 0

    def matched_factor(self, step: int | None = None) -> float:
        """Multiplier of the matched terms' weights at ``step`` (1 but in ``hybrid`` after the switch)."""
        if self.mode != "hybrid":
            return 1.0
        step = self._calls if step is None else step
        t = (step - self.hybrid_switch_step) / self.hybrid_fade_steps
        return float(min(1.0, max(self.hybrid_floor, 1.0 - t)))

    def active_terms(self, step: int | None = None) -> tuple[str, ...]:
        """Names of the terms that enter ``loss/total`` at ``step``."""
        if self.mode == "paper":
            return PAPER_TERMS
        if self.mode == "matched":
            return MATCHED_TERMS
        step = self._calls if step is None else step
        return MATCHED_TERMS + (PAPER_TERMS if step >= self.hybrid_switch_step else ())

    def _paper(self, outputs, targets) -> dict[str, Tensor]:
        dev = outputs["pred_boxes"].device
        tsdf = torch.stack([t["tsdf"] for t in targets]).to(dev, outputs["pred_boxes"].dtype)
        inputs = None
        if all("input" in t for t in targets):
            inputs = torch.stack([t["input"] for t in targets]).to(dev, tsdf.dtype)
        terms = self.tsdf_loss(outputs, tsdf, inputs)
        terms.pop("pred_tsdf")
        terms["iou"] = self.iou_loss(outputs)
        terms["gate"] = self.gate_loss(outputs)
        return terms

    def forward(
        self, outputs: Mapping[str, Tensor], targets: list[dict[str, Tensor]], step: int | None = None
    ) -> dict[str, Tensor]:
        active = self.active_terms(step)
        if step is None and self.training:
            self._calls += 1
        has_boxes = all("room_boxes" in t for t in targets)
        terms: dict[str, Tensor] = {}
        groups = (
            (PAPER_TERMS, lambda: self._paper(outputs, targets), True),
            (MATCHED_TERMS, lambda: self.matched_loss(outputs, targets), has_boxes),
        )
        for names, fn, possible in groups:
            used = any(n in active for n in names)
            if used and not possible:
                raise ValueError("the matched loss needs 'room_boxes' (and door keys) in every target")
            if used:
                terms.update(fn())
            elif self.log_all and possible:
                with torch.no_grad():
                    terms.update({k: v.detach() for k, v in fn().items()})
        fade = self.matched_factor(step)
        total = sum(self.weights[n] * (fade if n in MATCHED_TERMS else 1.0) * terms[n] for n in active)
        out = {"loss/total": total}
        out.update({f"loss/{k}": v for k, v in terms.items()})
        return out
