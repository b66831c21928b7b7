"""``fly``: a JSBSim airframe flies a plan's polyline at the scenario's V and H.

The loop: JSBSim integrates at ``sim_hz`` (about 120 Hz); every ``1 / guidance_hz`` s (20 Hz
for a fixed-wing, 10 Hz for the multirotor's outer loops) the flight is checked for failures
on the *truth*, the navigation filter takes the accelerometer and any GNSS fix that is due,
and the pilot (:mod:`flightsim.pilots`) picks the active leg and computes the inputs on the
*estimate*. Every ``1 / output_hz`` s (at most every ``MEASURE_SPACING_S`` = 0.1 s:
``flightsim.track.sample_hz``) the truth, the estimate with its covariance and the leg
guidance is flying are recorded, and every GNSS fix the filter takes is kept with its time.
The integration and guidance rates never depend on the output rate: a sample that falls
between two integration steps is the linear interpolation of the states on either side
(with the estimate and leg of the last guidance step before it), so the same seed flies the
same flight at any output rate, and samples at instants common to two rates are equal.
All randomness (GNSS noise and dropouts, accelerometer errors, gust arrivals, JSBSim's
turbulence seed) comes from the ``rng`` handed in, so the same seed gives the same track,
sample for sample.

``V`` is the airspeed a fixed-wing holds and the ground speed along the legs a multirotor
flies. Release: airborne at ``H``, wings level on the first leg's heading at ``V`` (a
multirotor slower if its speed plan needs it: a sharp bend just after the start), moving
with the air mass (trimmed, then released at air velocity + wind).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from flightsim import geodesy
from flightsim.airframes import DEFAULT_AIRFRAME, Airframe, get_airframe
from flightsim.guidance import PathGeometry
from flightsim.jsbsim_backend import JsbsimAircraft, State
from flightsim.navigation import Accelerometer, GnssReceiver, NavFilter
from flightsim.pilots import (
    Command,
    FixedWingPilot,
    MultirotorPilot,
    Nav,
    multirotor_release_speed_mps,
)
from flightsim.timelimit import plan_time_limit
from flightsim.track import FlightStatus, FlownTrack, TrackBlock, sample_hz
from planning.records import Plan
from scenarios.errors import InputError
from scenarios.model import Scenario

FaultKind = Literal["dive", "engine-out", "nan"]

#: The flight's samples are handed on (``on_samples``) and converted to the track's arrays in
#: blocks of this many simulated seconds: fewer, larger blocks cost the flight less (each is
#: a geodetic conversion, and a message to a telemetry worker), smaller ones leave less to do
#: when the flight ends.
BLOCK_S = 3.0

#: How far outside the area rectangle a flight may stray before it is ended (m).
LEAVE_AREA_MARGIN_M = 1000.0

#: a planted dive holds the elevator this far nose-down (normalised) at full throttle
_DIVE_ELEVATOR = 0.4
#: ... and a multirotor's pitch command sticks at this nose-down angle (rad)
_MR_DIVE_PITCH_RAD = math.radians(65.0)  # beyond what 2:1 thrust can hold level
# the 1-cosine gust's profile (s): rise, hold, decay
_GUST_RISE_S = 2.0
_GUST_STEADY_S = 2.0
_GUST_DECAY_S = 2.0
# loss of control: a fixed-wing past these roll and pitch angles, a multirotor tilted further
_MAX_ROLL_RAD = math.radians(100)
_MAX_PITCH_RAD = math.radians(70)
_COS_MAX_TILT = math.cos(math.radians(70))


@dataclass(frozen=True)
class Fault:
    """A planted failure (for tests and demonstrations).

    Fixed-wing: ``dive`` holds the elevator 40% nose-down at full throttle from ``at_s``,
    ``engine-out`` cuts the throttle. Multirotor: ``dive`` sticks the pitch command at 65
    degrees nose-down, ``engine-out`` cuts the thrust. Both: ``nan`` writes a NaN into
    JSBSim's wind at ``at_s``.
    """

    kind: FaultKind
    at_s: float = 0.0


@dataclass(frozen=True)
class FlyOptions:
    """Options of :func:`fly`.

    Parameters
    ----------
    airframe : str or None
        Registry name overriding the scenario's ``[uav] airframe``.
    sim_hz : float
        Target JSBSim integration rate (Hz); the rate used is the nearest multiple of the
        guidance rate (never of the output rate: samples between two integration steps are
        interpolated, so the output rate does not change the flight).
    guidance_hz : float or None
        Rate of navigation, guidance and control (Hz); default the airframe's (20 Hz for a
        fixed-wing, 10 Hz for the multirotor, whose attitude loops run inside JSBSim).
    check_envelope : bool
        Refuse a ``V`` outside the airframe's speed range (:class:`InputError`). Turn off to
        watch what happens (a stall, for instance).
    l1_period_s, l1_damping : float
        Fixed-wing L1 guidance period (s) and damping.
    acceptance_m : float or None
        Radius around the finish that ends the flight (m); default 30 m for a fixed-wing
        and 3 m for a multirotor. A fixed-wing also arrives when it passes the finish line
        (square to the final leg) within 90 m of the finish, and goes round again beyond.
    corner_tolerance_m : float
        Multirotor: the overshoot its corner speeds are planned for (m).
    time_limit_s : float or None
        Overrides ``[flight] time_limit_s``; ``0`` or ``None`` derive it from the plan's
        duration at its ground speed in the wind (:mod:`flightsim.timelimit`).
    fault : Fault or None
        A planted failure.
    """

    airframe: str | None = None
    sim_hz: float = 120.0
    guidance_hz: float | None = None
    check_envelope: bool = True
    l1_period_s: float = 15.0
    l1_damping: float = 0.75
    acceptance_m: float | None = None
    corner_tolerance_m: float = 1.5
    time_limit_s: float | None = None
    fault: Fault | None = None

    def __post_init__(self) -> None:
        for name in ("sim_hz", "guidance_hz", "l1_period_s", "l1_damping", "corner_tolerance_m"):
            v = getattr(self, name)
            if v is None:
                continue
            if not (math.isfinite(v) and v > 0):
                raise InputError(f"FlyOptions.{name}: must be a positive number, got {v!r}")
        if self.acceptance_m is not None and not self.acceptance_m > 0:
            raise InputError(f"FlyOptions.acceptance_m: must be > 0, got {self.acceptance_m!r}")


#: One recorded sample: JSBSim's truth, the navigation estimate (position, 3 floats, and
#: its covariance, ``(3, 3)`` row by row as 9 floats, as of the last guidance step) and the
#: plan's leg guidance was flying; :meth:`_Flight._convert` turns rows into a block's arrays.
_Row = tuple[State, tuple[float, ...], tuple[float, ...], int]
#: One GNSS fix the filter took: ``(t_s, east_m, north_m, up_m)`` (JSBSim's clock).
_Fix = tuple[float, float, float, float]

#: columns of a :class:`State` as an array's (:meth:`_Flight._convert`)
_T, _LAT, _LON, _ALT, _H_AGL, _VT = (
    State._fields.index(f)
    for f in ("t_s", "lat_deg", "lon_deg", "alt_m", "h_agl_m", "airspeed_mps")
)
_VEL = slice(State._fields.index("v_east_mps"), State._fields.index("v_up_mps") + 1)
_WIND = slice(State._fields.index("w_east_mps"), State._fields.index("w_up_mps") + 1)
_ATT = slice(State._fields.index("roll_rad"), State._fields.index("heading_rad") + 1)

#: builds a NamedTuple from a tuple of its fields (``Nav._make`` without its Python frame)
_new_tuple = tuple.__new__

ProgressFn = Callable[[float, float], None]
#: ``on_samples(block)``: the next BLOCK_S seconds' samples, during the flight
SamplesFn = Callable[[TrackBlock], None]


def resolve_airframe(scenario: Scenario, options: FlyOptions) -> Airframe:
    """The airframe a flight uses: the option's, else the scenario's."""
    if options.airframe is not None:
        return get_airframe(options.airframe, "--airframe")
    return get_airframe(scenario.uav.airframe or DEFAULT_AIRFRAME, "uav.airframe")


def fly(
    plan: Plan,
    scenario: Scenario,
    options: FlyOptions | None = None,
    rng: np.random.Generator | None = None,
    progress: ProgressFn | None = None,
    on_samples: SamplesFn | None = None,
) -> FlownTrack:
    """Fly ``plan`` in ``scenario`` and return the track.

    Parameters
    ----------
    plan : Plan
        The path; its ``waypoints_m`` ``(N >= 2, 2)`` are flown in order.
    scenario : Scenario
        Speed ``V`` and altitude ``H`` (``[uav]``), disturbances (``[flight]``), the GNSS
        model (``[gnss]``) and the area (geodesy, the leave-the-area check).
    options : FlyOptions, optional
    rng : numpy.random.Generator, optional
        The one source of randomness; default ``numpy.random.default_rng(scenario.seed)``.
    progress : callable, optional
        Called now and then with ``(sim_time_s, time_limit_s)``.
    on_samples : callable, optional
        Called during the flight with every :data:`BLOCK_S` simulated seconds' samples, a
        :class:`~flightsim.track.TrackBlock` (rows equal to the returned track's); the
        samples after the last call are the returned track's from ``block.start + block.n``.

    Returns
    -------
    FlownTrack
        Sampled at ``[flight] output_hz``, at least every 0.1 s (``track.sample_hz``), plus
        a last sample where the flight ended.
        ``status`` is ``completed`` only if the finish was reached; a crash, stall, NaN
        state, loss of control, leaving the area by more than 1 km or the time limit end
        the flight early with that status and a reason.

    Raises
    ------
    InputError
        The plan has no path, the airframe is unknown, or ``V`` is outside the airframe's
        speed range.
    """
    options = options or FlyOptions()
    rng = rng if rng is not None else np.random.default_rng(scenario.seed)
    airframe = resolve_airframe(scenario, options)
    if len(plan.waypoints_m) < 2:
        raise InputError(f"plan has no path to fly ({plan.reason or 'no waypoints'})")
    speed = scenario.uav.speed_mps
    if options.check_envelope or airframe.kind == "multirotor":
        airframe.check_speed(speed)
    try:
        geo = PathGeometry.from_waypoints(plan.waypoints_m)
    except ValueError as exc:
        raise InputError(f"plan: {exc}") from None
    return _Flight(plan, scenario, options, rng, airframe, geo, progress, on_samples).run()


class _Flight:
    """One flight's state machine (private: :func:`fly` is the interface)."""

    def __init__(
        self,
        plan: Plan,
        scenario: Scenario,
        options: FlyOptions,
        rng: np.random.Generator,
        airframe: Airframe,
        geo: PathGeometry,
        progress: ProgressFn | None,
        on_samples: SamplesFn | None = None,
    ) -> None:
        self.plan = plan
        self.on_samples = on_samples
        self.blocks: list[TrackBlock] = []  # rows converted so far, BLOCK_S a block
        self.sc = scenario
        self.opt = options
        self.af = airframe
        self.geo = geo
        self.progress = progress
        self.speed = scenario.uav.speed_mps
        self.alt = scenario.uav.altitude_m
        fl = scenario.flight
        record_hz = sample_hz(fl.output_hz)  # at most 0.1 s apart, to measure the link on
        self.record_hz = record_hz
        # the simulation's rates come from the guidance rate alone, never from the output
        # rate: the recording samples the flight, it does not change it
        guidance_hz = options.guidance_hz or airframe.guidance_hz
        self.m_guid = max(1, round(options.sim_hz / guidance_hz))
        self.sim_hz = guidance_hz * self.m_guid
        self.dt = 1.0 / self.sim_hz
        self.dt_g = self.m_guid * self.dt
        self.limit = plan_time_limit(plan, scenario, airframe, options.time_limit_s)
        self.time_limit_s = self.limit.limit_s
        # independent streams, so that changing one model does not reshuffle the others
        jsb_seed = int(rng.integers(1, 2**31 - 1))
        gnss_rng, imu_rng, gust_rng = rng.spawn(3)
        self.gnss = GnssReceiver(scenario.gnss, gnss_rng, self.time_limit_s + 1.0)
        self.imu = Accelerometer(imu_rng)
        self.gusts = _gust_schedule(fl.gust_mps, fl.gust_interval_s, gust_rng, self.time_limit_s)
        self.accept = options.acceptance_m or (30.0 if airframe.kind == "fixed-wing" else 3.0)
        self.block_rows = max(1, round(BLOCK_S * record_hz))
        self._fixes: list[_Fix] = []  # the fixes taken since the last block
        self._winds: list[NDArray[np.float64]] = []  # the blocks' total wind ``(n, 3)``
        self._t0_s = 0.0  # JSBSim's time of the first row
        self.fault = options.fault  # the planted fault still to act (a NaN acts once)
        self._stall_s = 0.0  # the stall timer (:meth:`_check`)
        self._crash_h_m = 1.5 if airframe.kind == "fixed-wing" else 1.0  # where gear touches
        self._gust_i = 0  # the next gust of the schedule
        self._next_gust_s = self.gusts[0][0] if self.gusts else math.inf
        self._prev_vel = (0.0, 0.0, 0.0)  # the velocity at the last guidance step
        self._inv_dt_g = 1.0 / self.dt_g
        self._waypoints = np.asarray(plan.waypoints_m, dtype=np.float64)
        self.jsb_seed = jsb_seed
        # what :meth:`_check` and :meth:`_navigate` read at every guidance step
        self._fixed_wing = airframe.kind == "fixed-wing"
        self._start = geo.points[0]
        self._width_m, self._height_m = scenario.area.width_m, scenario.area.height_m

    # ------------------------------------------------------------------ run

    def run(self) -> FlownTrack:
        ac = JsbsimAircraft(self.af, self.sim_hz)
        try:
            return self._run(ac)
        finally:
            ac.close()

    def _run(self, ac: JsbsimAircraft) -> FlownTrack:
        trim, st = self._release(ac)
        e0, n0 = self.geo.points[0]
        x0 = np.array([e0, n0, self.alt, st.v_east_mps, st.v_north_mps, st.v_up_mps])
        nav = NavFilter(self.dt_g, self.sc.gnss, x0)
        pilot = self._make_pilot(ac, trim, st)
        command = ac.set_surfaces if pilot.kind == "fixed-wing" else ac.set_attitude_command
        rows: list[_Row] = []  # the rows not converted to a block yet
        status: FlightStatus | None = None
        reason = ""
        dt, m_guid, block_rows = self.dt, self.m_guid, self.block_rows
        i = next_g = ticks = k_out = 0
        out_step, out_f = self._out_step(0)
        # the sample period in steps when every sample falls on a step (the usual case)
        stride = self.sim_hz / self.record_hz
        on_steps = abs(stride - round(stride)) < 1e-9
        stride_steps = round(stride)
        est = nav.estimate()
        est_pos, est_cov = est[:3], est[6:]
        leg = pilot.plan_leg
        t = 0.0
        prev = st
        while True:
            st = ac.state()
            t = i * dt
            # ---- samples due between the last step and this one, before guidance acts here
            while i == out_step and out_f > 0.0:
                rows.append((_lerp_state(prev, st, out_f), est_pos, est_cov, leg))
                k_out += 1
                out_step, out_f = self._out_step(k_out)
                if len(rows) >= block_rows:
                    self._hand_on(rows)
            if i == next_g:
                next_g += m_guid
                ticks += 1
                status, reason = self._check(st, t)
                if status is not None:
                    rows.append((st, est_pos, est_cov, leg))
                    break
                est = self._navigate(nav, st, t, ticks > 1)
                # what a row records of the filter until the next guidance step
                est_pos, est_cov = est[:3], est[6:]
                if t >= self._next_gust_s:
                    self._start_gusts(ac, t)
                # ---- guidance and control, on the estimate
                cmd = pilot.update(st, _new_tuple(Nav, est[:6]))
                leg = pilot.plan_leg
                if cmd is None:
                    status, reason = "completed", ""
                    rows.append((st, est_pos, est_cov, leg))
                    break
                if self.fault is not None and t >= self.fault.at_s:
                    cmd = self._faulty(ac, pilot.kind, cmd)
                command(*cmd)
                if self.progress is not None and ticks % 300 == 0:
                    self.progress(t, self.time_limit_s)
            if i == out_step:  # a sample on this step
                rows.append((st, est_pos, est_cov, leg))
                k_out += 1
                if on_steps:
                    out_step += stride_steps
                else:
                    out_step, out_f = self._out_step(k_out)
                if len(rows) >= block_rows:
                    self._hand_on(rows)
            prev = st
            # a sample between two steps needs the step before it too
            nxt = min(next_g, out_step - 1 if out_f > 0.0 and i < out_step - 1 else out_step)
            ac.step(nxt - i)
            i = nxt
        if self.progress is not None:
            self.progress(self.time_limit_s if status == "completed" else t, self.time_limit_s)
        return self._track(rows, status, reason)

    # ------------------------------------------------------------------ the loop's parts

    def _release(self, ac: JsbsimAircraft) -> tuple[dict[str, float], State]:
        """Release the aircraft at the start, on the first leg's heading, in the scenario's
        wind and turbulence; its trim values and its state at t = 0."""
        sc, geo, af = self.sc, self.geo, self.af
        e0, n0 = geo.points[0]
        lat0, lon0, _ = geodesy.enu_to_geodetic(sc.area, e0, n0, 0.0)
        release_mps = self.speed
        if af.kind == "multirotor":
            release_mps = multirotor_release_speed_mps(
                af, geo, self.speed, self.opt.corner_tolerance_m
            )
        trim = ac.initialize(
            float(lat0),
            float(lon0),
            sc.area.origin_alt_m,
            self.alt,
            release_mps,
            geo.heading_rad(0),
            self.jsb_seed,
            sc.flight.wind_mps,
        )
        ac.set_turbulence(sc.flight.turbulence)
        return trim, ac.state()

    def _make_pilot(
        self, ac: JsbsimAircraft, trim: dict[str, float], st: State
    ) -> FixedWingPilot | MultirotorPilot:
        """The airframe's pilot, its loops starting from the trim."""
        af, opt = self.af, self.opt
        if af.kind == "fixed-wing":
            return FixedWingPilot(
                af,
                self.geo,
                self.speed,
                self.alt,
                self.dt_g,
                self.sc.flight.wind_mps,
                trim["throttle"],
                st.pitch_rad,
                self.accept,
                opt.l1_period_s,
                opt.l1_damping,
            )
        return MultirotorPilot(
            af,
            self.geo,
            self.speed,
            self.alt,
            self.dt_g,
            ac.mass_kg,
            self.accept,
            opt.corner_tolerance_m,
        )

    def _navigate(self, nav: NavFilter, st: State, t: float, predict: bool) -> tuple[float, ...]:
        """The filter's step at a guidance instant: the accelerometer over the last interval
        (``predict``: from the second instant on), then the GNSS fix if one is due; the
        estimate after it (:meth:`NavFilter.estimate`)."""
        ae = an = au = 0.0
        ve, vn, vu = st.v_east_mps, st.v_north_mps, st.v_up_mps
        if predict:
            pve, pvn, pvu = self._prev_vel
            inv_dt = self._inv_dt_g
            ae, an, au = self.imu.sample(
                (ve - pve) * inv_dt, (vn - pvn) * inv_dt, (vu - pvu) * inv_dt
            )
        self._prev_vel = (ve, vn, vu)
        gnss = self.gnss
        if t + 1e-9 >= gnss.next_fix_s:  # gnss.due(t)
            e0, n0 = self._start
            z = gnss.fix(t, (e0 + st.east_m, n0 + st.north_m, st.h_agl_m))
            if z is not None:
                # on the rows' clock (JSBSim's), so a fix and a row at once tie
                self._fixes.append((st.t_s, *z))
                return nav.step(predict, ae, an, au, True, *z)
        return nav.step(predict, ae, an, au, False, 0.0, 0.0, 0.0)  # nav.advance, inlined

    def _start_gusts(self, ac: JsbsimAircraft, t: float) -> None:
        """Start the gusts whose onset has come."""
        gusts = self.gusts
        while self._gust_i < len(gusts) and gusts[self._gust_i][0] <= t:
            _, ge, gn = gusts[self._gust_i]
            ac.start_gust(ge, gn, _GUST_RISE_S, _GUST_STEADY_S, _GUST_DECAY_S)
            self._gust_i += 1
        self._next_gust_s = gusts[self._gust_i][0] if self._gust_i < len(gusts) else math.inf

    def _faulty(self, ac: JsbsimAircraft, kind: str, cmd: Command) -> Command:
        """The pilot's command as the active planted fault changes it (a NaN fault writes
        its NaN into JSBSim once and is spent)."""
        fault = self.fault
        assert fault is not None
        if fault.kind == "nan":
            ac.inject_nan()
            self.fault = None
            return cmd
        a, b, c, d = cmd
        if kind == "fixed-wing":
            if fault.kind == "dive":
                return a, _DIVE_ELEVATOR, c, 1.0  # a runaway nose-down trim
            return a, b, c, 0.0  # engine-out
        if fault.kind == "dive":
            return a, -_MR_DIVE_PITCH_RAD, c, d  # stuck nose-down: lift lost to the tilt
        return a, b, c, 0.0  # power lost

    # ------------------------------------------------------------------ helpers

    def _out_step(self, k: int) -> tuple[int, float]:
        """Where sample ``k`` (at ``k / record_hz`` s) falls: ``(step, 0.0)`` on a step, or
        ``(step, f)`` a fraction ``f`` in (0, 1) of the way from ``step - 1`` to ``step``."""
        x = k * self.sim_hz / self.record_hz
        r = round(x)
        if abs(x - r) < 1e-6:
            return r, 0.0
        c = math.ceil(x)
        return c, x - (c - 1)

    def _hand_on(self, rows: list[_Row]) -> None:
        """Convert (and hand on) the pending rows, :data:`BLOCK_S` seconds of them, as a
        block; ``rows`` is emptied."""
        block = self._convert(rows)
        rows.clear()
        if self.on_samples is not None:
            self.on_samples(block)

    def _check(self, st: State, t: float) -> tuple[FlightStatus | None, str]:
        """The failure status at this instant, if any, and its reason (on the truth);
        counts the stall timer on."""
        af = self.af
        # the fields by unpacking (one step, where each attribute is a lookup)
        (_, east, north, h, _, _, _, ve, vn, vu, _, _, _, vt, roll, pitch, _, _, _, _, alpha) = st
        # NaN and infinities propagate through a sum: one test for all of them
        total = east + north + h + ve + vn + vu + roll + pitch + vt
        if not math.isfinite(total):
            return "diverged", f"the simulation state became NaN/infinite at t = {t:.2f} s"
        if h < self._crash_h_m:
            return (
                "crashed",
                f"hit the ground at t = {t:.2f} s, descending at {-vu:.1f} m/s",
            )
        if self._fixed_wing:
            # the stall timer counts up while the angle of attack is past the stall angle
            # (1 per s) or the airspeed below the 1-g stall speed (0.5 per s)
            if alpha > af.stall_alpha_rad:
                self._stall_s += self.dt_g
            elif vt < af.stall_speed_mps:
                self._stall_s += 0.5 * self.dt_g
            else:
                self._stall_s = 0.0
            if self._stall_s >= 0.5:
                return (
                    "stalled",
                    f"stalled at t = {t:.2f} s: angle of attack "
                    f"{math.degrees(st.alpha_rad):.1f} deg "
                    f"(stall {math.degrees(af.stall_alpha_rad):.0f}), airspeed "
                    f"{st.airspeed_mps:.1f} m/s (1-g stall speed {af.stall_speed_mps:g} m/s)",
                )
            if abs(roll) > _MAX_ROLL_RAD or abs(pitch) > _MAX_PITCH_RAD:
                return (
                    "diverged",
                    f"lost control at t = {t:.2f} s (roll {math.degrees(st.roll_rad):.0f} deg, "
                    f"pitch {math.degrees(st.pitch_rad):.0f} deg)",
                )
        elif math.cos(roll) * math.cos(pitch) < _COS_MAX_TILT:
            return "diverged", f"lost control at t = {t:.2f} s (tilt beyond 70 deg)"
        e0, n0 = self._start
        e, n = e0 + east, n0 + north
        out = max(-e, e - self._width_m, -n, n - self._height_m)
        if out > LEAVE_AREA_MARGIN_M:
            return (
                "left-area",
                f"{out:.0f} m outside the area at t = {t:.2f} s "
                f"(limit {LEAVE_AREA_MARGIN_M:.0f} m)",
            )
        if t >= self.time_limit_s:
            return "timeout", f"time limit of {self.time_limit_s:.0f} s reached ({self.limit.rule})"
        return None, ""

    def _converted(self) -> int:
        """Rows converted to blocks so far."""
        return self.blocks[-1].start + self.blocks[-1].n if self.blocks else 0

    def _convert(self, rows: list[_Row]) -> TrackBlock:
        """The pending rows as a block (what ``on_samples`` is handed), with the fixes
        taken since the last block (then forgotten). The returned track is made of these
        blocks, so what was handed on is what it holds, bit for bit."""
        start = self._converted()
        s = np.array([r[0] for r in rows], dtype=np.float64).reshape(-1, len(State._fields))
        lat, lon, alt = s[:, _LAT].copy(), s[:, _LON].copy(), s[:, _ALT].copy()
        e, n, _ = geodesy.geodetic_to_enu(self.sc.area, lat, lon, alt)
        pos = np.column_stack([e, n, s[:, _H_AGL]])
        leg = np.array([r[3] for r in rows], dtype=np.int64)
        fx = np.asarray(self._fixes, dtype=np.float64).reshape(-1, 4)
        self._fixes.clear()
        self._winds.append(s[:, _WIND].copy())
        t0 = self._t0_s if self.blocks else float(s[0, _T])
        self._t0_s = t0
        block = TrackBlock(
            start,
            s[:, _T] - t0,
            pos,
            lat,
            lon,
            alt,
            s[:, _VEL].copy(),
            s[:, _ATT].copy(),
            s[:, _VT].copy(),
            leg,
            self._cross_track(pos, leg),
            np.array([r[1] for r in rows], dtype=np.float64).reshape(-1, 3),
            np.array([r[2] for r in rows], dtype=np.float64).reshape(-1, 3, 3),
            fx[:, 0] - t0,
            fx[:, 1:4].copy(),
        )
        self.blocks.append(block)
        return block

    def _cross_track(self, pos: NDArray[np.float64], leg: NDArray[np.int64]) -> NDArray[np.float64]:
        """Signed distance of ``pos`` from the leg guidance was flying (+ right of travel)."""
        pts = self._waypoints
        d = pts[leg + 1] - pts[leg]
        norm = np.hypot(d[:, 0], d[:, 1])
        norm = np.where(norm > 0, norm, 1.0)
        rel = pos[:, :2] - pts[leg]
        return (rel[:, 0] * d[:, 1] - rel[:, 1] * d[:, 0]) / norm

    def _track(self, rows: list[_Row], status: FlightStatus | None, reason: str) -> FlownTrack:
        if rows:  # the last rows: the caller takes them from the track
            self._convert(rows)
        whole = TrackBlock.concat(self.blocks)  # a flight has a row at least: where it ended
        vel = whole.vel_enu_mps
        wind = np.concatenate(self._winds)
        return FlownTrack(
            t_s=whole.t_s,
            pos_enu_m=whole.pos_enu_m,
            lat_deg=whole.lat_deg,
            lon_deg=whole.lon_deg,
            alt_m=whole.alt_m,
            vel_enu_mps=vel,
            air_vel_enu_mps=vel - wind,
            airspeed_mps=whole.airspeed_mps,
            attitude_rad=whole.attitude_rad,
            nav_pos_enu_m=whole.nav_pos_enu_m,
            leg=whole.leg,
            cross_track_m=whole.cross_track_m,
            status=status or "timeout",
            reason=reason,
            airframe=self.af.name,
            output_hz=self.sc.flight.output_hz,
            waypoints_m=self._waypoints.copy(),
            wind_enu_mps=wind,
            gnss_t_s=whole.gnss_t_s,
            gnss_enu_m=whole.gnss_enu_m,
            nav_cov_enu_m2=whole.nav_cov_enu_m2,
            speed_mps=self.speed,
            altitude_m=self.alt,
        )


def _lerp_state(a: State, b: State, f: float) -> State:
    """The state a fraction ``f`` of the way from ``a`` to ``b`` (one integration step
    apart): linear in every field, the heading along the shorter way round."""
    out = [x + f * (y - x) for x, y in zip(a, b, strict=True)]
    dh = (b.heading_rad - a.heading_rad + math.pi) % (2.0 * math.pi) - math.pi
    out[State._fields.index("heading_rad")] = (a.heading_rad + f * dh) % (2.0 * math.pi)
    return State(*out)


def _gust_schedule(
    gust_mps: float, interval_s: float, rng: np.random.Generator, horizon_s: float
) -> tuple[tuple[float, float, float], ...]:
    """Gust onsets ``(t_s, east_mps, north_mps)``: Poisson arrivals, uniform directions."""
    if gust_mps <= 0:
        return ()
    out = []
    t = float(rng.exponential(interval_s))
    while t < horizon_s:
        az = float(rng.uniform(0.0, 2.0 * math.pi))
        out.append((t, gust_mps * math.sin(az), gust_mps * math.cos(az)))
        t += max(float(rng.exponential(interval_s)), 6.0)  # one 6 s gust at a time
    return tuple(out)
