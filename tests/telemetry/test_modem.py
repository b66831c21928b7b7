"""The ``modem`` outage definition on hand-worked quality sequences (TS 36.133 7.6, TS 36.331
5.3.11): what a UE declares, against what the ``threshold`` definition counts."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from telemetry.link import measure_samples
from telemetry.modem import STATE_NAMES, OutageRule
from telemetry.records import LinkTrace
from telemetry.verdict import judge

S_MIN = 10.0
GOOD = S_MIN + 30.0  # well above Qin
BAD = S_MIN - 10.0  # well below Qout
HZ = 100.0  # the samples fall on the 10 ms indications
V = 50.0

THRESHOLD = OutageRule("threshold")
MODEM = OutageRule("modem", qin_margin_db=2.0, t310_s=1.0, n310=1, n311=1, reestablish_s=0.1)


def _quality(duration_s: float, dips: list[tuple[float, float]], good: float = GOOD,
             bad: float = BAD) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Sample times and a one-station SNR: ``good``, ``bad`` inside each ``(start, end)``."""
    t = np.round(np.arange(0.0, duration_s + 1e-9, 1.0 / HZ), 9)
    q = np.full(len(t), good)
    for a, b in dips:
        q[(t >= a - 1e-9) & (t < b - 1e-9)] = bad
    return t, q[:, None]


def _measure(
    t: np.ndarray, snr: np.ndarray, rule: OutageRule, names=("a",), handover=(0.0, 0.0)
) -> LinkTrace:
    pos = np.column_stack([t * V, np.zeros_like(t), np.full_like(t, 90.0)])
    return measure_samples(t, pos, snr, S_MIN, names, handover=handover, rule=rule)


def _inner(trace: LinkTrace) -> list[tuple[float, float]]:
    return [(o.start_s, o.end_s) for o in trace.outages]


def test_a_150_ms_dip_is_no_outage_but_degraded_time() -> None:
    t, q = _quality(10.0, [(4.0, 4.15)])
    thr = _measure(t, q, THRESHOLD)
    assert len(thr.outages) == 1 and thr.outages[0].duration_s == pytest.approx(0.15, abs=0.011)
    modem = _measure(t, q, MODEM)
    assert modem.outages == ()
    assert modem.connected.all()
    # the dip is not hidden: it is degraded time, where the threshold's outage was
    assert modem.degraded_s == pytest.approx(thr.outages[0].duration_s, abs=1e-9)
    # the 200 ms mean never fell below Qout (15 bad values of 20, at 30 and -10 dB margin)
    assert modem.link_state is not None  # the modem's states are kept
    assert {STATE_NAMES[c] for c in modem.link_state.tolist()} == {"in-sync"}


def test_a_1_2_s_dip_with_t310_1_s_is_an_outage_from_the_dips_start() -> None:
    t, q = _quality(10.0, [(4.0, 5.2)])
    thr = _measure(t, q, THRESHOLD)
    modem = _measure(t, q, MODEM)
    assert len(modem.outages) == 1
    o = modem.outages[0]
    # counted from the start of the bad stretch (the threshold's crossing, the same float)...
    assert o.start_s == thr.outages[0].start_s
    # ...to N311 in-sync (the 100 ms mean back above Qin: within 40 ms here) + reestablish_s
    assert 5.2 + 0.1 <= o.end_s <= 5.2 + 0.04 + 0.1 + 1e-9
    assert modem.link_state is not None
    assert {"t310", "failure"} <= {STATE_NAMES[c] for c in modem.link_state.tolist()}
    # the same dip 0.2 s shorter never lets T310 (started ~0.15 s in) expire
    t, q = _quality(10.0, [(4.0, 5.0)])
    assert _measure(t, q, MODEM).outages == ()


def test_ten_30_ms_dips_at_an_edge_are_no_outage() -> None:
    # at a coverage edge: just above Qin, dipping just below Qout every 200 ms
    dips = [(3.0 + 0.2 * i, 3.03 + 0.2 * i) for i in range(10)]
    t, q = _quality(8.0, dips, good=S_MIN + 3.0, bad=S_MIN - 3.0)
    thr = _measure(t, q, THRESHOLD)
    assert len(thr.outages) == 10  # the paper's definition: ten outages, nine reconnections
    modem = _measure(t, q, MODEM)
    assert modem.outages == () and len(modem.stretches) == 1
    assert modem.degraded_s == pytest.approx(sum(o.duration_s for o in thr.outages), abs=1e-9)
    assert len(modem.degraded) == 10


