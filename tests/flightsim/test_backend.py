"""The JSBSim seam: SI in and out, one module imports jsbsim, the quad model's figures."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

import flightsim
from flightsim.airframes import AIRFRAMES, G_MPS2
from flightsim.jsbsim_backend import JsbsimAircraft, Turbulence

SRC = Path(flightsim.__file__).parent


def test_only_the_backend_imports_jsbsim_or_speaks_feet() -> None:
    for path in SRC.glob("*.py"):
        text = path.read_text()
        if path.name == "jsbsim_backend.py":
            assert "import jsbsim" in text
            continue
        assert not re.search(r"^\s*(import|from)\s+jsbsim", text, re.M), path.name
        assert not re.search(r"-ft\b|fps|slug|lbs|0\.3048", text), path.name


def _released(name: str, speed: float = 50.0) -> JsbsimAircraft:
    ac = JsbsimAircraft(AIRFRAMES[name], 120.0)
    ac.initialize(35.78, -78.64, 100.0, 90.0, speed, math.radians(90.0), seed=1)
    return ac


def test_release_state_is_si() -> None:
    ac = _released("c172x")
    try:
        st = ac.state()
        assert st.h_agl_m == pytest.approx(90.0, abs=0.01)
        assert st.alt_m == pytest.approx(190.0, abs=0.5)  # ground at 100 m + 90 m
        assert st.airspeed_mps == pytest.approx(50.0, abs=0.01)
        assert st.v_east_mps == pytest.approx(50.0, abs=0.5)  # heading east, level
        assert st.heading_rad == pytest.approx(math.radians(90.0), abs=1e-6)
        ac.set_wind(3.0, -4.0)
        ac.step(2)
        st = ac.state()
        assert (st.w_east_mps, st.w_north_mps) == pytest.approx((3.0, -4.0), abs=1e-9)
        assert st.t_s == pytest.approx(2 / 120.0)
    finally:
        ac.close()


def test_quad_model_has_its_stated_mass_thrust_and_drag() -> None:
    ac = _released("quad", speed=0.0)
    try:
        assert ac.mass_kg == pytest.approx(18.0, rel=1e-3)
        weight = ac.mass_kg * G_MPS2
        # hover thrust holds height; 2x weight is the stated maximum: full thrust climbs at
        # about g, and asking for more is clipped
        ac.set_attitude_command(0.0, 0.0, 0.0, weight)
        ac.step(240)  # past the rotors' 40 ms spin-up
        v1 = ac.state().v_up_mps
        ac.step(120)
        assert abs(ac.state().v_up_mps - v1) < 0.02  # no acceleration
        ac.set_attitude_command(0.0, 0.0, 0.0, 5 * weight)
        v0 = ac.state().v_up_mps
        ac.step(120)
        accel = (ac.state().v_up_mps - v0) / 1.0
        assert accel == pytest.approx(G_MPS2, rel=0.15)
        # level flight at a fixed tilt ends where drag = m g tan(tilt): 0.5 rho v^2 CdS
        tilt = math.radians(30.0)
        ac.set_attitude_command(0.0, -tilt, 0.0, weight / math.cos(tilt))
        ac.step(120 * 40)
        v = math.hypot(ac.state().v_east_mps, ac.state().v_north_mps)
        v_expected = math.sqrt(weight * math.tan(tilt) / (0.5 * 1.225 * 0.32))
        assert v == pytest.approx(v_expected, rel=0.05)
        assert v_expected > AIRFRAMES["quad"].max_speed_mps  # 30 of its 35 deg reach 22 m/s
    finally:
        ac.close()


def test_turbulence_levels_grow() -> None:
    spreads = []
    levels: tuple[Turbulence, ...] = ("light", "moderate", "severe")
    for level in levels:
        ac = _released("c172x")
        try:
            ac.set_turbulence(level)
            w = []
            for _ in range(600):
                ac.step(2)
                st = ac.state()
                w.append((st.w_east_mps, st.w_north_mps, st.w_up_mps))
            spreads.append(float(np.linalg.norm(np.std(w, axis=0))))
        finally:
            ac.close()
    assert spreads[0] > 0.1
    assert spreads[0] < spreads[1] < spreads[2]


@pytest.mark.parametrize("name", ["c172x", "c310", "quad"])
def test_release_into_a_wind_keeps_the_airspeed(name: str) -> None:
    ac = JsbsimAircraft(AIRFRAMES[name], 120.0)
    speed = 50.0 if name != "quad" else 15.0
    try:
        ac.initialize(35.78, -78.64, 0.0, 90.0, speed, math.radians(30.0), 1, (6.0, -4.0))
        ac.step(12)  # 0.1 s
        st = ac.state()
        assert st.airspeed_mps == pytest.approx(speed, abs=0.3)
        ve = speed * math.sin(math.radians(30.0)) + 6.0
        vn = speed * math.cos(math.radians(30.0)) - 4.0
        assert (st.v_east_mps, st.v_north_mps) == pytest.approx((ve, vn), abs=0.3)
        assert st.heading_rad == pytest.approx(math.radians(30.0), abs=0.01)
    finally:
        ac.close()
