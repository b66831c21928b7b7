"""Options that cross stages: what the airframe and its calibration tell the planner.

Planning knows nothing of airframes and the flight knows nothing of planner options; the
application joins them here:

- what ``V`` means (:func:`with_flight`): a fixed-wing holds ``V`` as its airspeed, so its
  ground speed along a leg comes from the wind triangle; a multirotor and the ideal flyer
  hold ``V`` over the ground along the legs, a multirotor only while the airspeed that takes
  is within its top speed (beyond it, the wind triangle at that speed). Every planner's
  outage durations use it.
- the ``flyable`` planner's turn radius: the fillet a fixed-wing's guidance flies at its
  highest ground speed (``V`` + the wind's speed, as the pilot plans its turns); 0 for a
  multirotor, which slows and turns on the spot, and for the ideal flyer;
- the ``flyable`` margins the caller left unset: from the calibration table
  (``flightsim/calibration.json``) for the airframe and the scenario's turbulence (lateral
  margin, time reserve, the excess model of the pass probability), the dB margin for the
  link model.
"""

from __future__ import annotations

import dataclasses
import math

from flightsim.airframes import get_airframe
from flightsim.calibration import link_margin_db, margins
from flightsim.pilots import corner_radius_m
from planning.api import PlanOptions
from planning.flyable import FlyableOptions
from scenarios.model import Scenario

IDEAL = "ideal"


def with_corner_radius(
    options: PlanOptions, airframe: str, speed_mps: float, where: str = "uav.airframe"
) -> PlanOptions:
    """``options`` with the flyable planner's turn radius filled from ``airframe`` (a registry
    name, or ``"ideal"`` for the perfect flyer: 0) unless the caller already set one. An
    unknown name is reported against ``where``: the scenario key (``FILE: uav.airframe``) or
    the option that gave it (``--airframe``)."""
    if options.flyable.turn_radius_m is not None:
        return options
    ideal = airframe == IDEAL
    radius = 0.0 if ideal else corner_radius_m(get_airframe(airframe, where), speed_mps)
    return dataclasses.replace(
        options, flyable=dataclasses.replace(options.flyable, turn_radius_m=radius)
    )


def with_flight(
    options: PlanOptions,
    scenario: Scenario,
    airframe: str | None = None,
    where: str = "uav.airframe",
) -> PlanOptions:
    """``options`` for flying ``scenario`` with ``airframe`` (default the scenario's):
    ``airspeed_hold`` from the airframe's kind, the flyable turn radius at the highest
    ground speed, and the flyable margins the caller left unset from the calibration. An
    unknown airframe is reported against ``where`` (the scenario key or the option)."""
    name = airframe or scenario.uav.airframe
    fixed_wing = name != IDEAL and get_airframe(name, where).kind == "fixed-wing"
    options = dataclasses.replace(options, airspeed_hold=fixed_wing)
    wind = options.wind_mps if options.wind_mps is not None else scenario.flight.wind_mps
    if name != IDEAL and not fixed_wing:  # V over the ground, within its top airspeed
        options = dataclasses.replace(options, max_airspeed_mps=get_airframe(name).max_speed_mps)
    gust = math.hypot(*wind) if fixed_wing else 0.0
    options = with_corner_radius(options, name, scenario.uav.speed_mps + gust, where)
    return dataclasses.replace(options, flyable=calibrated(options.flyable, scenario, name))


def calibrated(fl: FlyableOptions, scenario: Scenario, airframe: str) -> FlyableOptions:
    """``fl`` with its unset margins (``None``) filled from the calibration table for
    ``airframe`` at the scenario's turbulence (the ideal flyer needs none: 0)."""
    if airframe == IDEAL:
        return dataclasses.replace(
            fl,
            margin_m=0.0 if fl.margin_m is None else fl.margin_m,
            reserve_s=0.0 if fl.reserve_s is None else fl.reserve_s,
            margin_db=0.0 if fl.margin_db is None else fl.margin_db,
            excess_sd_s=0.0,
            source="the ideal flyer (no margins)",
        )
    m = margins(airframe, scenario.flight.turbulence)
    if m is None:
        return fl  # the planner's own defaults
    source = m.source
    if scenario.link.model != "free-space":  # the prediction knows the flight, not the channel
        source += f"; the pass prediction leaves out {scenario.link.model}'s shadowing and NLoS"
    return dataclasses.replace(
        fl,
        margin_m=m.margin_m if fl.margin_m is None else fl.margin_m,
        reserve_s=m.reserve_s if fl.reserve_s is None else fl.reserve_s,
        margin_db=link_margin_db(scenario.link.model) if fl.margin_db is None else fl.margin_db,
        excess_mean_s=m.excess_mean_s,
        excess_sd_s=m.excess_sd_s,
        source=source,
    )
