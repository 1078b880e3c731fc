# DETR-style Hungarian-matched box loss on room and door boxes (the default: it learns; docs/design.md).
# The loss weights of every objective live here: paper.yaml and hybrid.yaml hold only their differences.
_target_: boxmap.objectives.losses.BoxMapCriterion
mode: matched
gamma_px: ${model.gamma_px}
weights:
  l2: 1.0
  wall: 1.0
  door: 1.0
  # the paper adds L_TSDF + L_IoU + L_Gate 1:1:1; our TSDF is divided by gamma (4 px), so with the paper's
  # TSDF in pixels that is 1 : 1/gamma^2 : 1/gamma^2 here (at 1:1:1 one box over the whole free space
  # costs less than the rooms: docs/results.md, "The label-free objective: its weights")
  iou: 0.0625
  gate: 0.0625
  match_l1: 5.0
  match_giou: 2.0
  match_ce: 1.0
  match_door_l1: 5.0
  match_door_giou: 2.0
  match_door_ce: 1.0
  door_map_heat: 1.0      # the dense door head's (model.net.door_map=true; 0 without one)
  door_map_l1: 5.0
  door_map_giou: 2.0
  match_aux: 1.0          # DETR auxiliary losses of the earlier decoder layers (room terms, weighted as above)
# the paper's wall term l_tsdf,W: over every non-free pixel (nonfree: walls and the outside alike) or over
# the walls only (band: non-free pixels within gamma of free space, interior walls included)
wall_region: nonfree
# compute the inactive terms too, without gradient, to log them (costs a little time)
log_all: true
# door pairs are ~90% negatives: weight them down (DETR's eos_coef idea)
door_neg_weight: 0.1
