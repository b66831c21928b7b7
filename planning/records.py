"""The :class:`Plan` record: what every planner hands downstream."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planning.checker import PathCheck


@dataclass(frozen=True)
class Plan:
    """A planned path, re-verified by the checker.

    ``waypoints_m``: shape ``(N, 2)`` local east/north metres, start first, finish last;
    shape ``(0, 2)`` when the planner returned no path. ``feasible`` is the checker's verdict
    on that path against the mission (not the planner's belief). ``check`` is ``None`` only
    when there is no path. ``stats`` carries method-specific figures (iterations, labels...).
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
            "max_disconnect_s": self.max_disconnect_s,
            "min_reconnect_s": self.min_reconnect_s,
            "speed_mps": self.speed_mps,
            "waypoints_m": [[float(x), float(y)] for x, y in self.waypoints_m],
            "outages": [{"start_m": o.start_m, "length_m": o.length_m} for o in outages],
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
