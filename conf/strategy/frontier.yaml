# Frontier exploration (C3), boxmap.explore.strategies.FrontierStrategy: reward lam * gain - distance.
lam: 0.0                 # weight of the information gain (unknown pixels) against the distance (pixels)
sensor_radius_px: 64.0   # radius of the information gain
revisit_px: 2.0          # goals this near a past measurement are skipped
gain: visible            # visible (unknown pixels a ray reaches) | disk (every unknown pixel within range)
