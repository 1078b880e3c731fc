# Frontier exploration with the gain counted on the network's completion (C4),
# boxmap.explore.strategies.FrontierNNStrategy; the predictor comes from eval.predictor.
lam: 0.2                 # weight of the completed-map gain against the distance
sensor_radius_px: 64.0   # radius of the gain
revisit_px: 2.0          # goals this near a past measurement are skipped
min_gain: 20.0           # frontiers with less completed-map gain (pixels) are no candidates (0: all)
