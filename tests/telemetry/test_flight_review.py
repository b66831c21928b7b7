"""The flight-review channels of a JSBSim flight's log, read back with the ``mcap`` reader and
decoded with the Foxglove SDK's own schemas: the GNSS fixes at the GNSS rate, the filter's
estimate with its covariance, airspeed against ground speed in a steady wind, and the leg
guidance flew."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import foxglove.messages as fm
import numpy as np
import pytest
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from mcap.reader import make_reader

from flightsim.geodesy import geodetic_to_enu
from flightsim.simulate import FlyOptions, fly
from flightsim.track import FlownTrack, TrackBlock
from scenarios.model import Scenario
from telemetry.encoding import epoch_ns
from telemetry.stream import FlightEnd, RunTelemetry, TelemetrySetup
from tests.flightsim.conftest import plan, scenario

WAYPOINTS = [[500.0, 500.0], [3000.0, 500.0], [3000.0, 2200.0], [1000.0, 2200.0]]
WIND = np.array([3.0, -4.0])


def _decoder(cls: Any) -> Any:
    """bytes -> message, from the SDK's own schema of ``cls`` (its FileDescriptorSet)."""
    schema = cls.get_schema()
    pool = descriptor_pool.DescriptorPool()
    for fd in descriptor_pb2.FileDescriptorSet.FromString(schema.data).file:
        pool.Add(fd)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name)).FromString


@pytest.fixture(scope="module")
def flown(tmp_path_factory: pytest.TempPathFactory) -> tuple[Scenario, FlownTrack, Path]:
    """A c172x flight of three legs in a steady wind (no stations: the link is not under test
    here), its log written from the blocks the
    flight handed on (as the worker gets them): ``(scenario, track, log)``."""
    sc = scenario(flight={"wind_mps": tuple(WIND)})
    p = plan(WAYPOINTS, sc.uav.speed_mps)
    blocks: list[TrackBlock] = []
    track = fly(p, sc, FlyOptions(), np.random.default_rng(4), on_samples=blocks.append)
    assert track.status == "completed", track.reason
    out = tmp_path_factory.mktemp("review") / "run.mcap"
    tel = RunTelemetry(TelemetrySetup(sc, p, track.airframe, np.random.default_rng(5), out))
    for b in blocks:
        tel.add(b)
    tel.add(track.block(sum(b.n for b in blocks)))
    tel.finish(FlightEnd(track.status, track.reason))
    return sc, track, out


def _messages(path: Path, topic: str) -> list[tuple[int, Any]]:
    with path.open("rb") as f:
        reader = make_reader(f, validate_crcs=True)
        out = []
        decode = None
        for schema, ch, m in reader.iter_messages(topics=[topic]):
            if decode is None:
                decode = _decoder(fm.LocationFix) if ch.message_encoding == "protobuf" else None
                assert schema is not None
            out.append((m.log_time, decode(m.data) if decode else json.loads(m.data)))
    return out


def _enu(sc: Scenario, track: FlownTrack, fixes: list[tuple[int, Any]]) -> np.ndarray:
    """The messages' positions in the area's frame: east and north from their latitude and
    longitude, up as the track's (its height above the ground) plus their altitude over the
    true position's at the first sample at or after each (what a fix's altitude means)."""
    lat = np.array([m.latitude for _, m in fixes])
    lon = np.array([m.longitude for _, m in fixes])
    alt = np.array([m.altitude for _, m in fixes])
    e, n, _ = geodetic_to_enu(sc.area, lat, lon, alt)
    t_s = (np.array([t for t, _ in fixes]) - epoch_ns(sc.mission.start_time)) / 1e9
    near = np.searchsorted(track.t_s, t_s - 1e-6, side="left")
    up = track.pos_enu_m[near, 2] + alt - track.alt_m[near]
    return np.column_stack([e, n, up])


