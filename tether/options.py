"""Options that cross stages: what the airframe tells the planner.

Planning knows nothing of airframes and the flight knows nothing of planner options; the
application joins them here (the ``flyable`` planner's turn radius comes from the airframe's
guidance).
"""

from __future__ import annotations

import dataclasses

from flightsim.airframes import get_airframe
from flightsim.pilots import corner_radius_m
from planning.api import PlanOptions


def with_corner_radius(
    options: PlanOptions, airframe: str, speed_mps: float, where: str = "uav.airframe"
) -> PlanOptions:
    """``options`` with the flyable planner's turn radius filled from ``airframe`` (a registry
    name, or ``"ideal"`` for the perfect flyer: 0) unless the caller already set one. An
    unknown name is reported against ``where``: the scenario key (``FILE: uav.airframe``) or
    the option that gave it (``--airframe``)."""
    if options.flyable.turn_radius_m is not None:
        return options
    if airframe == "ideal":
        radius = 0.0
    else:
        radius = corner_radius_m(get_airframe(airframe, where), speed_mps)
    return dataclasses.replace(
        options, flyable=dataclasses.replace(options.flyable, turn_radius_m=radius)
    )
