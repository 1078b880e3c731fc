# the paper's sizes: backbone 32/64/128/256, 4 + 4 transformer layers, M = 6 queries (~7.9 M parameters);
# only what differs from small.yaml
defaults:
  - small
  - _self_
name: paper
net:
  backbone_channels: [32, 64, 128, 256]
  d_model: 256
  num_encoder_layers: 4
  num_decoder_layers: 4
  dim_feedforward: 1024
  door_map: false           # the paper's pairwise door head only
  dropout: 0.1
  num_queries: 6
  decoder: paper
  query_init: random
  door_max_offset: 0.0
