"""Apartments of small rooms: the home generator widened to the closets, toilets and baths of real plans.

The home generator (:mod:`boxmap.world.generate`) draws rooms of at least 2 m a side in a footprint sized
for 9-20 m² per room; real apartments (the R2V sample) hold many rooms far smaller than that.
:data:`APARTMENT` keeps the home generator's construction (slicing footprint, L/T rooms, a door tree) and
lets leaves shrink to 0.8 m a side in a footprint sized for 2-6 m² per room. The room-area distributions of
both generators and of the R2V sample are measured in ``docs/results.md``, "Apartments of small rooms".
"""

from __future__ import annotations

import dataclasses

from boxmap.world.floorplan import Floorplan
from boxmap.world.generate import GeneratorConfig, generate
from boxmap.world.grid import DEFAULT_RESOLUTION

APARTMENT = GeneratorConfig(min_room=0.8, room_area=(2.0, 6.0))
"""The home generator's parameters with small rooms allowed."""


def random_apartment(seed: int, n_rooms: int = 8, resolution: float = DEFAULT_RESOLUTION) -> Floorplan:
    """An apartment of ``n_rooms`` rooms (1-12) drawn from ``seed`` with :data:`APARTMENT`."""
    plan = generate(seed, n_rooms, APARTMENT, resolution=resolution)
    return dataclasses.replace(plan, name=f"apt-{seed}-{n_rooms}", meta={**plan.meta, "source": "apartment"})


APARTMENT_ROOMS = (5, 10)
"""Room counts of the apartments of the held-out crops (``predict score --generator apartment``); a training
mix names its own (``data.mix_generated.n_rooms``, else the home plans' counts)."""
