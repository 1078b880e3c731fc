"""One exploration episode: measure, choose a goal, plan, move; repeat until the strategy is done.

The loop is shared by every strategy (paper §V-VI): the robot takes a laser measurement only when it
reaches a goal (and once at the start); between goals it follows an A* path on the map accumulated from
those measurements. Metrics:

* ``steps``: the paper's "total steps", the number of pixels traversed = cell-to-cell moves along the
  followed paths (a diagonal move counts one step, as an axis move);
* ``updates``: number of laser measurements integrated (the start counts as one);
* ``coverage``: share of the ground-truth free cells known free in the accumulated map at the end;
* ``memory_bytes``: the strategy's ``memory_bytes()`` when it has one (BoxMap: its graph), else the bytes of
  the accumulated grid.

A strategy may hand over the path to follow (:attr:`Decision.path`: the oracle's ground-truth paths, the
``compact`` graph strategies' paths on their own map); the robot follows it up to the first cell the ground
truth blocks (a wall, or a diagonal squeeze between two walls) and measures there. Otherwise the loop plans
A* on the accumulated map.

Noise (:class:`ExploreConfig`, all drawn from the episode's one generator, seeded by the episode's seed):
laser range noise (``noise_std``) and missed returns (``miss_prob``), :class:`boxmap.sim.Laser`; odometry
drift (``odom_noise``), :mod:`boxmap.sim.odometry`. With drift the episode keeps two poses: the true one
(:attr:`Episode.robot`, on the ground truth: the laser scans from it, the robot drives there and stops at
its walls) and the believed one (:attr:`Episode.odometry`): the accumulated map is built from the believed
pose, the strategies plan on it from the believed cell, and a planned path is driven as the same motion
from the true pose. The metrics compare the final map, in the believed frame, with the ground truth as they
are (what a robot gets). ``poses`` are the believed cells; ``pose_errors_m`` the drift at each measurement.

Each stop is recorded with its reason: ``done`` (the strategy has nothing left: no frontier, no
unvisited room), ``exhausted`` (frontiers remain, but only at goals already measured from: one more
measurement there cannot clear them), ``unreachable`` (goals remain but none can be reached on the known
map), ``max_updates``, ``max_steps``.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import asdict, dataclass, field
from typing import Protocol

import numpy as np

from boxmap.errors import PoseError
from boxmap.pathing import Path, astar, inflate
from boxmap.sim import GlobalMap, Laser, Odometry, Robot, free_coverage
from boxmap.world.grid import FREE, OCCUPIED, GridSpec
from boxmap.world.raster import Raster
from boxmap.world.worlds import largest_free_component

HOME_AREA_M2 = 16.8 * 16.8
"""Free area up to which the episode caps stand as configured: the generator's largest footprint (a home)."""
BEYOND_HOME_CANVAS_M2 = 1.5 * HOME_AREA_M2
"""Map canvas (grid rows x columns x resolution²) beyond which a strategy takes its world for larger than a
home: the generator's homes, margins included, stay under 330 m² (12 rooms); the ipa maps start at 570."""


@dataclass
class ExploreConfig:
    """Knobs of an episode (distances in pixels unless named otherwise)."""

    max_updates: int = 60
    max_steps: int = 5000
    robot_radius: float = 0.14
    """Metres; obstacles are inflated by ``ceil(robot_radius / resolution)`` pixels for planning."""
    unknown_traversable: bool = False
    beams: int = 360
    max_range: float = 9.0
    noise_std: float = 0.0
    """Laser range noise: standard deviation in metres (:class:`boxmap.sim.Laser`)."""
    miss_prob: float = 0.0
    """Laser missed returns: the probability that a beam gives no return."""
    odom_noise: float = 0.0
    """Odometry drift: the translation error's standard deviation as a fraction of the distance driven
    (0.01: 1 %), the heading's derived from it (:mod:`boxmap.sim.odometry`). 0: the robot knows its pose."""
    scale_caps: bool = True
    """Scale ``max_updates`` and ``max_steps`` with the free area of a world larger than a home
    (:meth:`for_world`)."""

    def inflation_px(self, resolution: float) -> int:
        return int(np.ceil(self.robot_radius / resolution - 1e-9))

    def for_world(self, world: Raster) -> ExploreConfig:
        """This config for ``world``: with ``scale_caps``, both caps multiplied by the world's free area over
        :data:`HOME_AREA_M2` where that exceeds 1 (an office of 30 homes' area gets 30 times the caps); the
        one place the caps follow the world's size."""
        area = float(np.count_nonzero(world.occupancy == FREE)) * world.spec.resolution ** 2
        scale = area / HOME_AREA_M2
        if not self.scale_caps or scale <= 1.0:
            return self
        return dataclasses.replace(self, max_updates=int(np.ceil(self.max_updates * scale)),
                                   max_steps=int(np.ceil(self.max_steps * scale)))