def test_a_real_8_s_gap_lasts_8_s() -> None:
    t, q = _quality(20.0, [(6.0, 14.0)])
    thr = _measure(t, q, THRESHOLD)
    modem = _measure(t, q, MODEM)
    assert len(modem.outages) == 1 and len(thr.outages) == 1
    o, ref = modem.outages[0], thr.outages[0]
    assert o.start_s == ref.start_s
    assert ref.duration_s <= o.duration_s <= ref.duration_s + 0.04 + 0.1 + 1e-9
    assert modem.degraded == ()


def test_a_handover_inside_t310_keeps_the_link() -> None:
    # station a fades out at 4 s; station b, stronger than a from then on but short of S_min
    # (and of a + the A3 offset), comes up 0.5 s later, while T310 runs: the UE stays on a
    # through the dip and hands over where b reaches S_min
    t = np.round(np.arange(0.0, 10.0 + 1e-9, 1.0 / HZ), 9)
    a = np.where(t < 4.0, GOOD, BAD)
    b = np.where(t < 4.0, BAD - 5.0, np.where(t < 4.5, BAD + 2.0, GOOD))
    snr = np.column_stack([a, b])
    modem = _measure(t, snr, MODEM, names=("a", "b"), handover=(3.0, 0.32))
    assert modem.outages == ()
    assert len(modem.handovers) == 1
    h = modem.handovers[0]
    assert (h.from_station, h.to_station) == (0, 1) and 4.49 <= h.t_s <= 4.5 + 1e-9
    i = int(np.searchsorted(t, 4.4))
    assert modem.link_state is not None
    assert STATE_NAMES[modem.link_state[i]] == "t310"  # the handover came while T310 ran
    # the paper's definition: an outage, and station b serves after it as a reconnection
    thr = _measure(t, snr, THRESHOLD, names=("a", "b"), handover=(3.0, 0.32))
    assert len(thr.outages) == 1 and thr.handovers == ()


def test_no_link_at_the_start_is_an_outage_from_the_start() -> None:
    t, q = _quality(6.0, [(0.0, 2.0)])
    modem = _measure(t, q, MODEM)
    assert len(modem.outages) == 1 and modem.outages[0].at_start
    assert modem.outages[0].start_s == 0.0 and modem.outages[0].end_s >= 2.0


@pytest.mark.parametrize("t310_ms", [0, 50, 100, 200, 500, 1000, 2000])
def test_a_dip_is_an_outage_exactly_when_it_outlasts_t310(t310_ms: int) -> None:
    """N310 = 1: T310 starts at the first out-of-sync indication (the 200 ms mean below Qout:
    ~150 ms into the dip here) and a dip ending 100 ms before its expiry stays degraded, one
    ending 100 ms after it fails."""
    rule = OutageRule("modem", 2.0, t310_ms / 1000.0, 1, 1, 0.1)
    start = 0.15 + t310_ms / 1000.0
    t, q = _quality(10.0, [(3.0, 3.0 + start - 0.1)])
    assert _measure(t, q, rule).outages == ()
    t, q = _quality(10.0, [(3.0, 3.0 + start + 0.1)])
    assert len(_measure(t, q, rule).outages) == 1


