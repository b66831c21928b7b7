"""``flyable``'s options: the margins, the turn radius and the search's settings."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from scenarios.errors import InputError, PlanningError

#: Margins used when neither the caller nor a calibration gives one.
DEFAULT_MARGIN_M = 15.0
DEFAULT_MARGIN_DB = 0.0
DEFAULT_RESERVE_S = 0.5


@dataclass(frozen=True)
class FlyableOptions:
    """Margins of the flyable planner (SI units), the full margins at scale ``k = 1``.

    Parameters
    ----------
    turn_radius_m : float or None
        Radius the aircraft turns its corners on (0: flown sharp, as a multirotor can).
        ``None`` until the caller fills it from the airframe (``tether.options``); planning
        with ``None`` is an error.
    margin_m : float or None
        Lateral margin: every coverage radius shrinks by this much (cross-track error, GNSS
        noise, corner cutting). ``None``: the caller's calibration, else
        :data:`DEFAULT_MARGIN_M`.
    margin_db : float or None
        SNR margin (dB): every coverage radius is the one at ``S_min + margin_db``
        (``None``: as ``margin_m``, default :data:`DEFAULT_MARGIN_DB`).
    station_margin_db : tuple of float or None
        SNR margins (dB) per station, in the scenario's order, used instead of
        ``margin_db`` when set and ``margin_db`` is not (the application fills them from a
        3GPP link model: each station's radius at a stated coverage probability, see
        ``tether/options.py``). Scaled by ``k`` like the other margins.
    reserve_s : float or None
        Time reserve: every outage must end this much before the limit (the aircraft's pace
        along the path varies in turbulence); ``None``: default :data:`DEFAULT_RESERVE_S`.
    min_contact_s : float
        Least time in coverage between two outages (a tau_min of at least this); not scaled.
        Default 0: a contact with a disk shrunk by the lateral margin already crosses the
        real disk along a chord of ``2 sqrt(2 r margin)`` or more (278 m for r = 494 m and
        the c172x's 19.6 m), and the base planner meets a reconnection requirement with
        out-and-back detours that no aircraft flies (they count as tight bends).
    min_scale : float
        The smallest fraction of the margins the bisection tries (the floor of ``k``).
    floor_scale : float
        The last resort when no scale from ``min_scale`` up admits a path: the margins
        shrink to between this fraction and ``min_scale`` (largest kept, bisected) before
        the planner says there is no plan; below it the plan would be the optimum's gamble
        again. None at or above ``min_scale``.
    excess_mean_s, excess_sd_s : float
        The calibrated excess of a flown outage over its planned duration (s), a normal
        model: the plan's predicted pass probability is the product over its outages of
        ``P(excess <= tau_max - planned)``.
    source : str
        Where the margins come from (shown in the plan's stats).
    max_rounds : int
        How many times one scale may re-plan with a tighter distance limit.
    max_db_extra_length : float
        The most a dB margin may lengthen the path, as a fraction of the path at the same
        scale without it (default 10%).
    arc_step_deg : float
        Largest angle one chord of a rounded bend spans.
    """

    turn_radius_m: float | None = None
    margin_m: float | None = None
    margin_db: float | None = None
    station_margin_db: tuple[float, ...] | None = None
    reserve_s: float | None = None
    min_contact_s: float = 0.0
    min_scale: float = 0.25
    floor_scale: float = 0.1
    excess_mean_s: float = 0.0
    excess_sd_s: float = 0.25
    source: str = "defaults"
    max_rounds: int = 6
    arc_step_deg: float = 5.0
    max_db_extra_length: float = 0.10

    def resolved(self) -> FlyableOptions:
        """These options with every unset margin at its default."""
        return dataclasses.replace(
            self,
            margin_m=DEFAULT_MARGIN_M if self.margin_m is None else self.margin_m,
            margin_db=(
                DEFAULT_MARGIN_DB
                if self.margin_db is None and self.station_margin_db is None
                else self.margin_db
            ),
            reserve_s=DEFAULT_RESERVE_S if self.reserve_s is None else self.reserve_s,
        )

    def validate(self, require_radius: bool = True) -> None:
        """Raise on a bad value; ``require_radius``: the turn radius must be set too."""
        if self.turn_radius_m is None and require_radius:
            raise PlanningError(
                "flyable: the turn radius is not set (give --turn-radius-m or an airframe)"
            )
        for name in (
            "turn_radius_m", "margin_m", "margin_db", "reserve_s", "min_contact_s", "excess_sd_s",
        ):  # fmt: skip
            v = getattr(self, name)
            if v is None:
                continue
            if not (math.isfinite(v) and v >= 0):
                raise InputError(f"--{name.replace('_', '-')}: must be finite and >= 0, got {v!r}")
        for i, v in enumerate(self.station_margin_db or ()):
            if not (math.isfinite(v) and v >= 0):
                raise InputError(f"station_margin_db[{i}]: must be finite and >= 0, got {v!r}")
        if not math.isfinite(self.excess_mean_s):
            raise InputError(f"excess_mean_s: must be finite, got {self.excess_mean_s!r}")
        if not (0.0 < self.min_scale <= 1.0):
            raise InputError(f"--min-scale: must be in (0, 1], got {self.min_scale!r}")
        if not (0.0 < self.floor_scale <= 1.0):
            raise InputError(f"floor_scale: must be in (0, 1], got {self.floor_scale!r}")
        if self.max_rounds < 1:
            raise InputError(f"max_rounds: must be >= 1, got {self.max_rounds}")
        if not (0 < self.arc_step_deg <= 45):
            raise InputError(f"arc_step_deg: must be in (0, 45], got {self.arc_step_deg}")
        x = self.max_db_extra_length
        if not (math.isfinite(x) and x >= 0):
            raise InputError(f"max_db_extra_length: must be finite and >= 0, got {x!r}")