@dataclass
class Decision:
    """What a strategy chose: a goal cell, and what it looked at (for the pictures)."""

    goal: tuple[int, int] | None
    reason: str = ""
    candidates: list[tuple[float, float]] = field(default_factory=list)
    info: dict = field(default_factory=dict)
    path: np.ndarray | None = None
    """Optional ``int [N, 2]`` cells from the robot to ``goal`` to follow instead of A* on the accumulated map
    (the oracle plans on the ground truth); the robot still checks it against the ground truth."""


class Strategy(Protocol):
    """What the episode asks of a strategy. :meth:`reset` gets the map's size and resolution and the start,
    never the plan: the episode owns the world, the simulator and the metrics. A strategy that is meant to
    know the plan (the oracle, the ``*_gt`` variants, an ``"oracle"`` predictor: upper and lower bounds)
    says so with ``uses_ground_truth`` and is handed it by :func:`hand_ground_truth`."""

    name: str

    def reset(self, spec: GridSpec, rng: np.random.Generator, start: tuple[int, int]) -> None: ...

    def decide(self, state: EpisodeState) -> Decision: ...


def hand_ground_truth(strategy, world: Raster, true_pose=None) -> None:
    """``strategy.see_ground_truth(world, true_pose)`` after its reset when its ``uses_ground_truth`` is
    true (``true_pose()``: the robot's true cell, which differs from ``state.robot.cell`` under odometry
    drift); every other strategy never sees ``world``."""
    if getattr(strategy, "uses_ground_truth", False):
        strategy.see_ground_truth(world, true_pose)


@dataclass
class EpisodeState:
    """What a strategy may look at: the accumulated map, the pose, the latest scan, the history. All of it
    is what the robot believes: the map built from its believed poses, ``robot.cell`` its believed cell
    (:class:`boxmap.sim.Odometry`; the true pose when the odometry is exact)."""

    map: GlobalMap
    robot: Odometry
    last_local: np.ndarray
    inflation_px: int
    visited: list[tuple[int, int]]
    config: ExploreConfig


@dataclass
class Snapshot:
    """The state after one measurement update, for the progression figure."""

    update: int
    pose: tuple[int, int]
    grid: np.ndarray
    path: np.ndarray | None = None
    goal: tuple[int, int] | None = None
    candidates: list[tuple[float, float]] = field(default_factory=list)
    info: dict = field(default_factory=dict)
    """The strategy's :attr:`Decision.info` at this update (what the progression figure draws)."""


@dataclass
class EpisodeResult:
    plan: str
    strategy: str
    seed: int
    start: tuple[int, int]
    steps: int
    distance_m: float
    updates: int
    stop_reason: str
    coverage: float
    memory_bytes: int
    wall_s: float
    poses: list[tuple[int, int]]
    """The believed cell of each measurement (the true one without odometry drift)."""
    goals: list[tuple[int, int]]
    pose_errors_m: list[float] = field(default_factory=list)
    """Distance from the believed to the true position at each measurement, metres."""
    snapshots: list[Snapshot] = field(default_factory=list, repr=False)
    final_grid: np.ndarray | None = field(default=None, repr=False)
    """The accumulated occupancy map at the end (not in :meth:`to_json`)."""

    def to_json(self) -> dict:
        snaps, grid = self.snapshots, self.final_grid
        self.snapshots, self.final_grid = [], None
        try:
            d = asdict(self)
        finally:
            self.snapshots, self.final_grid = snaps, grid
        d.pop("snapshots")
        d.pop("final_grid")
        d["start"] = list(self.start)
        d["poses"] = [list(p) for p in self.poses]
        d["goals"] = [list(g) for g in self.goals]
        return d


