# matched warm start, then the TSDF terms take over (weights and the rest from matched.yaml)
defaults:
  - matched
  - _self_
mode: hybrid
hybrid_switch_step: 1000
hybrid_fade_steps: 1000
hybrid_floor: 0.1
