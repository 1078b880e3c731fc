# The thresholds of the topological graph Ĝ^topo (boxmap.mapping.topo.TopoGraph, whose docstring gives
# the update steps they belong to); the graph strategies' topo_kwargs.
crop_size: 128                 # side of a prediction's crop (pixels)
iou_match: 0.5                 # a new room box matches a stored one (and duplicates merge) at this IoU ...
nms_iomin: 0.95                # ... or when one lies inside the other for this share of the smaller
snap_px: 4                     # room edges snap onto an observed wall within this distance ...
snap_min_share: 0.5            # ... when this share of the edge's side shows it
snap_min_seen: null            # ... or of the cells seen beyond it, once this share is wall (null: off)
split_share: 0.0               # cut boxes along observed walls crossing this share of them (0: off)
door_iou_match: 0.3            # a new door matches a stored one at this IoU
forget_visible: 0.9            # an unmatched stored box this much inside the crop is dropped
door_forget_visible: 0.9       # ... and an unmatched stored door (above 1: doors are not dropped for it)
same_room_overlap_px: 0.5      # two boxes overlapping this wide in both axes ...
same_room_min_free: 0.9        # ... with this share of the overlap seen free are one room
door_check_ext_px: 2           # the door check's region: the door box extended this far across
min_side_px: 2.0               # boxes thinner than this are dropped
max_occupied_share: 0.5        # a box with more of its known cells occupied is contradicted ...
min_known_share: 0.25          # ... once this share of it is known
keep_measured: 0.7             # with the scan (paper/compact): a stored box a scan showed free for this share (null: off)
keep_measured_side_px: 6.0     # ... keeps its part outside a new prediction that leaves it out, sides this long
door_rings: true               # the rendering walls open door boxes in too (false: only room boxes; a door into no room ends in unknown)
room_walls: true               # the rendering draws a wall where the boxes of two rooms meet, but in open doors