def test_n310_consecutive_out_of_sync_are_needed() -> None:
    """With N310 = 20 T310 starts 190 ms later than with N310 = 1."""
    one = OutageRule("modem", 2.0, 0.5, 1, 1, 0.1)
    twenty = OutageRule("modem", 2.0, 0.5, 20, 1, 0.1)
    t, q = _quality(10.0, [(3.0, 3.0 + 0.15 + 0.5 + 0.1)])
    assert len(_measure(t, q, one).outages) == 1
    assert _measure(t, q, twenty).outages == ()


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("t310_ms", 300, "must be one of 0, 50, 100, 200, 500, 1000, 2000, got 300"),
        ("n310", 5, "must be one of 1, 2, 3, 4, 6, 8, 10, 20, got 5"),
        ("n311", 7, "must be one of 1, 2, 3, 4, 5, 6, 8, 10, got 7"),
        ("filter_coefficient", 10, "must be one of 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 13"),
        ("outage", "sometimes", "must be one of 'threshold', 'modem'"),
        ("load", 1.5, "must be in [0.0, 1.0]"),
    ],
)
def test_link_settings_outside_the_specs_sets_are_refused(
    key: str, value: object, message: str
) -> None:
    from scenarios.errors import ScenarioError
    from scenarios.model import load_text
    from tests.helpers import SCENARIO_TOML

    text = SCENARIO_TOML.replace("[link]\n", f"[link]\n{key} = {value!r}\n".replace("'", '"'))
    with pytest.raises(
        ScenarioError, match=f"link.{key}: " + message.replace("[", r"\[").replace("(", r"\(")
    ):
        load_text(text, "s.toml")


def test_the_defaults_are_threshold_on_free_space_and_modem_on_3gpp(scenario) -> None:
    assert scenario.link.model == "free-space" and scenario.link.outage_definition == "threshold"
    uma = scenario.with_changes("link", model="3gpp-uma-av")
    assert uma.link.outage_definition == "modem"
    assert OutageRule.from_link(uma.link) == OutageRule("modem", 2.0, 2.0, 10, 1, 0.15)
    assert uma.link.l3_filter_k == 4 and scenario.link.l3_filter_k == 0


def test_a_modem_runs_log_is_reviewed_with_its_definition(tmp_path, scenario) -> None:
    """The log records the definition; ``tether review`` measures the logged SINR again with
    it and finds the run's outages (and /link/state carries the machine's states)."""
    from telemetry.review import review_log
    from tests.helpers import log_messages
    from tether.run import RunOptions, run

    sc = scenario.with_changes("link", model="3gpp-uma-av", load=0.2)
    sc = sc.with_changes("plan", coverage="disks")  # a flight to measure (the map refuses it)
    result = run(sc, RunOptions(airframe="ideal", out_dir=tmp_path))
    assert result.trace is not None and result.trace.outage_rule is not None
    assert result.trace.outage_rule.definition == "modem"
    assert result.summary.outage_definition == "modem"
    review = review_log(tmp_path / "run.mcap")
    rule = OutageRule.from_record(review.metadata["outage_rule"])
    assert rule == result.trace.outage_rule
    assert review.report().agrees_with_logged_summary
    assert len(review.trace.outages) == len(result.trace.outages) > 0
    for a, b in zip(review.trace.outages, result.trace.outages, strict=True):
        assert a.start_s == pytest.approx(b.start_s, abs=0.02)
        assert a.end_s == pytest.approx(b.end_s, abs=0.02)
    msgs = log_messages(tmp_path / "run.mcap")
    states = {m["link_state"] for _, m in msgs["/link/state"]}  # type: ignore[index]
    assert {"in-sync", "failure"} <= states
    snr = msgs["/link/snr"][0][1]
    assert len(snr["sinr_db"]) == len(snr["snr_db"]) == len(sc.stations)  # type: ignore[index]
    assert all(s <= n for s, n in zip(snr["sinr_db"], snr["snr_db"], strict=True))  # type: ignore[index]


def _crossing() -> tuple[np.ndarray, np.ndarray]:
    """Two stations whose SNRs cross at 5 s, both far above Qin throughout: the strongest
    serves (no hysteresis, no time-to-trigger), so the one handover is at 5 s exactly."""
    t = np.round(np.arange(0.0, 10.0 + 1e-9, 1.0 / HZ), 9)
    return t, np.column_stack([GOOD - 2.0 * (t - 5.0), GOOD + 2.0 * (t - 5.0)])


