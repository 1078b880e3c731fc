# matched warm start, then the TSDF terms take over
_target_: boxmap.losses.BoxMapCriterion
mode: hybrid
gamma_px: ${model.gamma_px}
