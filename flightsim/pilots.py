"""Pilots: leg sequencing, guidance and control for one kind of airframe.

A pilot turns the navigation estimate (and the measured attitude and air data) into the
airframe's inputs once per guidance interval. Both kinds share one small interface:

- ``update(st, nav) -> Command | None``: the inputs for this interval, or ``None`` once the
  finish is reached (within the acceptance radius, on the estimate; a fixed-wing also once
  it passes the finish line within 90 m of the finish);
- ``plan_leg``: the plan's number of the leg being flown (for the track).

:class:`FixedWingPilot` follows each leg with L1 guidance, flies a fillet circle of the
planned turn radius at every bend (turn anticipation), and goes round again, on a circuit
that lines it up with the final leg, if it passes the finish line more than 90 m away.
:class:`MultirotorPilot` flies a velocity command along the leg, with a speed plan that
brakes for each corner and stops at the finish, and a cross-track correction.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Protocol

import numpy as np

from flightsim.airframes import G_MPS2, Airframe
from flightsim.control import FixedWingAutopilot, MultirotorController
from flightsim.guidance import (
    Fillet,
    PathGeometry,
    anticipation_m,
    circle_lateral_accel,
    corner_speeds_mps,
    fillet,
    l1_accel,
    leg_frame,
)


class Sensed(NamedTuple):
    """What a pilot measures directly (SI): attitude, body rates, airspeed."""

    airspeed_mps: float
    roll_rad: float
    pitch_rad: float
    heading_rad: float
    p_rps: float
    q_rps: float
    r_rps: float


class Measured(Protocol):
    """What :meth:`update` reads of a :class:`Sensed` (any record with these fields: the
    flight hands its simulator state over as it is)."""

    @property
    def airspeed_mps(self) -> float: ...
    @property
    def roll_rad(self) -> float: ...
    @property
    def pitch_rad(self) -> float: ...
    @property
    def heading_rad(self) -> float: ...
    @property
    def p_rps(self) -> float: ...
    @property
    def q_rps(self) -> float: ...
    @property
    def r_rps(self) -> float: ...


class Nav(NamedTuple):
    """The navigation estimate: ENU position (m) and velocity (m/s)."""

    e_m: float
    n_m: float
    u_m: float
    ve_mps: float
    vn_mps: float
    vu_mps: float


Command = tuple[float, float, float, float]

# fixed-wing turns: plan them for this fraction of the bank limit (margin for the roll loop
# and gusts), start them earlier by the distance flown while rolling in, fly a fillet for
# bends above _ARC_MIN_TURN_RAD and leave it once lined up with the new leg within
# _ARC_EXIT_RAD; the L1 cross-track integrator (ArduPilot's NAVL1_XTRACK_I)
_TURN_BANK_FRACTION = 0.8
_ROLL_IN_S = 0.8
_ARC_MIN_TURN_RAD = math.radians(15.0)
_ARC_EXIT_RAD = math.radians(10.0)
_XTRACK_I_GAIN = 0.02
_XTRACK_I_MAX = 0.1
_XTRACK_I_ZONE_M = 30.0
#: the floor on L1 (m): :func:`l1_lateral_accel`'s and :func:`l1_length_m`'s default
_MIN_L1_M = 10.0
#: a fixed-wing has reached the finish once it passes the line through the finish square to
#: the final leg within this distance of it (ArduPlane's rule, with its default WP_RADIUS)
_FINISH_LINE_M = 90.0
#: a missed finish is approached again from this many turn radii back along the final leg
_GO_AROUND_RADII = 2.0
# multirotor: brake for corners at this fraction of the airframe's acceleration budget;
# on the last leg, close on the finish at this gain (1/s)
_BRAKE_FRACTION = 0.7
_FINISH_GAIN = 0.8


def planned_turn_radius_m(airframe: Airframe, ground_speed_mps: float) -> float:
    """The radius a fixed-wing's fillets are planned for (m): the turn at
    ``_TURN_BANK_FRACTION`` of the bank limit, leaving margin for the roll loop and gusts."""
    tan_bank = math.tan(_TURN_BANK_FRACTION * airframe.bank_limit_rad)
    return ground_speed_mps * ground_speed_mps / (G_MPS2 * tan_bank)


def corner_radius_m(airframe: Airframe, ground_speed_mps: float) -> float:
    """The radius the ``flyable`` planner rounds bends with: the fillet a fixed-wing's
    guidance flies (:func:`planned_turn_radius_m`); 0 for a multirotor, which slows and turns
    on the spot."""
    if airframe.kind == "fixed-wing":
        return planned_turn_radius_m(airframe, ground_speed_mps)
    return 0.0


class FixedWingPilot:
    """L1 + fillet guidance over a :class:`FixedWingAutopilot`.

    Parameters
    ----------
    airframe : Airframe
    geo : PathGeometry
        The plan's legs.
    speed_mps, altitude_m : float
        ``V`` (airspeed) and ``H``.
    dt_s : float
        Guidance interval (s).
    wind_mps : tuple of float
        Steady wind (east, north): the turns are planned for the highest ground speed.
    trim_throttle, trim_pitch_rad : float
        Where the loops start.
    acceptance_m : float
        Finish radius (m).
    l1_period_s, l1_damping : float
        L1 guidance tuning.
    """

    kind = "fixed-wing"

    def __init__(
        self,
        airframe: Airframe,
        geo: PathGeometry,
        speed_mps: float,
        altitude_m: float,
        dt_s: float,
        wind_mps: tuple[float, float],
        trim_throttle: float,
        trim_pitch_rad: float,
        acceptance_m: float,
        l1_period_s: float,
        l1_damping: float,
    ) -> None:
        self.ap = FixedWingAutopilot(
            airframe, altitude_m, speed_mps, trim_throttle, trim_pitch_rad, dt_s
        )
        self.dt = dt_s
        self.accept = acceptance_m
        self.period = l1_period_s
        self.damping = l1_damping
        gs = speed_mps + math.hypot(*wind_mps)
        #: the turn radius guidance plans its fillets for (m)
        self.radius_m = planned_turn_radius_m(airframe, gs)
        self._lead_m = _ROLL_IN_S * gs
        self.plan_geo = geo
        self._set_path(geo, going_around=False)
        self._xt_i = 0.0

    def _set_path(self, geo: PathGeometry, going_around: bool) -> None:
        self.geo = geo
        self.leg = 0
        self._last = geo.n_legs - 1
        self.arc: Fillet | None = None
        self.going_around = going_around
        antic = [
            anticipation_m(geo.turn_rad[i], self.radius_m, geo.length_m[i + 1])
            if i + 1 < geo.n_legs
            else 0.0
            for i in range(geo.n_legs)
        ]
        self._antic = tuple(antic)
        self._lead = tuple(
            self._lead_m if geo.turn_rad[i] > _ARC_MIN_TURN_RAD else 0.0 for i in range(geo.n_legs)
        )
        #: how far along each leg the turn onto the next one starts (m)
        self._switch_m = tuple(
            geo.length_m[i] - self._antic[i] - self._lead[i] for i in range(geo.n_legs)
        )

    @property
    def plan_leg(self) -> int:
        """The plan's leg number being flown (the last one while going round again)."""
        if self.going_around:
            return self.plan_geo.index[-1]
        return self.geo.index[self.leg]

    def update(self, st: Measured, nav: Nav) -> Command | None:
        """``(aileron, elevator, rudder, throttle)`` for this interval (normalised), or
        ``None`` once the estimate is within the acceptance radius of the finish."""
        geo = self.geo
        pe, pn, pu, ve, vn, vu = nav
        # leg_frame, written out (this runs at every guidance step)
        ax, ay = geo.points[self.leg]
        ux, uy = geo.unit[self.leg]
        dx, dy = pe - ax, pn - ay
        along, cross = dx * ux + dy * uy, dx * uy - dy * ux
        if self.arc is not None:  # leave the turn once lined up with the new leg
            nu2 = math.atan2(ve * uy - vn * ux, ve * ux + vn * uy)
            if abs(nu2) < _ARC_EXIT_RAD or along >= geo.length_m[self.leg]:
                self.arc = None
        if self.arc is None:
            last = self._last
            switch = self._switch_m
            while self.leg < last and along >= switch[self.leg]:
                f = fillet(geo, self.leg, self._antic[self.leg])
                self.leg += 1
                along, cross = leg_frame(geo, self.leg, pe, pn)
                if f is not None and geo.turn_rad[self.leg - 1] > _ARC_MIN_TURN_RAD:
                    self.arc = f
                    break
            ux, uy = geo.unit[self.leg]
        if self.leg == self._last:
            fe, fn = geo.points[-1]
            if math.hypot(pe - fe, pn - fn) <= self.accept:
                return None
            if along >= geo.length_m[self.leg]:  # past the finish line
                if abs(cross) <= _FINISH_LINE_M:
                    return None
                self._go_around(pe, pn)  # missed it: come round again
                along, cross = leg_frame(self.geo, 0, pe, pn)
                ux, uy = self.geo.unit[0]
        if self.arc is not None:
            a_lat = circle_lateral_accel(self.arc, pe, pn, ve, vn)
        else:
            # l1_length_m at the ground speed, written out, once for the integrator and
            # the guidance law (l1_lateral_accel's own steps)
            vg = math.hypot(ve, vn)
            l1 = self.damping * self.period * vg / math.pi
            l1 = _MIN_L1_M if l1 < _MIN_L1_M else l1  # max(l1, _MIN_L1_M)
            if abs(cross) < _XTRACK_I_ZONE_M:
                # max(-0.7, min(0.7, .)) and max(-I, min(I, .)), written out
                s = cross / l1
                s = s if s < 0.7 else 0.7
                nu1 = math.asin(s if s > -0.7 else -0.7)
                xi = self._xt_i + _XTRACK_I_GAIN * nu1 * self.dt
                xi = xi if xi < _XTRACK_I_MAX else _XTRACK_I_MAX
                self._xt_i = xi if xi > -_XTRACK_I_MAX else -_XTRACK_I_MAX
            if vg < 0.1:
                a_lat = 0.0
            else:
                a_lat = l1_accel(cross, ux, uy, ve, vn, vg, l1, self.damping, self._xt_i)
        return self.ap.update(
            a_lat,
            pu,
            vu,
            st.airspeed_mps,
            st.roll_rad,
            st.pitch_rad,
            st.p_rps,
            st.q_rps,
            st.r_rps,
        )

    def _go_around(self, pe: float, pn: float) -> None:
        """Come round again on a circuit that lines up with the final leg: abeam the
        finish ``2 R`` to the side the aircraft passed on, downwind to ``D = 3 R`` behind
        the finish, across on a base leg and ``D`` straight along the final to the finish.

        Every bend of the circuit is one a fillet of radius ``R`` can fly within its legs
        (the base leg is ``2 R``, two quarter turns), so the aircraft joins the final lined
        up. (A single point ``D`` behind the finish asked for a reversal at that point: the
        aircraft came out of it ``2 R`` beside the final and could miss the finish again and
        again, 2 km a time, until the time limit.)"""
        geo = self.plan_geo
        fe, fn = geo.points[-1]
        ux, uy = geo.unit[-1]
        r = self.radius_m
        along = (pe - fe) * ux + (pn - fn) * uy  # past the finish (>= 0 here)
        cross = (pe - fe) * uy - (pn - fn) * ux  # positive to the right of the final
        nx, ny = (uy, -ux) if cross >= 0.0 else (-uy, ux)
        back = _GO_AROUND_RADII * r
        ahead = max(along, 0.0) + r
        pts = np.array(
            [
                [pe, pn],
                [fe + ahead * ux + 2.0 * r * nx, fn + ahead * uy + 2.0 * r * ny],
                [fe - back * ux + 2.0 * r * nx, fn - back * uy + 2.0 * r * ny],
                [fe - back * ux, fn - back * uy],
                [fe, fn],
            ]
        )
        self._set_path(PathGeometry.from_waypoints(pts), going_around=True)


