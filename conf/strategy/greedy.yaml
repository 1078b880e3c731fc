# BoxMap Greedy (C1), boxmap.explore.strategies.GreedyStrategy: the nearest unvisited room on the nav graph.
# The settings of every graph strategy (rh and hybrid start from these). Their topo_kwargs and
# refine_kwargs are the mapping/ and refine/ groups; the predictor comes from eval.predictor.
planner: greedy            # greedy (nearest room) | rh (first room of the shortest tour)
input_mode: graph          # network channel 0: graph (rendered graph) | occupancy (accumulated map)
alpha: 0.8                 # room position between its centroid (0) and its entry door (1)
max_frontier_tries: 2      # frontier fallback goals per room
revisit_px: 2.0            # cells this near a past measurement are no goals
max_exact: 12              # rooms up to which the tour is exact (Held-Karp), else nearest neighbour
seen_share: 0.8            # a box of an entered multi-box room is visited once this share is known free
refine: true               # snap the network's rooms and doors onto the measured map
exact_visited: true        # rooms measured whole count as visited
exact_scan_share: 0.5      # paper/compact: exact only when this share of the box is free in the scan itself
exact_ring_share: 0.7      # ... and, for a room not entered yet, this share of the ring around it measured there
keep_seen_doors: true      # paper/compact: a stored door a crop sees and does not predict again stays
junction_goals: true       # measure an L/T room where its boxes cross
frontier_near_px: 8.0      # the frontier fallback only takes frontiers this near the room (null: any)
reach_near_px: null        # last fallback: the reachable cell this near a room A* cannot reach (null: none)
finish_frontiers: true     # with no room left, look at the open frontiers before stopping
frontier_reach_px: 0       # a finishing frontier A* cannot reach is looked at from the reachable cell this near (0: off)
tour_frontiers: true       # open frontiers compete with the rooms during the tour
tour_frontier_weight: 1.0  # ... at this weight on their path length
finish_lam: 0.05           # information-gain weight of the finishing frontiers' reward
finish_known_share: 0.95   # a room box hides its frontiers once this share of it is known
known_on_scan: true        # paper/compact: a box the robot stands in hides the scan's frontiers in it once the scan knows finish_known_share
finish_edge_px: 0.0        # frontiers this far inside a room box's edge still count
finish_fringe_px: 0.0      # a frontier this near a room box measured from inside, seen from there, is explained (0: off)
final_refine: true         # the final map is the graph checked once against the accumulated map
final_kwargs: {}           # keywords of TopoGraph.consolidated
drop_unreachable: true     # paper: rooms out of reach at the stop that measured walls seal off leave the final map
memory: graph              # grid: the accumulated map is kept whatever the mode (Hybrid's input)
mode: grid                 # the map each step reads: grid | paper | compact (eval.mode sets it)
check_view: merged         # paper/compact door check: merged (rendered graph + scan) | scan
refine_view: merged        # paper/compact refinement on the crop of: merged (rendered graph + scan) | scan
local_frontiers: true      # paper/compact: a room's frontier fallback on the rendered graph + scan
graph_frontiers: true      # paper/compact: frontiers of the rendered graph + scan (false: the paper's stop)
open_drawn_walls: false    # paper/compact: a wall drawn where the scan saw free space reach a box edge, no wall: frontier kept
frontier_memory: true      # paper/compact: keep open frontiers seen earlier until explained
                           # (true | false | beyond_home: in worlds larger than a home only)
remember_hypothesised: true   # ... and the scan's frontiers inside rooms predicted, not entered yet
