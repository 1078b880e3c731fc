"""BoxMapNet: CNN backbone, encoder-decoder transformer and room / door heads (paper Sec. III-A)."""

from boxmap.model.backbone import Backbone
from boxmap.model.boxmap import (
    PRESETS,
    QUERY_PARAMS,
    BoxMapNet,
    build_boxmap_net,
    count_parameters,
    load_weights,
)
from boxmap.model.heads import MLP, DoorHead, RoomHead, reference_boxes
from boxmap.model.transformer import (
    Attention,
    DecoderLayer,
    EncoderLayer,
    PositionEmbeddingLearned,
    Transformer,
)

__all__ = [
    "Backbone",
    "BoxMapNet",
    "PRESETS",
    "build_boxmap_net",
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
