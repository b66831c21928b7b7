"""What the flight loop does per step, counted: no JSBSim property looked up by name in
flight, no model output written, the written-out autopilot equal to its clipped reference,
and the filter's float path equal to its array path."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from flightsim.airframes import AIRFRAMES, G_MPS2
from flightsim.control import FixedWingAutopilot, MultirotorController, _clip
from flightsim.guidance import PathGeometry, l1_lateral_accel, leg_frame, wrap_pi
from flightsim.jsbsim_backend import JsbsimAircraft
from flightsim.navigation import Accelerometer, GnssReceiver, NavFilter, _dropout_schedule
from flightsim.pilots import MultirotorPilot, Nav, Sensed
from scenarios.model import Gnss


class _CountingFdm:
    """A stand-in for ``FGFDMExec`` that counts the name lookups (``fdm[name]``)."""

    def __init__(self, fdm: Any) -> None:
        self._fdm = fdm
        self.lookups = 0

    def __getitem__(self, name: str) -> Any:
        self.lookups += 1
        return self._fdm[name]

    def __setitem__(self, name: str, value: float) -> None:
        self.lookups += 1
        self._fdm[name] = value

    def __getattr__(self, name: str) -> Any:
        return getattr(self._fdm, name)


def _released(name: str, model_outputs: bool = False) -> JsbsimAircraft:
    ac = JsbsimAircraft(AIRFRAMES[name], 120.0, model_outputs=model_outputs)
    ac.initialize(35.78, -78.64, 100.0, 90.0, 50.0, math.radians(90.0), seed=1)
    return ac


def test_flight_steps_look_no_property_up_by_name() -> None:
    """A guidance step's reads and writes go through the nodes resolved at load."""
    for name in ("c172x", "c310", "quad"):
        ac = _released(name)
        try:
            counting = _CountingFdm(ac._fdm)
            ac._fdm = counting
            for _ in range(5):
                st = ac.state()
                if AIRFRAMES[name].kind == "fixed-wing":
                    ac.set_surfaces(0.0, 0.0, 0.0, 0.7)
                else:
                    ac.set_attitude_command(0.0, 0.0, 0.0, 170.0)
                ac.step(6)
            assert counting.lookups == 0, name
            assert math.isfinite(st.east_m)
        finally:
            ac.close()


def test_node_reads_equal_named_reads() -> None:
    ac = _released("c172x")
    try:
        ac.set_surfaces(0.1, -0.05, 0.02, 0.8)
        ac.step(30)
        st = ac.state()
        f = ac._fdm
        assert st.v_up_mps == -f["velocities/v-down-fps"] * 0.3048
        assert st.heading_rad == f["attitude/psi-rad"]
        assert st.alpha_rad == f["aero/alpha-rad"]
        assert f["fcs/aileron-cmd-norm"] == 0.1
        assert f["fcs/throttle-cmd-norm"] == 0.8
    finally:
        ac.close()


def _output_lines(ac: JsbsimAircraft) -> int:
    return sum(len(p.read_text().splitlines()) for p in Path(ac._outdir.name).glob("*.csv"))


def test_model_outputs_are_off_unless_asked_for() -> None:
    """The c172x's own CSV output gets no rows in flight (its header only), unless kept."""
    off, on = _released("c172x"), _released("c172x", model_outputs=True)
    try:
        before_off, before_on = _output_lines(off), _output_lines(on)
        off.step(240)
        on.step(240)
        assert _output_lines(off) == before_off
        assert _output_lines(on) >= before_on + 10  # 2 s at the model's 10 Hz
        np.testing.assert_array_equal(off.state(), on.state())  # outputs only report
    finally:
        off.close()
        on.close()


