"""The :class:`Plan` record: what every planner hands downstream."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planning.checker import PathCheck, TimedCheck


@dataclass(frozen=True)
class Plan:
    """A planned path, re-verified by the checker.

    ``waypoints_m``: shape ``(N, 2)`` local east/north metres, start first, finish last;
    shape ``(0, 2)`` when the planner returned no path. ``feasible`` is the checker's verdict
    on that path against the mission (not the planner's belief). ``check`` is ``None`` only
    when there is no path. ``stats`` carries method-specific figures (iterations, labels...).
    ``timing``: the durations of ``check``'s runs (s) along the path at ``speed_mps`` in the
    forecast ``wind_mps``, ``V`` being the airspeed (``airspeed_hold``, a fixed-wing: the wind
    triangle) or the ground speed (a multirotor, the ideal flyer); the limits are judged on
    these durations.
    """

    scenario: str
    method: str
    feasible: bool
    waypoints_m: NDArray[np.float64]
    check: PathCheck | None
    max_disconnect_s: float
    min_reconnect_s: float
    speed_mps: float
    plan_time_s: float
    min_feasible_disconnect_s: float | None = None
    reason: str = ""
    stats: Mapping[str, Any] = field(default_factory=dict)
    timing: TimedCheck | None = None
    wind_mps: tuple[float, float] = (0.0, 0.0)
    airspeed_hold: bool = False

    @property
    def longest_outage_s(self) -> float | None:
        """The longest outage's duration (s): along ``timing``, else at ``V``."""
        if self.timing is not None:
            return self.timing.longest_outage_s
        return None if self.check is None else self.check.longest_outage_m / self.speed_mps

    def outage_durations_s(self) -> tuple[float, ...]:
        """Every outage run's duration (s), in order."""
        if self.timing is not None:
            return self.timing.outage_s
        outages = () if self.check is None else self.check.outages
        return tuple(o.length_m / self.speed_mps for o in outages)

    @property
    def length_m(self) -> float | None:
        return None if self.check is None else self.check.length_m

    @property
    def longest_outage_m(self) -> float | None:
        return None if self.check is None else self.check.longest_outage_m

    def to_json(self) -> dict[str, Any]:
        """The object ``tether plan --json`` prints (a contract; see README)."""
        outages = [] if self.check is None else self.check.outages
        out: dict[str, Any] = {
            "scenario": self.scenario,
            "method": self.method,
            "feasible": self.feasible,
            "length_m": self.length_m,
            "longest_outage_m": self.longest_outage_m,
            "longest_outage_s": _finite(self.longest_outage_s),
            "max_disconnect_s": self.max_disconnect_s,
            "min_reconnect_s": self.min_reconnect_s,
            "speed_mps": self.speed_mps,
            "speed_is": "airspeed" if self.airspeed_hold else "ground speed",
            "wind_mps": [float(self.wind_mps[0]), float(self.wind_mps[1])],
            "waypoints_m": [[float(x), float(y)] for x, y in self.waypoints_m],
            "outages": [
                {"start_m": o.start_m, "length_m": o.length_m, "duration_s": _finite(d)}
                for o, d in zip(outages, self.outage_durations_s(), strict=True)
            ],
            "grazing_m": [] if self.check is None else list(self.check.grazing_m),
            "plan_time_s": self.plan_time_s,
            "reason": self.reason,
            "stats": {k: _finite(v) for k, v in self.stats.items()},
        }
        if self.min_feasible_disconnect_s is not None:
            out["min_feasible_disconnect_s"] = self.min_feasible_disconnect_s
        return out


def _finite(v: Any) -> Any:
    """JSON has no infinity: non-finite floats become ``None``."""
    if isinstance(v, float) and not np.isfinite(v):
        return None
    return v
