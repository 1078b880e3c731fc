# the paper's label-free objective: L_TSDF (L2 + wall + diamond door) + L_IoU + L_Gate
_target_: boxmap.losses.BoxMapCriterion
mode: paper
gamma_px: ${model.gamma_px}