def _reference_update(ap: FixedWingAutopilot, *args: float) -> tuple[float, ...]:
    """The autopilot's step with every limit applied by :func:`_clip` (the reference the
    written-out clips must equal)."""
    lat, h_m, climb, airspeed, roll, pitch, p, q, r = args
    g, dt = ap.g, ap.dt
    bank = _clip(math.atan2(lat, G_MPS2), -ap.bank_limit, ap.bank_limit)
    e_roll = bank - roll
    ap._roll_i = _clip(ap._roll_i + g.roll_i * e_roll * dt, -0.2, 0.2)
    aileron = _clip(g.roll_p * e_roll + ap._roll_i - g.roll_d * p, -1.0, 1.0)
    r_turn = G_MPS2 * math.tan(roll) / max(airspeed, 1.0)
    rudder = _clip(g.yaw_damper * (r - r_turn), -1.0, 1.0)
    climb_cmd = _clip(g.alt_p * (ap.altitude_m - h_m), -g.max_climb_mps, g.max_climb_mps)
    err = climb_cmd - climb
    turn_ff = 0.5 * (1.0 / max(math.cos(roll), 0.5) - 1.0)
    pitch_cmd = ap._pitch_i + g.climb_p * err + turn_ff
    if g.min_pitch_rad < pitch_cmd < g.max_pitch_rad:
        ap._pitch_i += g.climb_i * err * dt
    pitch_cmd = _clip(pitch_cmd, g.min_pitch_rad, g.max_pitch_rad)
    elevator = _clip(-g.pitch_p * (pitch_cmd - pitch) + g.pitch_d * q, -1.0, 1.0)
    verr = ap.airspeed_mps - airspeed
    throttle = ap._thr_i + g.speed_p * verr
    if 0.0 < throttle < 1.0:
        ap._thr_i += g.speed_i * verr * dt
    return aileron, elevator, rudder, _clip(throttle, 0.0, 1.0)


_f = st.floats
_inputs = st.lists(
    st.tuples(
        _f(-40.0, 40.0),  # lateral acceleration: beyond the bank limit both ways
        _f(0.0, 200.0),  # height
        _f(-15.0, 15.0),  # climb rate
        _f(0.0, 90.0),  # airspeed, through the 1 m/s floor
        _f(-1.5, 1.5),  # roll
        _f(-0.8, 0.8),  # pitch
        _f(-2.0, 2.0),
        _f(-2.0, 2.0),
        _f(-2.0, 2.0),  # body rates
    ),
    min_size=1,
    max_size=30,
)


@settings(max_examples=60, deadline=None)
@given(_inputs)
def test_autopilot_equals_its_clipped_reference(steps: list[tuple[float, ...]]) -> None:
    """Step for step (integrators included) the same operations in the same order: equal.
    (A long guidance interval, 0.5 s, drives the integrators into their limits.)"""
    a = FixedWingAutopilot(AIRFRAMES["c172x"], 90.0, 50.0, 0.6, 0.02, 0.5)
    b = FixedWingAutopilot(AIRFRAMES["c172x"], 90.0, 50.0, 0.6, 0.02, 0.5)
    for args in steps:
        assert a.update(*args) == _reference_update(b, *args)
        assert (a._roll_i, a._pitch_i, a._thr_i) == (b._roll_i, b._pitch_i, b._thr_i)


def _reference_mr_update(c: MultirotorController, *args: float) -> tuple[float, ...]:
    """The multirotor controller's step with :func:`_clip` and :func:`wrap_pi`."""
    v_cmd_e, v_cmd_n, h_m, v_e, v_n, v_u, heading_cmd, heading, a_ff_e, a_ff_n = args
    g, dt = c.g, c.dt
    ee, en = v_cmd_e - v_e, v_cmd_n - v_n
    ae = g.vel_p * ee + c._ie + a_ff_e
    an = g.vel_p * en + c._in + a_ff_n
    climb_cmd = _clip(g.alt_p * (c.altitude_m - h_m), -g.max_climb_mps, g.max_climb_mps)
    eu = climb_cmd - v_u
    au = g.climb_p * eu + c._iu
    a_h_max = (G_MPS2 + au) * math.tan(c.tilt_limit)
    ah = math.hypot(ae, an)
    if ah > a_h_max > 0:
        ae *= a_h_max / ah
        an *= a_h_max / ah
    else:
        c._ie += g.vel_i * ee * dt
        c._in += g.vel_i * en * dt
    c._iu = _clip(c._iu + g.climb_i * eu * dt, -3.0, 3.0)
    s, co = math.sin(heading), math.cos(heading)
    a_fwd = ae * s + an * co
    a_right = ae * co - an * s
    lift = max(G_MPS2 + au, 0.2 * G_MPS2)
    pitch = -math.atan2(a_fwd, lift)
    roll = math.atan2(a_right * math.cos(pitch), lift)
    thrust = c.mass_kg * lift / max(math.cos(roll) * math.cos(pitch), 0.3)
    yaw_rate = _clip(
        g.yaw_p * wrap_pi(heading_cmd - heading), -g.max_yaw_rate_rps, g.max_yaw_rate_rps
    )
    return roll, pitch, yaw_rate, thrust