def free_prefix(path: np.ndarray, occupancy: np.ndarray) -> np.ndarray:
    """The cells of ``path [N, 2]`` up to the first one the robot cannot enter on ``occupancy``: a wall cell
    or a diagonal move between two wall cells (the robot stops in front of what blocks it)."""
    if len(path) < 2:
        return path
    wall = occupancy == OCCUPIED
    a, b = path[:-1], path[1:]
    blocked = wall[b[:, 0], b[:, 1]] | (wall[a[:, 0], b[:, 1]] & wall[b[:, 0], a[:, 1]])
    if not blocked.any():
        return path
    return path[: int(np.argmax(blocked)) + 1]


def sample_start(world: Raster, rng: np.random.Generator, inflation_px: int = 0) -> tuple[int, int]:
    """A random free cell clear of walls by ``inflation_px`` (the robot must fit there), in the largest
    connected free space (a map's closed-off pockets are no place to start from)."""
    main = largest_free_component(world.occupancy)
    ok = main & ~inflate(world.occupancy, inflation_px)
    cells = np.argwhere(ok)
    if len(cells) == 0:
        cells = np.argwhere(main)
    if len(cells) == 0:
        raise PoseError(f"plan {world.spec}: no free cell to start from")
    r, c = cells[int(rng.integers(len(cells)))]
    return int(r), int(c)


