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


def with_corner_radius(options: PlanOptions, airframe: str, speed_mps: float) -> PlanOptions:
    """``options`` with the flyable planner's turn radius filled from ``airframe`` (a registry
    name, or ``"ideal"`` for the perfect flyer: 0) unless the caller already set one."""
    if options.flyable.turn_radius_m is not None:
        return options
    radius = 0.0 if airframe == "ideal" else corner_radius_m(get_airframe(airframe), speed_mps)
    return dataclasses.replace(
        options, flyable=dataclasses.replace(options.flyable, turn_radius_m=radius)
    )
