# Refinement of a crop prediction on the measured crop (boxmap.mapping.refine.refine_prediction and the
# keywords it passes to snap_box and snap_doors); the graph strategies' refine_kwargs.
whole_rooms: true          # rooms the measured walls close become exact rooms
behind_doors: true         # rooms behind measured openings get boxes
min_seen_free: 0.05        # predicted rooms with less of them seen free are dropped
mend: true                 # mend wall gaps before finding closed rooms
snap_px: 4                 # snap_box: each edge moves at most this far onto a wall ...
min_share: 0.5             # ... when this share of the edge's side shows it ...
min_side: 2.0              # ... unless the box would get thinner than this (pixels)
min_seen: 0.1              # ... the share of the cells seen beyond the edge, once this share of the edge is wall
                           # (null: the share of the whole edge)
max_door_shift: 6          # snap_doors: a network door this near a measured opening is that door
door_side: [3, 12]         # length range of a measured opening (pixels)
max_wall: 3                # thickest wall an opening is found in (pixels)
min_known: 0.9             # keep_unmeasured: a door with no opening near it stays while less than ...
keep_unmeasured: false     # ... this share of its neighbourhood is measured
