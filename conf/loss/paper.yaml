# the paper's label-free objective: L_TSDF (L2 + wall + diamond door) + L_IoU + L_Gate
# (weights and the rest from matched.yaml)
defaults:
  - matched
  - _self_
mode: paper