def test_a_handover_interruption_inside_t310_is_absorbed_as_degraded_time() -> None:
    """0.8 s without signal from the handover at 5 s: out-of-sync at once (N310 = 1: T310
    starts at 5.0 s), the 100 ms in-sync window is clean again at 5.89 s, before T310 (1 s)
    expires at 6.0 s: no outage, the handover stands, and the 0.8 s are degraded time."""
    t, snr = _crossing()
    rule = dataclasses.replace(MODEM, handover_interruption_s=0.8)
    modem = _measure(t, snr, rule, names=("a", "b"))
    assert modem.outages == ()
    assert [(h.t_s, h.from_station, h.to_station) for h in modem.handovers] == [(5.0, 0, 1)]
    assert modem.degraded_s == pytest.approx(0.8, abs=1e-9)
    assert modem.link_state is not None
    assert STATE_NAMES[modem.link_state[int(np.searchsorted(t, 5.5))]] == "t310"
    assert STATE_NAMES[modem.link_state[int(np.searchsorted(t, 5.95))]] == "in-sync"
    # the LTE-like 50 ms under the defaults (T310 2 s, N310 10) leaves no trace but its time
    lte = _measure(t, snr, OutageRule("modem", handover_interruption_s=0.05), names=("a", "b"))
    assert lte.outages == () and len(lte.handovers) == 1
    assert lte.degraded_s == pytest.approx(0.05, abs=1e-9)


def test_a_handover_interruption_past_t310_is_a_failure_from_the_handover() -> None:
    """1.2 s without signal from 5 s: T310 (started at 5.0 s) expires at 6.0 s, a radio link
    failure; the link is back once the in-sync window is clean (6.29 s) plus reestablish_s
    (0.1 s). The outage runs 5.0-6.39 s and the handover, which never completed, is not one."""
    t, snr = _crossing()
    rule = dataclasses.replace(MODEM, handover_interruption_s=1.2)
    modem = _measure(t, snr, rule, names=("a", "b"))
    assert len(modem.outages) == 1
    o = modem.outages[0]
    assert o.start_s == 5.0
    assert o.end_s == pytest.approx(6.39, abs=1e-6)
    assert modem.handovers == ()
    assert modem.serving_station[t > 6.4].tolist() == [1] * int((t > 6.4).sum())
    assert modem.degraded == ()
    # the paper's definition judges the quality alone: a handover costs it nothing
    thr = _measure(t, snr, dataclasses.replace(THRESHOLD, handover_interruption_s=1.2),
                   names=("a", "b"))  # fmt: skip
    assert thr.outages == () and len(thr.handovers) == 1


def test_a_re_establishment_the_link_does_not_survive_is_no_reconnection() -> None:
    """After a real gap (2-10 s) the quality is back for 120 ms only: the 100 ms in-sync mean
    passes Qin at the 4th good indication (10.03 s: 4 x 40 dB of 10 > 12 dB), the
    re-establishment would complete at 10.13 s, but the quality is below Qout from 10.12 s:
    the attempt fails and the outage lasts until the next good stretch (11.0 s) has its
    in-sync (11.03 s) and re-establishment (11.13 s)."""
    t, q = _quality(20.0, [(2.0, 10.0), (10.12, 11.0)])
    modem = _measure(t, q, MODEM)
    assert len(modem.outages) == 1
    assert modem.outages[0].start_s == pytest.approx(1.9975, abs=1e-9)  # the margin crosses 0
    assert modem.outages[0].end_s == pytest.approx(11.13, abs=1e-6)
    # the same island 20 ms longer lets the re-establishment complete (at 10.13 s), and the
    # ~0.86 s dip after it is shorter than T310: degraded time, not an outage
    t, q = _quality(20.0, [(2.0, 10.0), (10.14, 11.0)])
    modem = _measure(t, q, MODEM)
    assert len(modem.outages) == 1
    assert modem.outages[0].end_s == pytest.approx(10.13, abs=1e-6)
    assert modem.degraded_s == pytest.approx(10.9925 - 10.1375, abs=1e-9)  # the crossings


def _island(end_bad_s: float = 14.0) -> tuple[np.ndarray, np.ndarray]:
    """A real gap (2-10 s), the quality back for 140 ms (10.00-10.13 s), then down again
    until ``end_bad_s``. The re-establishment completes at 10.13 s (in-sync at the 4th good
    indication, 10.03 s, + 0.1 s) on a good indication; the quality then falls linearly from
    40 dB at 10.13 s to 0 dB at 10.14 s, crossing S_min = 10 dB at 10.1375 s."""
    return _quality(20.0, [(2.0, 10.0), (10.14, end_bad_s)])


