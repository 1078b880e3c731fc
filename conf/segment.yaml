# Segmentation of a whole occupancy map (python -m boxmap.segment; boxmap.segmentation). The crop merge
# and the refinement are exploration's own: conf/mapping/ and conf/refine/.
defaults:
  - mapping: default
  - refine: default
  - _self_

segment:
  resolution: 0.14        # metres per pixel the network sees (the simulator's); the map is resampled to it
  stride_px: 32           # tile centres every this many pixels of that grid (crops are 128 px)
  threshold: 0.5          # room / door existence probability the network's boxes must reach
  complete: true          # the map is complete: non-free cells next to free space are walls
  wall_ring_m: 0.3        # ... within this distance of free space (farther: unknown, the outside)
  consolidate: true       # check the merged graph once against the whole map (rooms seen whole exact)
  shut_door_side: [3, 16] # measured openings this long (cells) split rooms (labels do not grow through
                          # them); null: none
  erode_m: 0.6            # seeds: free space farther than this from walls (the distance baseline's too)
  merge_ratio: 0.8        # rooms meeting through an opening this wide, relative to the narrower
                          # room (largest distance to a wall in each), are one room; 0: off
  network_seeds: true     # the network's rooms cut the seeds; false: the measured map alone (ablation)
