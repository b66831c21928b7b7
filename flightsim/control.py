"""Controllers, run at the guidance rate on the navigation estimate. SI units throughout.

- :class:`FixedWingAutopilot`: bank-angle loop on the ailerons (with roll-rate damping) and
  a yaw damper on the rudder; altitude hold as a climb-rate command flown through pitch
  attitude on the elevator (integral action takes up the extra lift a turn needs); airspeed
  held by a PI loop on the throttle.
- :class:`MultirotorController`: the outer loops of the cascade (path -> velocity ->
  acceleration -> attitude and collective thrust); the inner attitude and rate loops run in
  the JSBSim model's ``<flight_control>`` (``flightsim/models/aircraft/tether-quad``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from flightsim.airframes import G_MPS2, Airframe

_TWO_PI = 2.0 * math.pi
_MIN_LIFT_MPS2 = 0.2 * G_MPS2


def _clip(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x


@dataclass(frozen=True)
class FixedWingGains:
    """Gains of :class:`FixedWingAutopilot` (normalised surface per rad, per rad/s, ...)."""

    roll_p: float = 3.0  # aileron per rad of bank error
    roll_d: float = 0.3  # aileron per rad/s of roll rate
    roll_i: float = 0.5  # aileron per rad s of accumulated bank error
    yaw_damper: float = 0.4  # rudder per rad/s of yaw rate beyond the turn's
    alt_p: float = 0.25  # climb rate (m/s) per m of altitude error
    max_climb_mps: float = 4.0
    climb_p: float = 0.03  # pitch (rad) per m/s of climb-rate error
    climb_i: float = 0.02  # pitch (rad) per m of accumulated climb-rate error
    pitch_p: float = 3.0  # elevator per rad of pitch error
    pitch_d: float = 0.6  # elevator per rad/s of pitch rate
    max_pitch_rad: float = math.radians(15.0)
    min_pitch_rad: float = math.radians(-10.0)
    speed_p: float = 0.08  # throttle per m/s of airspeed error
    speed_i: float = 0.03  # throttle per m of accumulated airspeed error


class FixedWingAutopilot:
    """Turns a lateral-acceleration command, the altitude and the airspeed into surfaces.

    Parameters
    ----------
    airframe : Airframe
        Bank limit.
    altitude_m, airspeed_mps : float
        Targets (height above ground, true airspeed).
    trim_throttle, trim_pitch_rad : float
        Trimmed values the loops start from.
    dt_s : float
        Guidance interval (s).
    """

    def __init__(
        self,
        airframe: Airframe,
        altitude_m: float,
        airspeed_mps: float,
        trim_throttle: float,
        trim_pitch_rad: float,
        dt_s: float,
        gains: FixedWingGains | None = None,
    ) -> None:
        self.g = gains or FixedWingGains()
        self.bank_limit = airframe.bank_limit_rad
        self.altitude_m = altitude_m
        self.airspeed_mps = airspeed_mps
        self.dt = dt_s
        self._pitch_i = trim_pitch_rad
        self._thr_i = trim_throttle
        self._roll_i = 0.0

    def update(
        self,
        lateral_accel_mps2: float,
        h_m: float,
        climb_mps: float,
        airspeed_mps: float,
        roll_rad: float,
        pitch_rad: float,
        p_rps: float,
        q_rps: float,
        r_rps: float,
    ) -> tuple[float, float, float, float]:
        """``(aileron, elevator, rudder, throttle)``, normalised, for this interval."""
        # (the clips written out as :func:`_clip`'s expression: this runs at 20 Hz, in a
        # loop whose Python work JSBSim's own stepping evicts from the caches every time)
        g = self.g
        dt = self.dt
        lim = self.bank_limit
        bank = math.atan2(lateral_accel_mps2, G_MPS2)
        bank = -lim if bank < -lim else lim if bank > lim else bank
        e_roll = bank - roll_rad
        ri = self._roll_i + g.roll_i * e_roll * dt
        self._roll_i = ri = -0.2 if ri < -0.2 else 0.2 if ri > 0.2 else ri
        aileron = g.roll_p * e_roll + ri - g.roll_d * p_rps
        aileron = -1.0 if aileron < -1.0 else 1.0 if aileron > 1.0 else aileron
        # yaw damper: oppose yaw rate beyond the coordinated turn rate
        r_turn = G_MPS2 * math.tan(roll_rad) / (1.0 if airspeed_mps < 1.0 else airspeed_mps)
        rudder = g.yaw_damper * (r_rps - r_turn)
        rudder = -1.0 if rudder < -1.0 else 1.0 if rudder > 1.0 else rudder

        climb_cmd = g.alt_p * (self.altitude_m - h_m)
        cmax = g.max_climb_mps
        climb_cmd = -cmax if climb_cmd < -cmax else cmax if climb_cmd > cmax else climb_cmd
        err = climb_cmd - climb_mps
        # lift in a turn: 1/cos(bank) of the weight; feed the extra pitch forward
        c_roll = math.cos(roll_rad)
        turn_ff = 0.5 * (1.0 / (0.5 if c_roll < 0.5 else c_roll) - 1.0)  # max(cos, 0.5)
        pitch_cmd = self._pitch_i + g.climb_p * err + turn_ff
        lo, hi = g.min_pitch_rad, g.max_pitch_rad
        if lo < pitch_cmd < hi:  # integrate only when unsaturated
            self._pitch_i += g.climb_i * err * dt
        pitch_cmd = lo if pitch_cmd < lo else hi if pitch_cmd > hi else pitch_cmd
        elevator = -g.pitch_p * (pitch_cmd - pitch_rad) + g.pitch_d * q_rps
        elevator = -1.0 if elevator < -1.0 else 1.0 if elevator > 1.0 else elevator

        verr = self.airspeed_mps - airspeed_mps
        throttle = self._thr_i + g.speed_p * verr
        if 0.0 < throttle < 1.0:
            self._thr_i += g.speed_i * verr * dt
        throttle = 0.0 if throttle < 0.0 else 1.0 if throttle > 1.0 else throttle
        return aileron, elevator, rudder, throttle


@dataclass(frozen=True)
class MultirotorGains:
    """Gains of :class:`MultirotorController`."""

    cross_p: float = 0.8  # lateral velocity (m/s) per m of cross-track error
    max_cross_mps: float = 5.0
    vel_p: float = 1.6  # acceleration (m/s^2) per m/s of velocity error
    vel_i: float = 0.3  # acceleration per m of accumulated velocity error
    alt_p: float = 0.8  # climb rate (m/s) per m of altitude error
    max_climb_mps: float = 3.0
    climb_p: float = 2.5  # vertical acceleration (m/s^2) per m/s of climb-rate error
    climb_i: float = 0.8
    yaw_p: float = 1.0  # yaw rate (rad/s) per rad of heading error
    max_yaw_rate_rps: float = 0.6


class MultirotorController:
    """Velocity command -> acceleration -> roll, pitch and thrust for the attitude loops.

    Parameters
    ----------
    airframe : Airframe
        Tilt limit (``bank_limit_rad``).
    mass_kg : float
        Vehicle mass (from the JSBSim model).
    altitude_m : float
        Height to hold above the ground (m).
    dt_s : float
        Guidance interval (s).
    """

    def __init__(
        self,
        airframe: Airframe,
        mass_kg: float,
        altitude_m: float,
        dt_s: float,
        gains: MultirotorGains | None = None,
    ) -> None:
        self.g = gains or MultirotorGains()
        self.tilt_limit = airframe.bank_limit_rad
        self._tan_tilt = math.tan(self.tilt_limit)
        self.mass_kg = mass_kg
        self.altitude_m = altitude_m
        self.dt = dt_s
        self._ie = 0.0
        self._in = 0.0
        self._iu = 0.0

    def update(
        self,
        v_cmd_e: float,
        v_cmd_n: float,
        h_m: float,
        v_e: float,
        v_n: float,
        v_u: float,
        heading_cmd_rad: float,
        heading_rad: float,
        a_ff_e: float = 0.0,
        a_ff_n: float = 0.0,
    ) -> tuple[float, float, float, float]:
        """``(roll_rad, pitch_rad, yaw_rate_rps, thrust_n)`` to hold the velocity command
        (with an optional acceleration feed-forward, m/s^2)."""
        g = self.g
        dt = self.dt
        ee = v_cmd_e - v_e
        en = v_cmd_n - v_n
        ae = g.vel_p * ee + self._ie + a_ff_e
        an = g.vel_p * en + self._in + a_ff_n
        climb_cmd = g.alt_p * (self.altitude_m - h_m)
        cmax = g.max_climb_mps
        climb_cmd = -cmax if climb_cmd < -cmax else cmax if climb_cmd > cmax else climb_cmd
        eu = climb_cmd - v_u
        au = g.climb_p * eu + self._iu
        a_h_max = (G_MPS2 + au) * self._tan_tilt
        ah = math.hypot(ae, an)
        if ah > a_h_max > 0:
            ae *= a_h_max / ah
            an *= a_h_max / ah
        else:  # integrate only when unsaturated
            self._ie += g.vel_i * ee * dt
            self._in += g.vel_i * en * dt
        iu = self._iu + g.climb_i * eu * dt
        self._iu = -3.0 if iu < -3.0 else 3.0 if iu > 3.0 else iu  # _clip, written out
        # resolve into the body's forward/right axes at the current heading
        s, c = math.sin(heading_rad), math.cos(heading_rad)
        a_fwd = ae * s + an * c
        a_right = ae * c - an * s
        lift = G_MPS2 + au  # max(G + au, 0.2 G), written out
        lift = _MIN_LIFT_MPS2 if lift < _MIN_LIFT_MPS2 else lift
        pitch = -math.atan2(a_fwd, lift)
        roll = math.atan2(a_right * math.cos(pitch), lift)
        tilt = math.cos(roll) * math.cos(pitch)  # max(tilt, 0.3), written out
        thrust = self.mass_kg * lift / (0.3 if tilt < 0.3 else tilt)
        yaw_rate = g.yaw_p * ((heading_cmd_rad - heading_rad + math.pi) % _TWO_PI - math.pi)
        ymax = g.max_yaw_rate_rps
        yaw_rate = -ymax if yaw_rate < -ymax else ymax if yaw_rate > ymax else yaw_rate
        return roll, pitch, yaw_rate, thrust
