"""The planning problem as plain arrays, derived once from a :class:`Scenario`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from scenarios.coverage import coverage_disks
from scenarios.model import Scenario

if TYPE_CHECKING:  # the checker loads the numba kernels: commands that plan nothing skip it
    from planning.checker import SpeedModel
    from planning.raster import RasterCover


@dataclass(frozen=True)
class Problem:
    """Everything a planner needs, in metres.

    ``disks_m``: shape ``(K, 3)``, rows ``(x, y, radius)`` of every station's coverage disk at
    the flight altitude (radius 0 for a station that cannot reach it).

    ``time_rule``: shape ``(0,)`` when every leg is flown at ``V`` over the ground (still
    air: lengths are times at ``V``), else shape ``(6,)``, the forecast wind's rule
    (:mod:`planning._wind`, from :func:`time_rule`): the planners that search in the wind
    then count every leg in metres at ``V``, its length times ``V`` over its ground speed.

    ``raster``: on a radio map, the covered cells (:class:`planning.raster.RasterCover`),
    which then *are* the coverage (``disks_m`` is empty); ``None``: the disks.
    """

    name: str
    width_m: float
    height_m: float
    start_m: tuple[float, float]
    finish_m: tuple[float, float]
    disks_m: NDArray[np.float64]
    max_disconnect_m: float
    min_reconnect_m: float
    speed_mps: float
    time_rule: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    raster: RasterCover | None = None

    def __post_init__(self) -> None:
        # the kernels index the rule without bounds checks: a short one would read past it
        if np.shape(self.time_rule) not in ((0,), (6,)):
            raise ValueError(f"time_rule: shape (0,) or (6,), got {np.shape(self.time_rule)}")

    @property
    def cover(self) -> NDArray[np.float64] | RasterCover:
        """The coverage the checker judges on: the raster on a radio map, else the disks."""
        return self.disks_m if self.raster is None else self.raster

    @property
    def speed(self) -> SpeedModel:
        """The time rule as the checker's :class:`SpeedModel` (``V`` over the ground when
        still)."""
        from planning.checker import SpeedModel

        g = self.time_rule
        if len(g) == 0:
            return SpeedModel(self.speed_mps)
        hold = bool(g[4] == 1.0)
        cap = None if hold or not math.isfinite(g[3]) else float(g[3])
        return SpeedModel(float(g[0]), (float(g[1]), float(g[2])), hold, cap)

    @property
    def still(self) -> bool:
        """Every leg at ``V`` over the ground: lengths are times."""
        return len(self.time_rule) == 0

    @property
    def cx(self) -> NDArray[np.float64]:
        return np.ascontiguousarray(self.disks_m[:, 0])

    @property
    def cy(self) -> NDArray[np.float64]:
        return np.ascontiguousarray(self.disks_m[:, 1])

    @property
    def r(self) -> NDArray[np.float64]:
        return np.ascontiguousarray(self.disks_m[:, 2])


def problem_from(scenario: Scenario) -> Problem:
    return Problem(
        name=scenario.name,
        width_m=scenario.area.width_m,
        height_m=scenario.area.height_m,
        start_m=scenario.mission.start_m,
        finish_m=scenario.mission.finish_m,
        disks_m=coverage_disks(scenario),
        max_disconnect_m=scenario.max_disconnect_m,
        min_reconnect_m=scenario.min_reconnect_m,
        speed_mps=scenario.uav.speed_mps,
    )


def time_rule(speed: SpeedModel, wind_error_mps: float = 0.0) -> NDArray[np.float64]:
    """The parameters of :mod:`planning._wind` for ``speed``: shape ``(0,)`` when every leg
    is flown at ``V`` (``speed.constant``) and the forecast is taken as exact, else ``(V,
    wind east, wind north, airspeed, 1.0 if V is the airspeed else 0.0, wind_error_mps)``,
    the airspeed being ``V`` or the ceiling that holding ``V`` over the ground runs into
    (``inf``: none)."""
    if speed.constant and wind_error_mps <= 0.0:
        return np.zeros(0)
    air = speed.speed_mps if speed.airspeed_hold else speed.max_airspeed_mps
    we, wn = speed.wind_mps
    hold = 1.0 if speed.airspeed_hold else 0.0
    air_v = math.inf if air is None else float(air)
    return np.array([speed.speed_mps, we, wn, air_v, hold, wind_error_mps], dtype=np.float64)