class Episode:
    """The dynamics of one episode, the one place they live: measure, then per decision plan, move, measure.

    The robot is placed at construction (``start``, or a free cell drawn from ``rng``); :meth:`reset` takes
    the first measurement and :meth:`step` carries out one :class:`Decision`. Both return the stop reason
    (module docstring) when the episode must end, else None. :func:`run_episode` loops over them with a
    strategy; :class:`boxmap.explore.env.ExplorationEnv` drives them from its actions.

    ``on_measurement(prev_grid, scan_local, pose)``, when given, is called at each measurement with the
    accumulated map before it, the scan's world-frame local map and the robot cell.
    """

    def __init__(self, world: Raster, rng: np.random.Generator, config: ExploreConfig | None = None, *,
                 start: tuple[int, int] | None = None, keep_snapshots: bool = False, on_measurement=None):
        self.world, self.rng = world, rng
        self.config = cfg = (config or ExploreConfig()).for_world(world)
        self.inflation_px = cfg.inflation_px(world.spec.resolution)
        self.start = start if start is not None else sample_start(world, rng, self.inflation_px)
        res = world.spec.resolution
        self.robot = Robot(world.occupancy, self.start, resolution=res)
        """The true robot, on the ground truth."""
        self.odometry = Odometry(self.start, world.occupancy.shape, cfg.odom_noise, res, rng)
        """What the robot believes of its pose."""
        self.laser = Laser(beams=cfg.beams, max_range=cfg.max_range, noise_std=cfg.noise_std, resolution=res,
                           miss_prob=cfg.miss_prob)
        self.map = GlobalMap(world.occupancy.shape)
        self.keep_snapshots = keep_snapshots
        self.on_measurement = on_measurement
        self.poses: list[tuple[int, int]] = []
        self.goals: list[tuple[int, int]] = []
        self.pose_errors_m: list[float] = []
        self.snapshots: list[Snapshot] = []
        self.last_path: Path | None = None
        """The path followed by the last :meth:`step` that moved the robot."""
        self.state = EpisodeState(self.map, self.odometry, np.zeros(world.occupancy.shape, np.uint8),
                                  self.inflation_px, self.poses, cfg)

    def reset(self) -> str | None:
        """The first measurement, at the start (call once, before :meth:`step`)."""
        return self._measure()

    def step(self, decision: Decision) -> str | None:
        """Follow the path to ``decision.goal`` (its own path, else A* on the accumulated map) and measure
        there. Ends the episode without moving when there is no goal, no path or the path would pass
        ``max_steps``; after the measurement, when it is the ``max_updates``-th."""
        snap = self.snapshots[-1] if self.keep_snapshots else None
        if snap is not None:
            snap.candidates = decision.candidates
            snap.info = decision.info
        if decision.goal is None:
            return decision.reason or "done"
        path = self._plan(decision)
        if path is None:  # strategies choose reachable goals; this one is not: say so rather than spin
            return "unreachable"
        if self.robot.steps + path.steps > self.config.max_steps:
            return "max_steps"
        self._move(path.cells)
        self.last_path = path
        self.goals.append(tuple(int(v) for v in decision.goal))
        if snap is not None:
            snap.path, snap.goal = path.cells, self.goals[-1]
        return self._measure()

    def _plan(self, decision: Decision) -> Path | None:
        """The path to follow, in the believed frame (the ground truth's free prefix of a handed-over path
        when the odometry is exact; with drift the check happens where the robot drives, :meth:`_move`)."""
        if decision.path is not None:
            cells = np.asarray(decision.path, dtype=np.int64)
            if not self.odometry.drifts:
                cells = free_prefix(cells, self.world.occupancy)
            return Path(cells=cells, cost=float("nan"))
        return astar(self.map.grid, self.odometry.cell, decision.goal,
                     unknown_traversable=self.config.unknown_traversable, inflation_px=self.inflation_px)

    def _move(self, cells: np.ndarray) -> None:
        """Drive the planned ``cells`` on the ground truth (with drift: the same motion from the true pose,
        up to the first cell that blocks) and integrate the odometry."""
        if self.odometry.drifts:
            cells = free_prefix(self.odometry.true_path(cells, self.robot.cell), self.world.occupancy)
        d0 = self.robot.distance_m
        self.robot.follow(cells)
        self.odometry.moved(cells, self.robot.distance_m - d0)

    def _measure(self) -> str | None:
        true = self.robot.cell
        _, local = self.laser.scan_world(self.world.occupancy, (true[1] + 0.5, true[0] + 0.5), rng=self.rng)
        local = self.odometry.to_belief(local, true)
        pose = self.odometry.cell
        self.pose_errors_m.append(self.odometry.error_px(true) * self.world.spec.resolution)
        if self.on_measurement is not None:
            self.on_measurement(self.map.grid, local, pose)
        self.map.integrate(local)
        self.poses.append(pose)
        self.state.last_local = local
        if self.keep_snapshots:
            self.snapshots.append(Snapshot(self.map.n_updates, pose, self.map.grid.copy()))
        return "max_updates" if self.map.n_updates >= self.config.max_updates else None

    @property
    def coverage(self) -> float:
        """Share of the ground-truth free cells known free in the accumulated map."""
        return float(free_coverage(self.map.grid, self.world.occupancy))

    def result(self, strategy, stop: str, *, seed: int, plan_name: str, wall_s: float) -> EpisodeResult:
        """The :class:`EpisodeResult` of this episode, ended for ``stop``."""
        mem = strategy.memory_bytes() if hasattr(strategy, "memory_bytes") else self.map.memory_bytes
        return EpisodeResult(
            plan=plan_name, strategy=strategy.name, seed=seed, start=self.start, steps=self.robot.steps,
            distance_m=self.robot.distance_m, updates=self.map.n_updates, stop_reason=stop,
            coverage=self.coverage, memory_bytes=int(mem), wall_s=wall_s, poses=self.poses,
            goals=self.goals, pose_errors_m=self.pose_errors_m, snapshots=self.snapshots,
            final_grid=self.map.grid.copy(),
        )


def run_episode(
    world: Raster,
    strategy: Strategy,
    *,
    seed: int = 0,
    start: tuple[int, int] | None = None,
    config: ExploreConfig | None = None,
    plan_name: str = "",
    keep_snapshots: bool = True,
    on_measurement=None,
) -> EpisodeResult:
    """Run one episode of ``strategy`` on ``world`` from ``start`` (default: a random free cell by seed).

    ``on_measurement(prev_grid, scan_local, pose)``, when given, is called at each measurement with the
    accumulated map before it, the scan's world-frame local map and the robot cell (how the training data
    is cut from episodes).
    """
    rng = np.random.default_rng(seed)
    episode = Episode(world, rng, config, start=start, keep_snapshots=keep_snapshots,
                      on_measurement=on_measurement)
    strategy.reset(world.spec, rng, episode.start)
    hand_ground_truth(strategy, world, lambda: episode.robot.cell)
    t0 = time.perf_counter()
    stop = episode.reset()
    while stop is None:
        stop = episode.step(strategy.decide(episode.state))
    return episode.result(strategy, stop, seed=seed, plan_name=plan_name, wall_s=time.perf_counter() - t0)
