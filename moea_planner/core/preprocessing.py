"""Map preprocessing: everything a plan on a map computes once, done up front.

A :class:`~.world.World` keeps what planning learns about its map in its cache (the
visibility graph of the shortest-path seed, the boundary copies of the nearest-point
queries, the free space's copies for segment tests, the safety operator's grid, the time an
erosion of its free space takes), so only the first plan on a map pays for it.
:func:`prepare_world` computes all of it when the map arrives instead (the node calls it in its
worker when a new map or obstacle set comes in), so that the first request is as fast as the
later ones. It is interruptible (``checkpoint``) and returns how long each part took.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

from .config import PlannerConfig
from .erosion import ErosionTimes
from .operators import SafetyGrid
from .seeding import warm_seeding
from .termination import Checkpoint, no_checkpoint
from .world import World


@dataclass(frozen=True)
class Preparation:
    """What :func:`prepare_world` did.

    Attributes:
        seconds: {part: wall time in seconds}, in the order the parts ran.
        total_s: their sum.
    """

    seconds: dict = field(default_factory=dict)

    @property
    def total_s(self) -> float:
        return float(sum(self.seconds.values()))


def prepare_world(world: World, config: PlannerConfig | None = None, *,
                  checkpoint: Checkpoint = no_checkpoint) -> Preparation:
    """Fill ``world``'s caches for plans with ``config`` (default: the paper's settings).

    ``checkpoint`` is called between and inside the parts; when it raises, the parts done so
    far stay cached and the rest is computed by the first plan that needs it.
    """
    config = (config or PlannerConfig()).validate()
    seconds: dict[str, float] = {}

    def timed(name: str, work) -> None:
        checkpoint()
        t0 = time.perf_counter()
        work()
        seconds[name] = time.perf_counter() - t0

    timed("seeding", lambda: warm_seeding(world, checkpoint))
    timed("boundary tiles", lambda: world.tiled_boundary(checkpoint))
    timed("free-space tiles", world.free_tiles)
    timed("safety grid", lambda: SafetyGrid.of(world, config.safety_grid))
    if config.seed_safest_path and config.safest_seed == "widest":
        erosions = ErosionTimes.of(world)
        if not len(erosions):
            timed("erosion timing", lambda: erosions.calibrate(checkpoint))
    return Preparation(seconds)