def test_blocks_carry_the_fixes_and_the_new_columns(flown) -> None:
    """However the track is cut, its blocks share the fixes out: each fix once, in order."""
    _, track, _ = flown
    cuts = [0, 1, 7, 7, 100, track.n - 1, track.n]
    parts = [track.block(a, b) for a, b in zip(cuts[:-1], cuts[1:], strict=True)]
    whole = TrackBlock.concat(parts)
    np.testing.assert_array_equal(whole.gnss_t_s, track.gnss_t_s)
    np.testing.assert_array_equal(whole.gnss_enu_m, track.gnss_enu_m)
    for part in parts:
        if part.n:
            assert (part.gnss_t_s <= part.t_s[-1]).all()
    for name in ("airspeed_mps", "leg", "cross_track_m", "nav_pos_enu_m", "nav_cov_enu_m2"):
        np.testing.assert_array_equal(getattr(whole, name), getattr(track, name), err_msg=name)


def test_gnss_fixes_at_the_gnss_rate_with_the_receivers_noise(flown) -> None:
    sc, track, log = flown
    fixes = _messages(log, "/gnss/fix")
    rate = sc.gnss.rate_hz
    # a fix every 1 / rate s from t = 0, no dropouts in this scenario
    assert len(fixes) == int(np.floor(track.duration_s * rate + 1e-6)) + 1
    t = np.array([t for t, _ in fixes], dtype=np.int64)
    epoch = t[0]
    np.testing.assert_allclose((t - epoch) / 1e9, np.arange(len(t)) / rate, atol=1e-6)
    enu = _enu(sc, track, fixes)
    np.testing.assert_allclose(enu, track.gnss_enu_m, atol=5e-3)  # telemetry.geo.NearGeodetic
    # noisy measurements of the truth: the horizontal error is the receiver's sigma
    truth = np.column_stack(
        [np.interp(track.gnss_t_s, track.t_s, track.pos_enu_m[:, k]) for k in range(3)]
    )
    err = enu[:, :2] - truth[:, :2]
    assert 0.7 * sc.gnss.sigma_h_m < err.std() < 1.3 * sc.gnss.sigma_h_m
    diagonal = fm.LocationFixPositionCovarianceType.DiagonalKnown.value
    for _, m in fixes:
        assert m.position_covariance_type == diagonal
        h, v = sc.gnss.sigma_h_m**2, sc.gnss.sigma_v_m**2
        assert list(m.position_covariance) == pytest.approx([h, 0, 0, 0, h, 0, 0, 0, v])


