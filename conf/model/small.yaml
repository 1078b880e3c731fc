# ~1 M parameters: fast on CPU (the prototype sizes of docs/design.md)
_target_: boxmap.training.BoxMapLitModule
name: small
gamma_px: 4.0
image_every_n_steps: 200
pretrained: null     # weights to start from: a file, a checkpoint or "shipped"
new_head_lr_factor: 3.0   # lr multiple of a head the pretrained weights lack (the door map)
train_only: []           # parameter-name prefixes to train, the rest frozen (e.g. [door_map_head.])
net:
  _target_: boxmap.model.BoxMapNet
  in_channels: 2
  input_size: 128
  backbone_channels: [16, 32, 64, 128]
  d_model: 128
  nhead: 8
  num_encoder_layers: 2
  num_decoder_layers: 2
  dim_feedforward: 256
  dropout: 0.0
  num_queries: 10           # crops hold up to 10 room boxes
  decoder: detr
  query_init: spread
  aux_outputs: true         # DETR auxiliary decoding losses on the earlier decoder layer(s) (loss match_aux)
  door_max_offset: 0.03     # doors may shift up to ~4 px across the wall
  door_size_range: [0.04, 0.09]   # 0.7-1.6 m doors
  door_map: true            # also the dense direct door head (boxmap.model.door_map); false: the pairwise head only
  door_map_stride: 8        # ... reading the backbone at this stride
  door_map_channels: 64
  door_map_stem_channels: 32  # >0: the door map also reads the input through its own convolutions
optimizer:
  _target_: torch.optim.AdamW
  _partial_: true
  lr: 3.0e-4
  weight_decay: 1.0e-4
scheduler:
  _target_: boxmap.training.schedules.warmup_cosine
  _partial_: true
  total_steps: ${trainer.max_steps}
  warmup_steps: 100
  min_factor: 0.05
