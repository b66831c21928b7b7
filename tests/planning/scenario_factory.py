"""Small scenarios for the planner tests, built in memory (no files)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from scenarios.model import Scenario, from_mapping

#: gamma_0 = 80 dB, S_min = 26.02 dB, H = 90 m, h = 12.5 m: r = 494 m (the paper's Table I).
PAPER_LINK = {"ref_snr_db": 80.0, "min_snr_db": 26.02}


def ref_snr_for_radius(
    radius_m: float, altitude_m: float = 90.0, height_m: float = 12.5, min_snr_db: float = 26.02
) -> float:
    """The ``ref_snr_db`` that gives a coverage radius of ``radius_m``."""
    return float(min_snr_db + 10.0 * np.log10(radius_m**2 + (altitude_m - height_m) ** 2))


def scenario(
    stations: Sequence[tuple[float, float]],
    start: tuple[float, float],
    finish: tuple[float, float],
    *,
    width: float = 4000.0,
    height: float = 3000.0,
    tau_max_s: float = 2.0,
    tau_min_s: float = 0.0,
    radius_m: float = 494.0,
    ref_snr_db: float | None = None,
    speed_mps: float = 50.0,
    name: str = "test",
) -> Scenario:
    """A scenario whose stations all cover disks of ``radius_m`` at the flight altitude (or
    whatever ``ref_snr_db`` gives, if set: 80 dB is the paper's 494.0 m)."""
    ref = ref_snr_for_radius(radius_m) if ref_snr_db is None else ref_snr_db
    return from_mapping(
        {
            "name": name,
            "area": {"width_m": width, "height_m": height},
            "link": {"ref_snr_db": ref, "min_snr_db": 26.02},
            "uav": {"altitude_m": 90.0, "speed_mps": speed_mps},
            "mission": {
                "start_m": list(start),
                "finish_m": list(finish),
                "max_disconnect_s": tau_max_s,
                "min_reconnect_s": tau_min_s,
            },
            "stations": [{"x_m": x, "y_m": y, "height_m": 12.5} for x, y in stations],
        },
        "<test>",
    )


def map2_like(tau_max_s: float = 2.0, tau_min_s: float = 0.0) -> Scenario:
    """Nine non-overlapping r = 494 m disks (gaps of 72 m) on 4000 x 3000 m, the paper's
    Map 2 endpoints; feasible from tau_max = 1.44 s."""
    xs = (1200.0, 2260.0, 3320.0)
    ys = (500.0, 1560.0, 2620.0)
    st = [(x - (150.0 if j == 1 else 0.0), y) for j, y in enumerate(ys) for x in xs]
    return scenario(
        st,
        (2300.0, 2300.0),
        (3750.0, 2750.0),
        tau_max_s=tau_max_s,
        tau_min_s=tau_min_s,
        name="map2-like",
    )


def random_scenario(
    rng: np.random.Generator,
    k: int,
    *,
    width: float = 3000.0,
    height: float = 2500.0,
    radius: tuple[float, float] = (250.0, 600.0),
    tau_max_s: float = 4.0,
    tau_min_s: float = 0.0,
) -> Scenario:
    """``k`` stations with random positions and radii, random endpoints (seeded by ``rng``)."""
    st = [(float(rng.uniform(0, width)), float(rng.uniform(0, height))) for _ in range(k)]
    rad = float(rng.uniform(*radius))
    start = (float(rng.uniform(0, width)), float(rng.uniform(0, height)))
    finish = (float(rng.uniform(0, width)), float(rng.uniform(0, height)))
    return scenario(
        st,
        start,
        finish,
        width=width,
        height=height,
        tau_max_s=tau_max_s,
        tau_min_s=tau_min_s,
        radius_m=rad,
        name="random",
    )