_mr_inputs = st.lists(
    st.tuples(
        *[_f(-30.0, 30.0)] * 2,  # velocity command
        _f(0.0, 200.0),  # height
        *[_f(-30.0, 30.0)] * 3,  # velocity
        *[_f(-7.0, 7.0)] * 2,  # headings, beyond a turn both ways
        *[_f(-5.0, 5.0)] * 2,  # acceleration feed-forward
    ),
    min_size=1,
    max_size=30,
)


@settings(max_examples=60, deadline=None)
@given(_mr_inputs)
def test_multirotor_controller_equals_its_clipped_reference(
    steps: list[tuple[float, ...]],
) -> None:
    a = MultirotorController(AIRFRAMES["quad"], 18.0, 90.0, 0.5)
    b = MultirotorController(AIRFRAMES["quad"], 18.0, 90.0, 0.5)
    for args in steps:
        assert a.update(*args) == _reference_mr_update(b, *args)
        assert (a._ie, a._in, a._iu) == (b._ie, b._in, b._iu)


def test_filter_float_path_equals_array_path() -> None:
    """``predict_enu`` (floats, the flight's) and ``predict`` (an array) run one kernel on
    the same numbers; the accelerometer's ``sample`` and ``measure`` draw one stream."""
    gnss = Gnss(sigma_h_m=1.5, sigma_v_m=3.0)
    x0 = np.array([10.0, -20.0, 90.0, 50.0, 1.0, 0.0])
    a, b = NavFilter(0.05, gnss, x0), NavFilter(0.05, gnss, x0)
    imu_a = Accelerometer(np.random.default_rng(3))
    imu_b = Accelerometer(np.random.default_rng(3))
    rng = np.random.default_rng(4)
    for i in range(2100):  # past the accelerometer's noise block of 1024
        ae, an, au = rng.normal(size=3).tolist()
        a.predict_enu(*imu_a.sample(ae, an, au))
        b.predict(imu_b.measure(ae, an, au))
        if i % 4 == 0:
            z = rng.normal(size=3) * 5.0
            a.update(z)
            b.update(z)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.P, b.P)


def test_gnss_fixes_draw_the_noise_of_one_fix_at_a_time() -> None:
    """Fix ``k`` is ``truth + bias + sigma * z`` with ``z`` the generator's normals
    ``3k .. 3k + 2`` after the dropout schedule's draws (blocks of draws change nothing),
    dropouts included: a lost fix still uses up its three."""
    gnss = Gnss(
        sigma_h_m=1.5,
        sigma_v_m=3.0,
        bias_m=(0.5, -0.25, 1.0),
        dropout_rate_per_min=6.0,
        dropout_duration_s=2.0,
    )
    rx = GnssReceiver(gnss, np.random.default_rng(9), 200.0)
    ref = np.random.default_rng(9)
    assert _dropout_schedule(gnss, ref, 200.0) == rx.dropouts_s
    sigma = np.array([1.5, 1.5, 3.0])
    bias = np.array([0.5, -0.25, 1.0])
    lost = 0
    for k in range(600):  # past the receiver's block of draws
        t = k * rx.period_s
        truth = (100.0 + k, -50.0 + 0.5 * k, 90.0)
        expected = np.asarray(truth) + bias + ref.standard_normal(3) * sigma
        got = rx.fix(t, truth)
        if rx.in_dropout(t):
            assert got is None
            lost += 1
        else:
            assert got == tuple(expected.tolist())
    assert 0 < lost < 600


def _reference_l1(
    cross_m: float, ue: float, un: float, ve: float, vn: float, period: float, damping: float
) -> float:
    """L1 guidance with ``max``/``min`` (the reference for the written-out limits)."""
    vg = math.hypot(ve, vn)
    if vg < 0.1:
        return 0.0
    l1 = max(damping * period * vg / math.pi, 10.0)
    nu2 = math.atan2(ve * un - vn * ue, ve * ue + vn * un)
    eta = -(math.asin(max(-0.7071, min(0.7071, cross_m / l1))) + 0.0) - nu2
    eta = max(-0.5 * math.pi, min(0.5 * math.pi, eta))
    return 4.0 * damping * damping * vg * vg / l1 * math.sin(eta)