def test_the_estimate_carries_the_filters_covariance(flown) -> None:
    sc, track, log = flown
    est = _messages(log, "/nav/estimate")
    step = round(sc.flight.output_hz / sc.gnss.rate_hz)
    rows = sorted(set(range(0, track.n, step)) | {track.n - 1})
    assert len(est) == len(rows)
    np.testing.assert_allclose(_enu(sc, track, est), track.nav_pos_enu_m[rows], atol=5e-3)
    cov = np.array([list(m.position_covariance) for _, m in est]).reshape(-1, 3, 3)
    for _, m in est:
        assert m.position_covariance_type == fm.LocationFixPositionCovarianceType.Known.value
    np.testing.assert_array_equal(cov, track.nav_cov_enu_m2[rows])  # row-major ENU, as P is
    np.testing.assert_array_equal(cov, np.transpose(cov, (0, 2, 1)))
    assert np.linalg.eigvalsh(cov).min() > 0.0
    # a fused estimate beats a single fix (after the first few)
    late = cov[len(cov) // 4 :]
    assert (late[:, 0, 0] < sc.gnss.sigma_h_m**2).all()
    assert (late[:, 2, 2] < sc.gnss.sigma_v_m**2).all()


def test_the_covariance_is_the_filters_p_after_each_fix(flown) -> None:
    """P does not depend on the measurements: filterpy (the flight's NavFilter, fresh) fed
    the same schedule (a prediction every guidance step after the first, an update at each
    recorded fix) gives the recorded covariance at every sample; its trace drops at each fix
    and grows between them."""
    from flightsim.navigation import NavFilter

    sc, track, _ = flown
    dt = 1.0 / sc.flight.output_hz  # the c172x's guidance rate is the output rate here
    nav = NavFilter(dt, sc.gnss, np.zeros(6))
    fix_at = set(np.round(track.gnss_t_s / dt).astype(int).tolist())
    want = []
    for j in range(track.n):
        if j >= 1:
            nav.predict(np.zeros(3))
        if j in fix_at:
            nav.update(np.zeros(3))
        want.append(nav.pos_cov.copy())
    np.testing.assert_allclose(track.nav_cov_enu_m2, np.array(want), rtol=1e-9, atol=1e-12)
    tr = np.trace(track.nav_cov_enu_m2, axis1=1, axis2=2)
    fixed = np.array([j in fix_at for j in range(1, track.n)])
    assert (np.diff(tr)[fixed] < 0).all()
    assert (np.diff(tr)[~fixed] > 0).all()


def test_the_active_leg_is_the_one_guidance_flew(flown) -> None:
    sc, track, log = flown
    rows = [m for _, m in _messages(log, "/flight/state")]
    legs = np.array([r["active_leg"] for r in rows])
    assert (np.diff(legs) >= 0).all()
    assert legs[0] == 0 and legs[-1] == len(WAYPOINTS) - 2
    step = round(sc.flight.output_hz / sc.gnss.rate_hz)
    idx = sorted(set(range(0, track.n, step)) | {track.n - 1})
    np.testing.assert_array_equal(legs, track.leg[idx])
    # at a corner guidance switches before the nearest leg does (it turns in early), so the
    # logged leg is not the nearest one after the fact
    wp = np.asarray(WAYPOINTS)
    pos = track.pos_enu_m[idx, :2]
    d_next = np.hypot(*(pos - wp[1]).T)
    switched = np.flatnonzero(np.diff(legs) > 0)[0] + 1
    assert d_next[switched] > 30.0  # still far from the bend when the leg changed
    # the cross-track error is from the active leg's line
    a, b = wp[legs], wp[legs + 1]
    u = (b - a) / np.hypot(*(b - a).T)[:, None]
    rel = pos - a
    cross = rel[:, 0] * u[:, 1] - rel[:, 1] * u[:, 0]
    got = np.array([r["cross_track_m"] for r in rows])
    np.testing.assert_allclose(got, cross, atol=6e-3)


def test_airspeed_against_ground_speed_in_a_steady_wind(flown) -> None:
    """The wind triangle: ground velocity = air velocity + wind (the scenario's steady wind,
    no turbulence or gusts): on the straight stretches |v_ground - wind| is the airspeed,
    and ground speed differs from it by the wind along the track."""
    sc, track, log = flown
    rows = [m for _, m in _messages(log, "/flight/state")]
    fixes = _messages(log, "/uav/fix")  # the true position and ground velocity
    assert len(fixes) == len(rows)
    vel = np.array([[m.velocity.x, m.velocity.y, m.velocity.z] for _, m in fixes])
    air = np.array([r["airspeed_mps"] for r in rows])
    ground = np.array([r["ground_speed_mps"] for r in rows])
    roll = np.array([r["roll_deg"] for r in rows])
    t = np.array([r["t_s"] for r in rows])
    steady = (np.abs(roll) < 2.0) & (t > 15.0)
    assert steady.sum() > 50
    air_vel = vel[:, :2] - WIND
    triangle = np.hypot(np.hypot(*air_vel.T), vel[:, 2])
    np.testing.assert_allclose(air[steady], triangle[steady], atol=0.3)
    np.testing.assert_allclose(ground, np.hypot(*vel[:, :2].T), atol=6e-3)
    # on the first leg (east) the wind blows 3 m/s along: ground speed ~ airspeed + 3
    first = steady & (np.array([r["active_leg"] for r in rows]) == 0)
    assert first.sum() > 10
    along = ground[first] - air[first]
    assert np.median(along) == pytest.approx(3.0, abs=0.6)
