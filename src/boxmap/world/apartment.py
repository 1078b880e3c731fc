"""Apartments of small rooms: the home generator widened to the closets, toilets and baths of real plans.

The home generator (:mod:`boxmap.world.generate`) draws rooms of at least 2 m a side and sizes the footprint
for 9-20 m² per room: its rooms have a median area of about 13 m² and none is under 4 m². The R2V sample
of real apartments (``../shared/data/r2v``, as :mod:`boxmap.world.formats.r2v` reads it) has a median room
of about 2 m², two rooms in three under 4 m² (closets and toilets of about 0.9 m², baths and washrooms of
about 1.8 m²) beside bedrooms and living rooms of 8-15 m². :data:`APARTMENT` keeps the home generator's
construction (slicing footprint, L/T rooms, a door tree) and lets leaves shrink to 0.8 m a side in a
footprint sized for 2-6 m² per room, which gives a median room of about 3.7 m² with half of them under
4 m² (``docs/results.md``, "Apartments of small rooms").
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
"""Room counts of the apartments of the held-out crops (``predict score --generator apartment``) and of the
training mix (the R2V sample's readable plans hold 6.4 rooms on average)."""
