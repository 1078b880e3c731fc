# BoxMap RH (C2), boxmap.explore.strategies.RHStrategy: the first room of the shortest tour over all
# unvisited rooms; otherwise the greedy settings.
defaults:
  - greedy
  - _self_

planner: rh
