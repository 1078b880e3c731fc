# matched warm start, then the TSDF terms take over
_target_: boxmap.objectives.losses.BoxMapCriterion
mode: hybrid
gamma_px: ${model.gamma_px}
weights:
  l2: 1.0
  wall: 1.0
  door: 1.0
  iou: 1.0
  gate: 1.0
  match_l1: 5.0
  match_giou: 2.0
  match_ce: 1.0
  match_door_l1: 5.0
  match_door_giou: 2.0
  match_door_ce: 1.0
  match_aux: 1.0          # DETR auxiliary losses of the earlier decoder layers (room terms, weighted as above)
# compute the inactive terms too, without gradient, to log them (costs a little time)
log_all: true
# door pairs are ~90% negatives: weight them down (DETR's eos_coef idea)
door_neg_weight: 0.1
hybrid_switch_step: 1000
hybrid_fade_steps: 1000
hybrid_floor: 0.1
