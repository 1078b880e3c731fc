# Exploration evaluation: `python -m boxmap.evaluate [eval.key=value ...] [out=DIR]`
# (paper §VI: 41 five-room test plans x 3 random starts, every strategy, the shipped model)
defaults:
  - strategy@eval.strategies_cfg.greedy: greedy   # the settings of each strategy (conf/strategy/)
  - strategy@eval.strategies_cfg.rh: rh           # (greedy_gt and rh_gt read greedy's and rh's)
  - strategy@eval.strategies_cfg.hybrid: hybrid
  - strategy@eval.strategies_cfg.frontier: frontier
  - strategy@eval.strategies_cfg.frontier_nn: frontier_nn
  - strategy@eval.strategies_cfg.oracle: oracle
  - mapping@eval.mapping: default     # the graph's thresholds: the graph strategies' topo_kwargs
  - refine@eval.refine: default       # refinement: the graph strategies' refine_kwargs
  - _self_

eval:
  plans: null            # a folder of plan files of any supported format; null: generated test plans
  plans_split: all       # a folder's files: all | train | val | test (a stable hash of each file's path)
  split: test            # generated plans: test (seeds 1_100_000 + k) or val (1_000_000 + k, for tuning)
  n_plans: 41            # generated: the first n of the split; folder: its first n files
  n_rooms: 5             # rooms of the generated plans
  generator: home        # generated plans: home (RPLAN-like) | apartment (small rooms) | office (corridors lined with offices)
  n_starts: 3            # random starts per plan (the same for every strategy)
  strategies: [greedy, rh, frontier, frontier_nn, hybrid, oracle]   # also: greedy_gt, rh_gt
  weights: null          # weights file or Lightning checkpoint; null: boxmap/assets/boxmap_small.pt
  predictor: model       # model | oracle (ground-truth crop boxes) | none (no boxes: measurements alone)
  mode: grid             # graph strategies (greedy, rh, hybrid's graph part): paper | compact | grid
  threshold: 0.5         # existence probability of kept boxes
  views: 2               # mirror images each crop is predicted in, the boxes fused: 1 | 2 | 4 | 8 (boxmap.model.tta)
  workers: 1             # parallel episode processes (each loads the model)
  torch_threads: 1       # torch threads per process (batch-1 inference is fastest on one)
  seed: 0                # base of the start seeds
  figures: true          # progression_<strategy>.png of the first episode of each strategy
  progress: true
  min_frontier: 5        # frontier length (cells) that counts, for every strategy that uses frontiers
  pareto: false          # after the evaluation: Greedy with the network at each pareto threshold, with
                         # no boxes and with ground-truth boxes -> out/pareto.json, out/pareto.png
  pareto_thresholds: [0.3, 0.5, 0.7, 0.9]   # existence thresholds of the network's points
  explore:               # boxmap.explore.episode.ExploreConfig
    max_updates: 60
    max_steps: 5000
  # settings: eval.strategies_cfg.greedy.alpha=0.6, eval.mapping.iou_match=0.4, eval.refine.snap_px=3;
  # per-strategy overrides on top (keyword dicts updated key by key), e.g.
  # +eval.strategy_kwargs.greedy.final_refine=false or +eval.strategy_kwargs.rh.topo_kwargs.iou_match=0.4
  strategy_kwargs: {}
out: runs/eval/default
hydra:
  run:
    dir: ${out}/hydra
  output_subdir: null
  job:
    chdir: false
