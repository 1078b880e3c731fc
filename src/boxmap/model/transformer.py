"""Encoder-decoder transformer of BoxMapNet (paper Sec. III-A.2), DETR-style with learned positions.

Post-norm layers as in DETR; positional encodings are added to queries and keys of every attention.
Two decoders:

* ``"detr"``: every decoder layer has self-attention over the queries, then cross-attention to the
  encoder memory, then a feed-forward layer.
* ``"paper"``: the paper's wording: the first decoder layer cross-attends to the memory, the remaining
  layers only self-attend (each followed by a feed-forward layer).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn

__all__ = ["Attention", "EncoderLayer", "DecoderLayer", "Transformer", "PositionEmbeddingLearned"]


class Attention(nn.Module):
    """Multi-head attention on ``[B, L, d]`` tensors via ``scaled_dot_product_attention``."""

    def __init__(self, d_model: int, nhead: int, dropout: float = 0.0):
        super().__init__()
        if d_model % nhead:
            raise ValueError(f"d_model={d_model} is not divisible by nhead={nhead}")
        self.nhead, self.dropout = nhead, dropout
        self.q_proj = nn.Linear(d_model, d_model)
        self.k_proj = nn.Linear(d_model, d_model)
        self.v_proj = nn.Linear(d_model, d_model)
        self.out_proj = nn.Linear(d_model, d_model)

    def _split(self, x: Tensor) -> Tensor:
        b, n, d = x.shape
        return x.view(b, n, self.nhead, d // self.nhead).transpose(1, 2)

    def forward(self, q: Tensor, k: Tensor, v: Tensor) -> Tensor:
        b, n, d = q.shape
        out = F.scaled_dot_product_attention(
            self._split(self.q_proj(q)),
            self._split(self.k_proj(k)),
            self._split(self.v_proj(v)),
            dropout_p=self.dropout if self.training else 0.0,
        )
        return self.out_proj(out.transpose(1, 2).reshape(b, n, d))


class _FeedForward(nn.Module):
    def __init__(self, d_model: int, dim_feedforward: int, dropout: float):
        super().__init__()
        self.linear1 = nn.Linear(d_model, dim_feedforward)
        self.linear2 = nn.Linear(dim_feedforward, d_model)
        self.dropout = nn.Dropout(dropout)

    def forward(self, x: Tensor) -> Tensor:
        return self.linear2(self.dropout(F.relu(self.linear1(x))))


class EncoderLayer(nn.Module):
    """Self-attention (positions on q, k) + feed-forward, post-norm. ``src, pos: [B, L, d]``."""

    def __init__(self, d_model: int, nhead: int, dim_feedforward: int, dropout: float = 0.1):
        super().__init__()
        self.self_attn = Attention(d_model, nhead, dropout)
        self.ffn = _FeedForward(d_model, dim_feedforward, dropout)
        self.norm1, self.norm2 = nn.LayerNorm(d_model), nn.LayerNorm(d_model)
        self.drop1, self.drop2 = nn.Dropout(dropout), nn.Dropout(dropout)

    def forward(self, src: Tensor, pos: Tensor) -> Tensor:
        qk = src + pos
        src = self.norm1(src + self.drop1(self.self_attn(qk, qk, src)))
        return self.norm2(src + self.drop2(self.ffn(src)))


class DecoderLayer(nn.Module):
    """Optional self-attention, optional cross-attention, then feed-forward; post-norm.

    ``tgt, query_pos: [B, M, d]``; ``memory, pos: [B, L, d]``.
    """

    def __init__(
        self,
        d_model: int,
        nhead: int,
        dim_feedforward: int,
        dropout: float = 0.1,
        self_attn: bool = True,
        cross_attn: bool = True,
    ):
        super().__init__()
        if not (self_attn or cross_attn):
            raise ValueError("a decoder layer needs self- or cross-attention")
        self.self_attn = Attention(d_model, nhead, dropout) if self_attn else None
        self.norm_sa = nn.LayerNorm(d_model) if self_attn else None
        self.cross_attn = Attention(d_model, nhead, dropout) if cross_attn else None
        self.norm_ca = nn.LayerNorm(d_model) if cross_attn else None
        self.ffn = _FeedForward(d_model, dim_feedforward, dropout)
        self.norm_ff = nn.LayerNorm(d_model)
        self.drop = nn.Dropout(dropout)

    def forward(self, tgt: Tensor, memory: Tensor, pos: Tensor, query_pos: Tensor) -> Tensor:
        if self.self_attn is not None:
            qk = tgt + query_pos
            tgt = self.norm_sa(tgt + self.drop(self.self_attn(qk, qk, tgt)))
        if self.cross_attn is not None:
            tgt = self.norm_ca(tgt + self.drop(self.cross_attn(tgt + query_pos, memory + pos, memory)))
        return self.norm_ff(tgt + self.drop(self.ffn(tgt)))


class Transformer(nn.Module):
    """Encoder over flattened image features, decoder over ``M`` learned queries.

    Args:
        d_model, nhead, dim_feedforward, dropout: layer sizes.
        num_encoder_layers, num_decoder_layers: depths (paper: 4 + 4).
        decoder: ``"detr"`` or ``"paper"`` (module docstring).

    ``forward(src [B, L, d], pos [B|1, L, d], query_pos [M, d]) -> hs [B, M, d]`` (after a final LayerNorm);
    with ``return_intermediate=True`` a list of every decoder layer's output, each through that LayerNorm
    (DETR's auxiliary outputs; the last is ``hs``).
    """

    def __init__(
        self,
        d_model: int = 256,
        nhead: int = 8,
        num_encoder_layers: int = 4,
        num_decoder_layers: int = 4,
        dim_feedforward: int = 1024,
        dropout: float = 0.1,
        decoder: str = "paper",
    ):
        super().__init__()
        if decoder not in ("detr", "paper"):
            raise ValueError(f"decoder must be 'detr' or 'paper', got {decoder!r}")
        if num_decoder_layers < 1:
            raise ValueError("need at least one decoder layer")
        self.decoder_kind = decoder
        self.encoder = nn.ModuleList(
            EncoderLayer(d_model, nhead, dim_feedforward, dropout) for _ in range(num_encoder_layers)
        )
        dec = []
        for k in range(num_decoder_layers):
            if decoder == "detr":
                sa, ca = True, True
            else:
                sa, ca = k > 0, k == 0
            dec.append(DecoderLayer(d_model, nhead, dim_feedforward, dropout, self_attn=sa, cross_attn=ca))
        self.decoder = nn.ModuleList(dec)
        self.decoder_norm = nn.LayerNorm(d_model)
        self._reset_parameters()

    def _reset_parameters(self) -> None:
        for p in self.parameters():
            if p.dim() > 1:
                nn.init.xavier_uniform_(p)

    def forward(
        self, src: Tensor, pos: Tensor, query_pos: Tensor, return_intermediate: bool = False
    ) -> Tensor | list[Tensor]:
        memory = src
        pos = pos.expand(src.shape[0], -1, -1)
        for layer in self.encoder:
            memory = layer(memory, pos)
        qp = query_pos.unsqueeze(0).expand(src.shape[0], -1, -1)
        tgt = torch.zeros_like(qp)
        inter = []
        for layer in self.decoder:
            tgt = layer(tgt, memory, pos, qp)
            if return_intermediate:
                inter.append(self.decoder_norm(tgt))
        return inter if return_intermediate else self.decoder_norm(tgt)


class PositionEmbeddingLearned(nn.Module):
    """Learned absolute positions (DETR's learned variant): concatenated column and row embeddings.

    ``forward(h, w) -> [1, h * w, d]`` (row-major, matching ``features.flatten(2)``).
    """

    def __init__(self, d_model: int, max_size: int = 64):
        super().__init__()
        if d_model % 2:
            raise ValueError("d_model must be even")
        self.col_embed = nn.Embedding(max_size, d_model // 2)
        self.row_embed = nn.Embedding(max_size, d_model // 2)
        nn.init.uniform_(self.col_embed.weight)
        nn.init.uniform_(self.row_embed.weight)

    def forward(self, h: int, w: int) -> Tensor:
        dev = self.col_embed.weight.device
        cols = self.col_embed(torch.arange(w, device=dev))  # [w, d/2]
        rows = self.row_embed(torch.arange(h, device=dev))  # [h, d/2]
        pos = torch.cat([cols.unsqueeze(0).expand(h, w, -1), rows.unsqueeze(1).expand(h, w, -1)], dim=-1)
        return pos.reshape(1, h * w, -1)
