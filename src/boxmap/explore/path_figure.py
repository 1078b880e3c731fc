"""``python -m boxmap.explore.path_figure MAP RUN --out PNG``: one run of ``python -m boxmap.explore`` drawn
over its world, in metres: the free space, the measurements in order, the start, the run's numbers."""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from boxmap import cli
from boxmap.errors import BoxMapError
from boxmap.explore.plots import pyplot, save_figure
from boxmap.world.grid import FREE
from boxmap.world.worlds import as_world, read_world


def path_figure(world, episode: dict, title: str, out: str | Path) -> Path:
    """The figure of ``episode`` (an ``episode.json`` of ``python -m boxmap.explore``) on ``world``."""
    plt = pyplot()
    res = world.spec.resolution
    h, w = world.occupancy.shape
    fig, ax = plt.subplots(figsize=(9, 5.6))
    ax.imshow(np.where(world.occupancy == FREE, 1.0, 0.25), cmap="gray", vmin=0, vmax=1,
              extent=(0, w * res, h * res, 0))
    poses = (np.asarray(episode["poses"], float).reshape(-1, 2) + 0.5) * res
    ax.plot(poses[:, 1], poses[:, 0], "-", color="tab:blue", lw=1.2,
            label="measurement order (straight segments)")
    ax.plot(poses[:, 1], poses[:, 0], "o", color="tab:orange", ms=3, label=f"measurements ({len(poses)})")
    ax.plot(poses[0, 1], poses[0, 0], "*", color="tab:red", ms=14, label="start")
    m = episode.get("metrics", {})
    recall = "" if m.get("room_recall") is None else f", room recall {m['room_recall']:.2f}"
    ax.set_title(f"{title}\n{episode['steps']} steps, {episode['updates']} updates, coverage "
                 f"{m.get('coverage', float('nan')):.3f}{recall}", fontsize=10)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="lower right", fontsize=8)
    return save_figure(fig, plt, out)


def main(argv: Sequence[str] | None = None) -> int:
    p = cli.parser("python -m boxmap.explore.path_figure",
                   "Draw a run of python -m boxmap.explore over its world (metres).")
    p.add_argument("plan", help="the --plan of the run (plan file or ROS map YAML)")
    p.add_argument("run", help="the run's --out folder (holds episode.json)")
    p.add_argument("--title", default="", help="figure title (default: strategy on plan)")
    p.add_argument("--out", required=True, help="output PNG")
    args = p.parse_args(argv)
    path = Path(args.run) / "episode.json"
    try:
        episode = json.loads(path.read_text())
    except (OSError, ValueError) as e:
        raise BoxMapError(f"{path}: cannot read the run: {e}") from None
    world = as_world(read_world(args.plan))
    title = args.title or (f"{episode.get('strategy', '?')} on {Path(args.plan).stem} "
                           f"(seed {episode.get('seed')})")
    print(f"wrote {path_figure(world, episode, title, args.out)}")
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