def multirotor_release_speed_mps(
    airframe: Airframe, geo: PathGeometry, speed_mps: float, corner_tolerance_m: float
) -> float:
    """The speed a multirotor starts with: ``V`` unless its speed plan needs it slower at
    the start (a sharp bend close to the start)."""
    decel = _BRAKE_FRACTION * airframe.max_accel_mps2
    corner = corner_speeds_mps(geo, speed_mps, airframe.max_accel_mps2, decel, corner_tolerance_m)
    return min(speed_mps, math.sqrt(corner[0] ** 2 + 2.0 * decel * geo.length_m[0]))


class MultirotorPilot:
    """Speed-planned path following over a :class:`MultirotorController`.

    Parameters
    ----------
    airframe : Airframe
    geo : PathGeometry
    speed_mps, altitude_m : float
        Cruise ``V`` (ground speed along the legs) and ``H``.
    dt_s : float
        Guidance interval (s).
    mass_kg : float
        Vehicle mass (from the model).
    acceptance_m : float
        Finish radius (m).
    corner_tolerance_m : float
        Overshoot the corner speeds are planned for (m).
    """

    kind = "multirotor"

    def __init__(
        self,
        airframe: Airframe,
        geo: PathGeometry,
        speed_mps: float,
        altitude_m: float,
        dt_s: float,
        mass_kg: float,
        acceptance_m: float,
        corner_tolerance_m: float,
    ) -> None:
        self.ctl = MultirotorController(airframe, mass_kg, altitude_m, dt_s)
        self.geo = geo
        self.leg = 0
        self._last = geo.n_legs - 1
        self.dt = dt_s
        self.speed = speed_mps
        self.accept = acceptance_m
        self.decel = _BRAKE_FRACTION * airframe.max_accel_mps2
        self.corner = corner_speeds_mps(
            geo, speed_mps, airframe.max_accel_mps2, self.decel, corner_tolerance_m
        )
        self._v_along = multirotor_release_speed_mps(airframe, geo, speed_mps, corner_tolerance_m)
        #: each leg's heading (rad, clockwise from north), the yaw the controller holds
        self._heading = tuple(math.atan2(ux, uy) for ux, uy in geo.unit)

    @property
    def plan_leg(self) -> int:
        return self.geo.index[self.leg]

    def update(self, st: Measured, nav: Nav) -> Command | None:
        """``(roll_rad, pitch_rad, yaw_rate_rps, thrust_n)`` for the model's attitude loops,
        or ``None`` once the estimate is within the acceptance radius of the finish."""
        geo = self.geo
        pe, pn = nav.e_m, nav.n_m
        # leg_frame, written out (this runs at every guidance step)
        ax, ay = geo.points[self.leg]
        ux, uy = geo.unit[self.leg]
        dx, dy = pe - ax, pn - ay
        along, cross = dx * ux + dy * uy, dx * uy - dy * ux
        last = self._last
        while self.leg < last and along >= geo.length_m[self.leg]:
            self.leg += 1
            along, cross = leg_frame(geo, self.leg, pe, pn)
        ux, uy = geo.unit[self.leg]
        remaining = geo.length_m[self.leg] - along
        if self.leg == last:
            fe, fn = geo.points[-1]
            if math.hypot(pe - fe, pn - fn) <= self.accept:
                return None
        # (max and min written out as what they return, the first argument on a tie or a
        # NaN: this runs at every guidance step)
        decel, speed = self.decel, self.speed
        v_brake = math.sqrt(
            self.corner[self.leg] ** 2 + 2.0 * decel * (0.0 if remaining < 0.0 else remaining)
        )
        # speed up no faster than the braking rate, so that the cross-track loop keeps its
        # share of the tilt after a corner: min(speed, v_brake, v_along + decel * dt)
        v_along = speed if not v_brake < speed else v_brake
        v_up = self._v_along + decel * self.dt
        v_along = v_up if v_up < v_along else v_along
        a_ff = -decel if v_brake < speed else 0.0
        if self.leg == last:  # close on the finish from either side (it may overshoot)
            v_close = _FINISH_GAIN * remaining  # max(-v_brake, min(v_along, v_close))
            v_along = v_close if v_close < v_along else v_along
            v_along = v_along if v_along > -v_brake else -v_brake
            if v_along < v_brake:
                a_ff = 0.0
        self._v_along = v_along
        g = self.ctl.g
        lim = g.max_cross_mps  # max(-lim, min(lim, -cross_p * cross))
        v_cross = -g.cross_p * cross
        v_cross = v_cross if v_cross < lim else lim
        v_cross = v_cross if v_cross > -lim else -lim
        return self.ctl.update(
            v_along * ux + v_cross * uy,
            v_along * uy - v_cross * ux,
            nav.u_m,
            nav.ve_mps,
            nav.vn_mps,
            nav.vu_mps,
            self._heading[self.leg],
            st.heading_rad,
            a_ff * ux,
            a_ff * uy,
        )
