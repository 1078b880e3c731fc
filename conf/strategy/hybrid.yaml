# Hybrid (C5), boxmap.explore.strategies.HybridStrategy: RH on graphs predicted from the accumulated map,
# which it keeps (M1 counts the grid); otherwise the greedy settings.
defaults:
  - greedy
  - _self_

planner: rh
input_mode: occupancy
memory: grid
