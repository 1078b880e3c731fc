"""``python -m boxmap.evaluate [key=value ...]``: the paper's exploration evaluation (Table I, Figs. 4, 6).

Every requested strategy runs on every plan from ``eval.n_starts`` random starts (the same starts for
every strategy: the start of episode ``(plan k, start j)`` is drawn from seed
``eval.seed * 1_000_000 + 1000 k + j``). Plans are the generated test split (generator seeds
``1_100_000 + k``, :data:`boxmap.world.plans.SPLITS`, ``eval.n_rooms`` rooms) or the files of the folder
``eval.plans`` (any supported format, sorted, the first ``eval.n_plans``). Metrics:
:mod:`boxmap.explore.metrics`. Examples::

    python -m boxmap.evaluate eval.n_plans=3 eval.n_starts=1 out=/tmp/eval_small
    python -m boxmap.evaluate eval.plans=../shared/data/rplan/houseganpp_json eval.n_starts=1 \\
        out=/tmp/eval_rplan
    python -m boxmap.evaluate eval.strategies=[greedy,frontier] eval.workers=2 eval.weights=PATH out=DIR
    python -m boxmap.evaluate eval.strategies=[greedy] eval.strategies_cfg.greedy.alpha=0.6 \
        eval.mapping.iou_match=0.4 +eval.strategy_kwargs.greedy.final_refine=false out=DIR

Strategy settings: ``conf/strategy/<name>.yaml`` (at ``eval.strategies_cfg.<name>``), the graph's thresholds
``conf/mapping/`` (``eval.mapping``) and refinement ``conf/refine/`` (``eval.refine``), then
``eval.strategy_kwargs.<name>`` on top (:mod:`boxmap.explore.settings`).

Writes into ``out``:

* ``episodes/<plan>_<start>_<strategy>.json``: one file per finished episode (metrics and trajectory); a
  rerun into the same ``out`` skips the episodes found there (delete the folder to recompute, e.g. after
  changing the weights);
* ``episodes.csv``: one row per episode of this configuration;
* ``summary.json``: ``{"strategies": {name: {"steps", "updates", "memory_bytes", "ssim", "hamming",
  "room_recall", "room_precision", "coverage", "episodes"}}, "mode", "plans", "n_starts"}`` (means over
  the episodes; room recall and precision are None for methods whose final map has no rooms);
* ``details.json``: ratios (greedy / frontier, each / oracle), standard deviations, stop reasons, the config;
* ``table.md``: Table I's layout; ``violin.png``: steps and updates (Fig. 6);
* ``progression_<strategy>.png``: the first episode of each strategy, Fig. 4-like;
* with ``eval.pareto=true``: ``pareto.json`` and ``pareto.png``, Greedy with the network at each
  existence threshold, with no network boxes and with ground-truth boxes (steps against room recall and
  SSIM).
"""

from __future__ import annotations

import sys

import hydra
from hydra.errors import HydraException

from boxmap import cli
from boxmap.configs import CONF_DIR
from boxmap.errors import BoxMapError
from boxmap.evaluation.run import evaluate


def _hydra_main():
    @hydra.main(version_base="1.3", config_path=CONF_DIR, config_name="evaluate")
    def main(cfg):
        try:
            evaluate(cfg)
        except BoxMapError as err:
            print(f"error: {err}", file=sys.stderr)
            sys.exit(2)
        except HydraException as err:  # raised inside a _target_ Hydra built: a BoxMapError is its cause
            if cli.boxmap_error_of(err) is None:
                raise
            print(f"error: {cli.boxmap_error_of(err)}", file=sys.stderr)
            sys.exit(2)
        except FileNotFoundError as err:
            print(f"error: {err.filename}: {err.strerror}", file=sys.stderr)
            sys.exit(2)

    return cli.run_hydra(main, "conf/evaluate.yaml")


if __name__ == "__main__":
    sys.exit(_hydra_main())