@settings(max_examples=200, deadline=None)
@given(
    st.one_of(_f(-500.0, 500.0), st.just(math.nan)),
    _f(-math.pi, math.pi),
    _f(-40.0, 40.0),
    _f(-40.0, 40.0),
    _f(2.0, 30.0),
)
def test_l1_equals_its_min_max_reference(
    cross: float, leg_dir: float, ve: float, vn: float, period: float
) -> None:
    ue, un = math.sin(leg_dir), math.cos(leg_dir)
    got = l1_lateral_accel(cross, ue, un, ve, vn, period, 0.75)
    want = _reference_l1(cross, ue, un, ve, vn, period, 0.75)
    assert got == want or (math.isnan(got) and math.isnan(want))


def _dense_predict(
    x: np.ndarray, P: np.ndarray, F: np.ndarray, B: np.ndarray, Q: np.ndarray, u: list[float]
) -> tuple[np.ndarray, np.ndarray]:
    """``F x + B u`` and ``F P F^T + Q`` as dense sums over every index in order (floats,
    no numpy product: the order of the additions is the one written here)."""
    n = len(x)
    xn = np.empty(n)
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += float(F[i, j]) * float(x[j])
        for j in range(3):
            s += float(B[i, j]) * u[j]
        xn[i] = s
    fp = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            s = 0.0
            for k in range(n):
                s += float(F[i, k]) * float(P[k, j])
            fp[i, j] = s
    pn = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            s = 0.0
            for k in range(n):
                s += float(fp[i, k]) * float(F[j, k])
            pn[i, j] = s + float(Q[i, j])
    return xn, pn


def test_prediction_over_f_nonzeros_equals_the_dense_product_bit_for_bit() -> None:
    """The kernel sums over F's nonzero entries only; the result is the dense product's,
    bit for bit, step after step (with fixes between, so that P fills in)."""
    from flightsim import _navkernels

    gnss = Gnss(sigma_h_m=1.5, sigma_v_m=3.0)
    nav = NavFilter(0.05, gnss, np.array([10.0, -20.0, 90.0, 50.0, 1.0, -0.5]))
    x, P = nav.x.copy(), nav.P.copy()
    rng = np.random.default_rng(8)
    for i in range(60):
        u = (rng.normal(size=3) * 3.0).tolist()
        x, P = _dense_predict(x, P, nav.F, nav.B, nav.Q, u)
        nav.predict_enu(*u)
        np.testing.assert_array_equal(nav.x, x)
        np.testing.assert_array_equal(nav.P, P)
        if i % 3 == 0:
            z = rng.normal(size=3) * 5.0
            nav.update(z)
            # nav.R is the view step() hands the kernel: its one compiled specialisation
            _navkernels.update_position(x, P, nav.R, z)
            np.testing.assert_array_equal(nav.P, P)


def test_a_guidance_step_in_one_call_equals_its_parts() -> None:
    """``advance`` (the flight's one call a guidance step) does what ``predict_enu`` then
    ``update`` do, bit for bit, and returns the estimate ``estimate`` reads."""
    gnss = Gnss(sigma_h_m=1.5, sigma_v_m=3.0)
    x0 = np.array([10.0, -20.0, 90.0, 50.0, 1.0, 0.0])
    a, b = NavFilter(0.05, gnss, x0), NavFilter(0.05, gnss, x0)
    assert a.estimate() == tuple(x0.tolist()) + tuple(a.pos_cov.ravel().tolist())
    rng = np.random.default_rng(9)
    for i in range(200):
        acc = tuple(rng.normal(size=3).tolist()) if i else None
        fix = tuple((rng.normal(size=3) * 5.0).tolist()) if i % 4 == 0 else None
        got = a.advance(acc, fix)
        if acc is not None:
            b.predict_enu(*acc)
        if fix is not None:
            b.update(fix)
        np.testing.assert_array_equal(a.x, b.x)
        np.testing.assert_array_equal(a.P, b.P)
        assert got == b.estimate()


