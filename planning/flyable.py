"""``flyable``: plans that stay valid when flown.

The optimum of the paper's problem bends on coverage circles, grazes disks and touches a
station for a few metres to break an outage. A fixed-wing at 50 m/s turns on a radius of
hundreds of metres and drifts metres off its line in wind: it cuts those corners, misses the
touch, and the outage it was relying on doubles (``tether run paper/map2`` shows it). This
planner asks for margins up front and checks the path the aircraft will actually fly:

1. plan with a base method (``exact`` by default) on the coverage disks shrunk by ``shrink``
   metres, with the limit tightened by ``slack_s`` and every reconnection made to last at
   least ``min_contact_s`` (no grazing touches to break an outage);
2. round every bend with the airframe's turn radius (tangent arcs, the path an L1/fillet
   guidance flies), densified to short chords;
3. check the rounded path with the exact checker against the disks shrunk by ``margin_m``
   (room for cross-track error and navigation noise), the real limit and ``tau_min``;
4. if it fails, shrink the disks further and plan again.

The returned waypoints are the rounded path, so the flight follows what was checked. Margins
are not proofs: the flight and its measured link (``tether run``) remain the verdict.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planning.checker import check_path
from planning.problem import Problem
from scenarios.errors import InputError, PlanningError


@dataclass(frozen=True)
class FlyableOptions:
    """Margins of the flyable planner (SI units; defaults suit a light aircraft at 50 m/s).

    Parameters
    ----------
    turn_radius_m : float or None
        Radius the aircraft turns its corners on at ``V`` (0: flown sharp, as a multirotor
        can). ``None`` until the caller fills it from the airframe
        (the application does, in :func:`tether.options.with_corner_radius`); planning with
        ``None`` is an error.
    margin_m : float
        Lateral margin: the rounded path must keep its outages within the limit on disks
        shrunk by this much (cross-track error, GNSS noise).
    min_contact_s : float
        Least time in coverage between two outages (a tau_min of at least this).
    slack_s : float
        The base plan keeps every outage this much under the limit.
    max_rounds : int
        How many times the disks may be shrunk further before giving up.
    arc_step_deg : float
        Largest angle one chord of a rounded bend spans.
    """

    turn_radius_m: float | None = None
    margin_m: float = 15.0
    min_contact_s: float = 2.0
    slack_s: float = 1.0
    max_rounds: int = 6
    arc_step_deg: float = 5.0

    def validate(self, require_radius: bool = True) -> None:
        """Raise on a bad value; ``require_radius``: the turn radius must be set too."""
        if self.turn_radius_m is None and require_radius:
            raise PlanningError(
                "flyable: the turn radius is not set (give --turn-radius-m or an airframe)"
            )
        for name in ("turn_radius_m", "margin_m", "min_contact_s", "slack_s"):
            v = getattr(self, name)
            if v is None:
                continue
            if not (math.isfinite(v) and v >= 0):
                raise InputError(f"--{name.replace('_', '-')}: must be finite and >= 0, got {v!r}")
        if self.max_rounds < 1:
            raise InputError(f"max_rounds: must be >= 1, got {self.max_rounds}")
        if not (0 < self.arc_step_deg <= 45):
            raise InputError(f"arc_step_deg: must be in (0, 45], got {self.arc_step_deg}")


def round_corners(
    waypoints_m: NDArray[np.float64], radius_m: float, arc_step_deg: float = 5.0
) -> tuple[NDArray[np.float64], int]:
    """Replace every bend of ``waypoints_m`` ``(N, 2)`` by a tangent arc of ``radius_m``.

    Each arc's tangent length ``R tan(theta / 2)`` is capped at half of each adjacent leg
    (the whole leg at the start and the finish), so neighbouring arcs never overlap; a bend
    whose arc had to be tightened this way is counted in the second return value. Arcs are
    densified to chords spanning at most ``arc_step_deg``. A reversal (a turn of more than
    179 degrees) has no tangent arc and stays sharp (counted as tightened too). The start and
    finish stay put; every arc lies inside the triangle of its corner.
    """
    pts = np.asarray(waypoints_m, dtype=np.float64)
    if radius_m <= 0 or len(pts) < 3:
        return pts.copy(), 0
    legs = np.diff(pts, axis=0)
    lens = np.hypot(legs[:, 0], legs[:, 1])
    keep = lens > 1e-9
    if not keep.all():  # drop repeated points
        pts = np.vstack([pts[0], pts[1:][keep]])
        return round_corners(pts, radius_m, arc_step_deg)
    out = [pts[0]]
    tight = 0
    n_legs = len(legs)
    for i in range(1, len(pts) - 1):
        u1 = legs[i - 1] / lens[i - 1]
        u2 = legs[i] / lens[i]
        cross = u1[0] * u2[1] - u1[1] * u2[0]
        dot = float(np.clip(u1 @ u2, -1.0, 1.0))
        theta = math.atan2(cross, dot)  # signed turn, + left
        if abs(theta) < 1e-9:
            out.append(pts[i])
            continue
        if abs(theta) > math.radians(179.0):  # a reversal has no tangent arc: keep it sharp
            out.append(pts[i])
            tight += 1
            continue
        t_want = radius_m * math.tan(abs(theta) / 2)
        avail_in = lens[i - 1] * (1.0 if i - 1 == 0 else 0.5)
        avail_out = lens[i] * (1.0 if i == n_legs - 1 else 0.5)
        t = min(t_want, avail_in, avail_out)
        if t < t_want * (1 - 1e-9):
            tight += 1
        r = t / math.tan(abs(theta) / 2)
        a = pts[i] - u1 * t
        side = 1.0 if theta > 0 else -1.0
        normal = np.array([-u1[1], u1[0]]) * side
        centre = a + normal * r
        start = math.atan2(a[1] - centre[1], a[0] - centre[0])
        steps = max(1, math.ceil(abs(math.degrees(theta)) / arc_step_deg))
        for k in range(steps + 1):
            ang = start + side * abs(theta) * k / steps
            out.append(centre + r * np.array([math.cos(ang), math.sin(ang)]))
    out.append(pts[-1])
    arr = np.array(out)
    seg = np.hypot(*np.diff(arr, axis=0).T)
    arr = np.vstack([arr[0], arr[1:][seg > 1e-9]])
    arr[-1] = pts[-1]  # an arc may end a rounding error short of the finish: land on it
    return arr, tight


#: ``(problem) -> (waypoints or None, stats, reason)``: the base planner, on a given problem.
BasePlanner = Callable[[Problem], tuple[NDArray[np.float64] | None, dict[str, Any], str]]


def solve(
    problem: Problem, options: FlyableOptions, base: BasePlanner
) -> tuple[NDArray[np.float64] | None, dict[str, Any], str]:
    """Rounded waypoints that pass the margins, the stats, and a reason when none did."""
    options.validate()
    radius = float(options.turn_radius_m or 0.0)
    v = problem.speed_mps
    d_max = problem.max_disconnect_m
    reconnect = max(problem.min_reconnect_m, options.min_contact_s * v)
    check_disks = _shrunk(problem.disks_m, options.margin_m)
    area = (problem.width_m, problem.height_m)
    shrink = options.margin_m
    last_reason = ""
    stats: dict[str, Any] = {}
    best: NDArray[np.float64] | None = None
    for rnd in range(1, options.max_rounds + 1):
        inner = dataclasses.replace(
            problem,
            disks_m=_shrunk(problem.disks_m, shrink),
            max_disconnect_m=max(d_max - options.slack_s * v, 0.0),
            min_reconnect_m=reconnect,
        )
        pts, base_stats, reason = base(inner)
        stats = {
            "rounds": rnd,
            "shrink_m": shrink,
            "margin_m": options.margin_m,
            "turn_radius_m": options.turn_radius_m,
            "min_contact_s": options.min_contact_s,
            **{f"base_{k}": val for k, val in base_stats.items() if not isinstance(val, list)},
        }
        if pts is None:
            return None, stats, f"flyable: no path with {shrink:g} m margins ({reason})"
        rounded, tight = round_corners(pts, radius, options.arc_step_deg)
        stats["tight_bends"] = tight
        best = rounded
        c = check_path(rounded, check_disks, area)
        problems = c.violations(d_max, reconnect)
        if not problems:
            return rounded, stats, ""
        last_reason = problems[0]
        shrink *= 2.0
    return (
        best,
        stats,
        (
            f"flyable: the rounded path still breaks the margins after {options.max_rounds} "
            f"rounds ({last_reason})"
        ),
    )


def _shrunk(disks_m: NDArray[np.float64], by_m: float) -> NDArray[np.float64]:
    d = np.array(disks_m, dtype=np.float64, copy=True).reshape(-1, 3)
    d[:, 2] = np.maximum(d[:, 2] - by_m, 0.0)
    return d
