# The oracle, boxmap.explore.strategies.OracleStrategy: the shortest measurement tour on the ground truth.
max_exact: 12            # rooms up to which the tour is exact, else nearest neighbour
