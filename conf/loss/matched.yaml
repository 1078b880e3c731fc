# DETR-style Hungarian-matched box loss on room and door boxes (the default: it learns; DESIGN.md)
_target_: boxmap.losses.BoxMapCriterion
mode: matched
gamma_px: ${model.gamma_px}
