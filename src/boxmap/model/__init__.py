"""BoxMapNet: CNN backbone, encoder-decoder transformer and room / door heads (paper Sec. III-A)."""

from boxmap.model.backbone import Backbone
from boxmap.model.boxmap import BoxMapNet, count_parameters
from boxmap.model.heads import MLP, DoorHead, RoomHead, reference_boxes
from boxmap.model.transformer import (
    Attention,
    DecoderLayer,
    EncoderLayer,
    PositionEmbeddingLearned,
    Transformer,
)
from boxmap.model.weights import QUERY_PARAMS, load_weights

__all__ = [
    "Backbone",
    "BoxMapNet",
    "count_parameters",
    "load_weights",
    "QUERY_PARAMS",
    "MLP",
    "DoorHead",
    "RoomHead",
    "reference_boxes",
    "Attention",
    "DecoderLayer",
    "EncoderLayer",
    "PositionEmbeddingLearned",
    "Transformer",
]