def test_a_link_back_for_a_moment_after_a_re_establishment_is_a_short_reconnection() -> None:
    """The link is back at 10.13 s, and the next bad stretch, which outlasts T310, begins
    7.5 ms later: two radio link failures and, between them, a real connected period of
    7.5 ms (shorter than one indication: the return is known on the 10 ms grid, the crossing
    between samples). It is measured from the return to the crossing, not merged away by the
    link and not rounded; the verdict's tau_min joins the outages across it; the review of a
    log finds it too (``tests/telemetry/test_modem_review.py``)."""
    t, q = _island()
    modem = _measure(t, q, MODEM)
    assert len(modem.outages) == 2
    first, second = modem.outages
    assert first.end_s == pytest.approx(10.13, abs=1e-9)
    assert second.start_s == pytest.approx(10.1375, abs=1e-9)  # the crossing, exactly
    # the second failure: T310 starts at the 1st out-of-sync (10.30 s: the 200 ms mean below
    # Qout) and expires 1 s later; the link is back at 14.03 + 0.1 s
    assert second.end_s == pytest.approx(14.13, abs=1e-6)
    (recon,) = [s for s in modem.stretches if s.after_outage and not s.at_finish]
    assert recon.start_s == first.end_s and recon.end_s == second.start_s
    assert recon.duration_s == pytest.approx(0.0075, abs=1e-9)
    v = judge(
        modem,
        max_disconnect_s=30.0,
        min_reconnect_s=2.0,
        planned_feasible=True,
        planned_length_m=None,
        planned_longest_outage_s=None,
        flight_status="completed",
    )
    # under the merged reading it gives no communication opportunity: the two failures and
    # the 7.5 ms between them are one outage, within the 30 s limit
    assert v.passed and v.merged_reconnects == (recon,) and v.short_reconnects == ()
    assert [(o.start_s, o.end_s) for o in v.outages] == [(first.start_s, second.end_s)]
    assert "shortest 7.5 ms" in v.reason  # not "0.00 s"
    # the paper's definition sees the whole island (9.9925-10.1375 s) as the reconnection
    thr = _measure(t, q, THRESHOLD)
    assert [round(o.end_s, 6) for o in thr.outages][:1] == [9.9925]
    assert thr.outages[1].start_s == second.start_s


def test_a_bad_stretch_that_begins_before_the_link_is_back_merges_the_outages() -> None:
    """The same island 10 ms shorter: the quality is below Qout at 10.13 s, the indication
    the re-establishment would complete on, so the attempt fails and the outage goes on; one
    outage from 2 s to the return after the second gap, no reconnection of 0 s."""
    t, q = _quality(20.0, [(2.0, 10.0), (10.13, 14.0)])
    modem = _measure(t, q, MODEM)
    assert len(modem.outages) == 1
    assert modem.outages[0].start_s == pytest.approx(1.9975, abs=1e-9)
    assert modem.outages[0].end_s == pytest.approx(14.13, abs=1e-6)
    assert [s for s in modem.stretches if s.after_outage and not s.at_finish] == []


@pytest.mark.parametrize("seed", range(40))
def test_modem_outages_are_disjoint_and_each_reconnection_starts_on_a_good_indication(
    seed: int,
) -> None:
    """Random ragged edges (a slow walk around S_min with fast noise, 10-100 Hz samples,
    the default rule): consecutive outages never touch or overlap (a reconnection lasts more
    than 0 s), each ends on an indication where the quality is at or above Qout, and each
    that follows another begins where the quality crosses S_min (its bad stretch's start)."""
    rng = np.random.default_rng(seed)
    hz = float(rng.choice([10.0, 20.0, 100.0]))
    t = np.round(np.arange(0.0, 60.0, 1.0 / hz), 9)
    walk = np.cumsum(rng.normal(0.0, 0.6, len(t))) * (10.0 / hz) ** 0.5
    q = S_MIN + 3.0 * np.tanh((walk - walk.mean()) / 5.0) + rng.normal(0.0, 1.0, len(t))
    modem = _measure(t, q[:, None], OutageRule("modem"))
    o = modem.outages
    for a, b in zip(o, o[1:], strict=False):
        assert b.start_s > a.end_s
        assert np.interp(a.end_s, t, q) >= S_MIN - 1e-9
        assert np.interp(b.start_s, t, q) == pytest.approx(S_MIN, abs=1e-6)
