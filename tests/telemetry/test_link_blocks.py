"""A track measured in blocks (as a flight streams it) gives the trace of the whole track."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from scenarios.model import Scenario
from telemetry.link import LinkMeter, LinkRows, evaluate
from tests.helpers import assert_same_trace, polyline_track

V, H = 50.0, 90.0
#: link models and settings with outages, overlapping coverage (handovers) or both
MODELS: list[tuple[str, dict[str, Any]]] = [
    ("free-space", {}),
    ("free-space", {"min_snr_db": 18.0}),
    ("free-space", {"min_snr_db": 18.0, "antenna": "sector", "downtilt_deg": 5.0}),
    ("3gpp-uma-av", {"min_snr_db": 50.0}),
    ("3gpp-rma-av", {"min_snr_db": 50.0}),
    ("free-space", {"min_snr_db": 18.0, "outage": "modem", "t310_ms": 200, "n311": 2}),
    ("3gpp-uma-av", {"min_snr_db": 50.0, "outage": "threshold", "load": 0.3}),
    # handovers whose interruptions T310 absorbs (0.15 s), and ones it does not (0.5 s)
    (
        "free-space",
        {"min_snr_db": 18.0, "outage": "modem", "t310_ms": 200, "handover_interruption_s": 0.15},
    ),
    ("3gpp-uma-av", {"min_snr_db": 50.0, "t310_ms": 200, "handover_interruption_s": 0.5}),
]


def _track(seed: int, jitter_m: float):
    wp = np.array([[100.0, 750.0], [900.0, 1100.0], [1600.0, 400.0], [2900.0, 750.0]])
    track = polyline_track(wp, V, H, 10.0)
    noise = np.random.default_rng(seed).normal(0.0, jitter_m, track.pos_enu_m.shape)
    return dataclasses.replace(track, pos_enu_m=track.pos_enu_m + noise)


RULES = [(0.0, 0.0), (3.0, 0.64), (1.0, 0.0)]


def _fed(sc: Scenario, track, seed: int, sizes: list[int]):
    """``(rows handed out, trace)`` of ``track`` fed in blocks of ``sizes``, cyclically."""
    meter = LinkMeter.for_scenario(sc, np.random.default_rng(seed))
    bounds = [0]
    while bounds[-1] < track.n:
        bounds.append(min(bounds[-1] + sizes[len(bounds) % len(sizes)], track.n))
    rows: list[LinkRows] = []
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        rows.append(meter.add(track.t_s[a:b], track.pos_enu_m[a:b]))
        assert meter.n == b
        done = rows[-1].start + rows[-1].n
        if sc.link.outage_definition == "threshold":
            assert done == b - 1  # every sample but the newest is final
        else:  # the modem's rows wait until nothing later can put them in an outage
            assert done <= b - 1
        assert rows[-1].start == (rows[-2].start + rows[-2].n if len(rows) > 1 else 0)
    last, trace = meter.finish()
    return [*rows, last], trace


@pytest.mark.parametrize("rule", RULES)
@pytest.mark.parametrize("model", range(len(MODELS)))
def test_single_samples_and_odd_blocks_give_the_whole_tracks_trace(
    scenario: Scenario, model: int, rule: tuple[float, float]
) -> None:
    name, extra = MODELS[model]
    sc = scenario.with_changes(
        "link", model=name, handover_hysteresis_db=rule[0], handover_ttt_s=rule[1], **extra
    )
    track = _track(1, 3.0)
    whole = evaluate(track, sc, np.random.default_rng(1))
    for sizes in ([1], [7], [3, 50]):
        assert_same_trace(_fed(sc, track, 1, sizes)[1], whole)


def test_an_interruption_from_a_final_rows_time_leaves_its_state(scenario: Scenario) -> None:
    """A handover the serving rule dates at the previous sample's time (the serving station
    lost on the chord's first end) is found one row after that sample became final; its
    interruption begins after that instant, so the final row's ``/link/state`` (here at
    21.5 s, an indication's time, just after a re-establishment of 0.15 s) is what the whole
    track gives too."""
    name, extra = MODELS[8]
    sc = scenario.with_changes(
        "link", model=name, handover_hysteresis_db=0.0, handover_ttt_s=0.0, reestablish_s=0.15,
        **extra,
    )  # fmt: skip
    track = _track(0, 0.0)
    whole = evaluate(track, sc, np.random.default_rng(0))
    assert any(o.start_s == pytest.approx(21.5) for o in whole.outages)  # the handover's
    assert_same_trace(_fed(sc, track, 0, [1])[1], whole)


@settings(max_examples=40, deadline=None)
@given(
    model=st.sampled_from(range(len(MODELS))),
    seed=st.integers(0, 2**16),
    jitter=st.sampled_from([0.0, 3.0, 40.0]),
    rule=st.sampled_from(RULES),
    sizes=st.lists(st.integers(1, 60), min_size=1, max_size=6),
)
def test_blocks_give_the_whole_tracks_trace(
    scenario: Scenario,
    model: int,
    seed: int,
    jitter: float,
    rule: tuple[float, float],
    sizes: list[int],
) -> None:
    """Blocks of the sizes drawn, over and over, until the track is fed."""
    name, extra = MODELS[model]
    sc = scenario.with_changes(
        "link", model=name, handover_hysteresis_db=rule[0], handover_ttt_s=rule[1], **extra
    )
    track = _track(seed, jitter)
    whole = evaluate(track, sc, np.random.default_rng(seed))

    rows, blocked = _fed(sc, track, seed, sizes)
    assert_same_trace(blocked, whole)

    # the rows handed out on the way are the trace's rows, and its outages and handovers
    # come out as they become known, each once
    assert [r.start for r in rows] == list(np.cumsum([0] + [r.n for r in rows[:-1]]))
    per_sample = ("t_s", "s_m", "snr_db", "best_station", "best_snr_db", "serving_station")
    for f in (*per_sample, "connected", "outage_s"):
        assert np.array_equal(np.concatenate([getattr(r, f) for r in rows]), getattr(whole, f))
    assert tuple(o for r in rows for o in r.outages) == whole.outages
    assert tuple(h for r in rows for h in r.handovers) == whole.handovers
    if sc.link.outage_definition == "modem":
        return  # its rows, and their outages, wait until the machine has decided them
    for r in rows[:-1]:  # an outage is handed out as soon as the newest sample is past its end
        newest = whole.t_s[r.start + r.n]
        assert all(o.end_s <= newest for o in r.outages)


def test_a_meter_refuses_use_after_finish(scenario: Scenario) -> None:
    meter = LinkMeter.for_scenario(scenario, np.random.default_rng(0))
    track = _track(0, 0.0)
    meter.add(track.t_s, track.pos_enu_m)
    meter.finish()
    with pytest.raises(RuntimeError, match="add after finish"):
        meter.add(track.t_s, track.pos_enu_m)
    with pytest.raises(RuntimeError, match="finish twice"):
        meter.finish()