def _reference_mr_pilot_update(pilot: MultirotorPilot, st: Any, nav: Nav) -> Any:
    """The multirotor pilot's speed plan with ``min`` and ``max`` (the reference the
    written-out limits must equal); the controller is the pilot's own."""
    geo = pilot.geo
    pe, pn = nav.e_m, nav.n_m
    along, cross = leg_frame(geo, pilot.leg, pe, pn)
    while pilot.leg < pilot._last and along >= geo.length_m[pilot.leg]:
        pilot.leg += 1
        along, cross = leg_frame(geo, pilot.leg, pe, pn)
    ux, uy = geo.unit[pilot.leg]
    remaining = geo.length_m[pilot.leg] - along
    last = pilot.leg == pilot._last
    fe, fn = geo.points[-1]
    if last and math.hypot(pe - fe, pn - fn) <= pilot.accept:
        return None
    v_brake = math.sqrt(pilot.corner[pilot.leg] ** 2 + 2.0 * pilot.decel * max(remaining, 0.0))
    v_along = min(pilot.speed, v_brake, pilot._v_along + pilot.decel * pilot.dt)
    a_ff = -pilot.decel if v_brake < pilot.speed else 0.0
    if last:
        v_along = max(-v_brake, min(v_along, 0.8 * remaining))
        if v_along < v_brake:
            a_ff = 0.0
    pilot._v_along = v_along
    g = pilot.ctl.g
    v_cross = max(-g.max_cross_mps, min(g.max_cross_mps, -g.cross_p * cross))
    return pilot.ctl.update(
        v_along * ux + v_cross * uy,
        v_along * uy - v_cross * ux,
        nav.u_m,
        nav.ve_mps,
        nav.vn_mps,
        nav.vu_mps,
        math.atan2(ux, uy),
        st.heading_rad,
        a_ff * ux,
        a_ff * uy,
    )


_WAYPOINTS = np.array([[0.0, 0.0], [120.0, 0.0], [120.0, 80.0], [40.0, 160.0]])
_mr_states = st.lists(
    st.tuples(
        _f(-50.0, 250.0),  # east: before the start, past the bends and the finish
        _f(-50.0, 250.0),  # north
        _f(-25.0, 25.0),  # east velocity
        _f(-25.0, 25.0),  # north velocity
        _f(-7.0, 7.0),  # heading
    ),
    min_size=1,
    max_size=40,
)


@settings(max_examples=60, deadline=None)
@given(_mr_states)
def test_multirotor_pilot_equals_its_min_max_reference(steps: list[tuple[float, ...]]) -> None:
    """The speed plan's limits written out return what ``min`` and ``max`` return, leg
    switches, braking, the finish and the speed-up limit included (a long interval, 0.5 s)."""
    geo = PathGeometry.from_waypoints(_WAYPOINTS)
    args = (AIRFRAMES["quad"], geo, 15.0, 90.0, 0.5, 18.0, 3.0, 1.5)
    a, b = MultirotorPilot(*args), MultirotorPilot(*args)
    for e, n, ve, vn, heading in steps:
        nav = Nav(e, n, 90.0, ve, vn, 0.0)
        sensed = Sensed(15.0, 0.0, 0.0, heading, 0.0, 0.0, 0.0)
        assert a.update(sensed, nav) == _reference_mr_pilot_update(b, sensed, nav)
        assert (a.leg, a._v_along) == (b.leg, b._v_along)


def test_filter_step_equals_advance() -> None:
    """The flight's bound kernel (``NavFilter.step``) and ``advance`` step alike."""
    gnss = Gnss(sigma_h_m=1.5, sigma_v_m=3.0)
    x0 = np.array([10.0, -20.0, 90.0, 50.0, 1.0, 0.0])
    a, b = NavFilter(0.05, gnss, x0), NavFilter(0.05, gnss, x0)
    rng = np.random.default_rng(5)
    for i in range(300):
        u = tuple(rng.normal(size=3).tolist()) if i else None
        z = tuple((rng.normal(size=3) * 5.0).tolist()) if i % 3 == 0 else None
        got = a.step(u is not None, *(u or (0.0, 0.0, 0.0)), z is not None, *(z or (0.0,) * 3))
        assert got == b.advance(u, z)
    np.testing.assert_array_equal(a.P, b.P)
