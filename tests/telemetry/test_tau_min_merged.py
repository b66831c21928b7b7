"""The merged reading of tau_min in flight: a reconnection shorter than tau_min does not end an
outage; the outages around it and it are one outage, judged against tau_max (docs/problem.md,
"tau_min in flight: the merged reading").

Hand-worked sequences, then hypothesis invariants on random connected/disconnected patterns on
a 0.25 s grid (exact in binary floating point, so every length below is exact): tau_min 0 is
today's verdict, more coverage never turns a pass into a fail, every pattern that keeps eq. 7
strictly (as the planners' plans do) passes alike, merging is idempotent."""

from __future__ import annotations

import dataclasses

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from telemetry.records import (
    TIME_TOL_S,
    FlownOutage,
    FlownStretch,
    LinkTrace,
    Verdict,
    merge_outages,
)
from telemetry.summary import summarise
from telemetry.verdict import judge

V_MPS = 50.0
DT_S = 0.25  # the grid of the random patterns


def tiled(segments: list[tuple[bool, float]]) -> LinkTrace:
    """A trace whose outages and stretches tile ``segments`` ``[(connected, duration_s)]`` in
    order (adjacent segments of one kind are one run), flagged as :mod:`telemetry.link` flags
    them, at ``V_MPS``; no stations, two samples (the verdict reads the runs only)."""
    runs: list[tuple[bool, float, float]] = []
    t = 0.0
    for up, d in segments:
        if d <= 0:
            continue
        if runs and runs[-1][0] == up:
            runs[-1] = (up, runs[-1][1], t + d)
        else:
            runs.append((up, t, t + d))
        t += d
    total = t
    outages: list[FlownOutage] = []
    stretches: list[FlownStretch] = []
    for up, a, b in runs:
        if up:
            stretches.append(FlownStretch(a, b, a * V_MPS, b * V_MPS, bool(outages), b >= total))
        else:
            outages.append(FlownOutage(a, b, a * V_MPS, b * V_MPS, a == 0.0, b >= total))
    n, k = 2, 0
    return LinkTrace(
        model="free-space",
        station_names=(),
        min_snr_db=0.0,
        t_s=np.array([0.0, total]),
        s_m=np.array([0.0, total * V_MPS]),
        snr_db=np.zeros((n, k)),
        los=np.zeros((n, k), dtype=bool),
        best_station=np.full(n, -1, dtype=np.int64),
        best_snr_db=np.full(n, -np.inf),
        serving_station=np.full(n, -1, dtype=np.int64),
        connected=np.zeros(n, dtype=bool),
        outage_s=np.zeros(n),
        outages=tuple(outages),
        stretches=tuple(stretches),
        handovers=(),
    )


def _judge(trace: LinkTrace, tau_max: float, tau_min: float) -> Verdict:
    return judge(
        trace,
        max_disconnect_s=tau_max,
        min_reconnect_s=tau_min,
        planned_feasible=True,
        planned_length_m=None,
        planned_longest_outage_s=None,
        flight_status="completed",
    )


def _spans(v: Verdict) -> list[tuple[float, float]]:
    return [(o.start_s, o.end_s) for o in v.outages]


# -- hand-worked --------------------------------------------------------------------------------

#: connected 10 s, out 3 s, back for 0.5 s, out 3 s, connected 10 s
TWO = [(True, 10.0), (False, 3.0), (True, 0.5), (False, 3.0), (True, 10.0)]


def test_two_outages_split_by_a_short_reconnection_are_one_outage_within_tau_max() -> None:
    v = _judge(tiled(TWO), tau_max=7.0, tau_min=2.0)
    assert v.passed
    assert _spans(v) == [(10.0, 16.5)]  # 3 + 0.5 + 3 s
    assert v.flown_longest_outage_s == 6.5
    assert v.flown_longest_outage_m == 6.5 * V_MPS
    assert [(r.start_s, r.end_s) for r in v.merged_reconnects] == [(13.0, 13.5)]
    assert v.short_reconnects == () and v.time_over_limit_s == 0.0
    assert "1 reconnection(s) shorter than 2 s merged" in v.reason
    assert "shortest 0.50 s" in v.reason


def test_the_same_fails_on_tau_max_when_the_merged_outage_is_longer() -> None:
    v = _judge(tiled(TWO), tau_max=6.0, tau_min=2.0)
    assert not v.passed
    assert v.time_over_limit_s == 0.5
    (reason,) = v.reasons
    assert "over the 6 s limit; longest 6.50 s" in reason and "2 outages joined" in reason
    assert "reconnection(s) shorter than 2 s without" not in reason  # no tau_min failure


def test_a_chain_of_three() -> None:
    segs = [(True, 5.0), (False, 2.0), (True, 1.0), (False, 2.0), (True, 1.5), (False, 2.0)]
    segs += [(True, 2.0), (False, 1.0), (True, 5.0)]
    v = _judge(tiled(segs), tau_max=9.0, tau_min=2.0)
    # 1 s and 1.5 s are short: the first three outages are one, 5-13.5 s; the 2 s
    # reconnection is exactly tau_min and ends it; the fourth stays alone
    assert _spans(v) == [(5.0, 13.5), (15.5, 16.5)]
    assert len(v.merged_reconnects) == 2 and v.passed
    assert not _judge(tiled(segs), tau_max=8.0, tau_min=2.0).passed  # 8.5 s > 8 s


def test_a_reconnection_of_exactly_tau_min_is_not_merged() -> None:
    segs = [(True, 10.0), (False, 3.0), (True, 2.0), (False, 3.0), (True, 10.0)]
    v = _judge(tiled(segs), tau_max=3.0, tau_min=2.0)
    assert v.passed and _spans(v) == [(10.0, 13.0), (15.0, 18.0)] and not v.merged_reconnects


def test_tau_min_zero_merges_nothing() -> None:
    v = _judge(tiled(TWO), tau_max=3.0, tau_min=0.0)
    assert v.passed and _spans(v) == [(10.0, 13.0), (13.5, 16.5)] and not v.merged_reconnects


def test_a_short_stretch_at_the_finish_or_before_the_first_outage_is_no_reconnection() -> None:
    # the finish stretch and the one at the start are exempt, as in the plan's eq. 7
    segs = [(True, 0.5), (False, 3.0), (True, 5.0), (False, 3.0), (True, 0.5)]
    v = _judge(tiled(segs), tau_max=3.0, tau_min=2.0)
    assert v.passed and len(v.outages) == 2 and not v.merged_reconnects


def test_a_reconnection_without_an_outage_on_one_side_still_breaks_tau_min() -> None:
    """Where a review cut an outage at a hole in the samples, the outage after a short
    reconnection may not begin where it ends: nothing to join it to, and it fails tau_min."""
    trace = tiled(TWO)
    a, b = trace.outages
    cut = FlownOutage(b.start_s + 0.25, b.end_s, b.start_m + 12.5, b.end_m, False, False)
    v = _judge(_with_outages(trace, (a, cut)), tau_max=7.0, tau_min=2.0)
    assert not v.passed and len(v.short_reconnects) == 1 and not v.merged_reconnects
    assert "without an outage recorded on both sides" in v.reason


def _with_outages(trace: LinkTrace, outages: tuple[FlownOutage, ...]) -> LinkTrace:
    return dataclasses.replace(trace, outages=outages)


def test_the_summary_records_the_merged_reconnections_and_the_judged_outages() -> None:
    trace = tiled(TWO)
    s = summarise(_judge(trace, 7.0, 2.0), trace, scenario="t", method="m", airframe="a", seed=0)
    j = s.to_json()
    assert j["merged_reconnects"] == [{"start_s": 13.0, "duration_s": 0.5, "start_m": 650.0}]
    assert j["short_reconnects"] == []
    assert [(o["start_s"], o["duration_s"]) for o in j["outages"]] == [(10.0, 6.5)]
    assert type(s).from_json(j) == s  # read back


# -- invariants ---------------------------------------------------------------------------------


def pattern(max_cells: int = 120) -> st.SearchStrategy[list[bool]]:
    """Connected (True) or not per 0.25 s cell."""
    return st.lists(st.booleans(), min_size=1, max_size=max_cells)


def _segments(mask: list[bool]) -> list[tuple[bool, float]]:
    return [(bool(c), DT_S) for c in mask]


def today(trace: LinkTrace, tau_max: float, tau_min: float) -> bool:
    """The verdict before the merged reading (a reference, written out again): every outage
    within tau_max and every connected stretch after an outage, but the last, at least
    tau_min."""
    ok = all(o.duration_s <= tau_max + TIME_TOL_S for o in trace.outages)
    return ok and not any(
        s.after_outage and not s.at_finish and s.duration_s < tau_min - TIME_TOL_S
        for s in trace.stretches
    )


def merged_reference(mask: list[bool], tau_min: float) -> list[tuple[float, float]]:
    """The judged outages by repeated local merging on the grid (an independent reference):
    fill the first connected run that lies between two outages, does not reach the finish and
    is shorter than tau_min, until there is none."""
    m = list(mask)
    while True:
        runs, i = [], 0
        while i < len(m):
            j = i
            while j < len(m) and m[j] == m[i]:
                j += 1
            runs.append((m[i], i, j))
            i = j
        for k, (up, i, j) in enumerate(runs):
            inner = 0 < k < len(runs) - 1
            if up and inner and (j - i) * DT_S < tau_min - TIME_TOL_S:
                m[i:j] = [False] * (j - i)
                break
        else:
            return [(i * DT_S, j * DT_S) for up, i, j in runs if not up]


taus = st.sampled_from([0.25, 0.5, 1.0, 1.75, 2.0, 3.0])
limits = st.sampled_from([0.5, 1.0, 2.5, 4.0, 6.0, 10.0])


@settings(max_examples=300, deadline=None)
@given(pattern(), limits)
def test_tau_min_zero_is_todays_verdict(mask: list[bool], tau_max: float) -> None:
    trace = tiled(_segments(mask))
    v = _judge(trace, tau_max, 0.0)
    assert v.passed == today(trace, tau_max, 0.0)
    assert v.outages == trace.outages and not v.merged_reconnects
    assert v.flown_longest_outage_s == trace.longest_outage_s
    assert v.time_over_limit_s == trace.time_over_limit_s(tau_max)


@settings(max_examples=300, deadline=None)
@given(pattern(), taus, limits)
def test_merging_matches_repeated_local_merging(
    mask: list[bool], tau_min: float, tau_max: float
) -> None:
    v = _judge(tiled(_segments(mask)), tau_max, tau_min)
    want = merged_reference(mask, tau_min)
    assert _spans(v) == want
    assert v.passed == all(b - a <= tau_max + TIME_TOL_S for a, b in want)


@settings(max_examples=300, deadline=None)
@given(pattern(), pattern(), taus, limits)
def test_more_coverage_never_turns_a_pass_into_a_fail(
    mask: list[bool], more: list[bool], tau_min: float, tau_max: float
) -> None:
    covered = [a or (i < len(more) and more[i]) for i, a in enumerate(mask)]
    before = _judge(tiled(_segments(mask)), tau_max, tau_min)
    after = _judge(tiled(_segments(covered)), tau_max, tau_min)
    if before.passed:
        assert after.passed
    # each judged outage with more coverage lies inside one without it
    for a, b in _spans(after):
        assert any(x <= a and b <= y for x, y in _spans(before))


@settings(max_examples=300, deadline=None)
@given(pattern(), taus, limits)
def test_a_pattern_that_keeps_eq_7_passes_under_the_merged_reading(
    mask: list[bool], tau_min: float, tau_max: float
) -> None:
    """The planners keep eq. 7 strictly (every reconnection at least tau_min): merging
    changes nothing on such a track, so what passed the plan's rules passes the verdict."""
    trace = tiled(_segments(mask))
    v = _judge(trace, tau_max, tau_min)
    if today(trace, tau_max, tau_min):
        assert v.passed and v.outages == trace.outages and not v.merged_reconnects


@settings(max_examples=300, deadline=None)
@given(pattern(), taus)
def test_merging_is_idempotent(mask: list[bool], tau_min: float) -> None:
    trace = tiled(_segments(mask))
    once = trace.merged(tau_min)
    # the track the merged outages describe, merged again, gives the same outages
    up = [not any(a <= i * DT_S < b for a, b in ((o.start_s, o.end_s) for o in once.outages))
          for i in range(len(mask))]  # fmt: skip
    again = tiled(_segments(up)).merged(tau_min)
    assert [(o.start_s, o.end_s) for o in again.outages] == [
        (o.start_s, o.end_s) for o in once.outages
    ]
    assert again.merged == () and again.unmerged == ()
    # and merging the merged outages with nothing short left is the identity
    assert merge_outages(once.outages, ()).outages == once.outages


def test_a_log_judged_under_the_strict_reading_reviews_on_its_own_outages() -> None:
    """A ``/summary`` written before the merged reading failed on the short reconnection and
    lists the link's own outages: the review compares those with the samples' outages (they
    agree: no inconsistency) and states what the log said; a tampered one still disagrees."""
    from telemetry.review import _against_logged, judged_strictly
    from telemetry.summary import OutageSummary, ShortReconnect

    trace = tiled(TWO)
    now = summarise(_judge(trace, 7.0, 2.0), trace, scenario="t", method="m", airframe="a", seed=0)
    raw = tuple(OutageSummary(**o.to_json(7.0)) for o in trace.outages)  # type: ignore[arg-type]
    (recon,) = trace.short_reconnects(2.0)
    old = dataclasses.replace(
        now,
        verdict="fail",
        reason="1 reconnection(s) shorter than 2 s; first 0.50 s at t = 13.0 s",
        outages=raw,
        flown_longest_outage_s=3.0,
        flown_longest_outage_m=150.0,
        short_reconnects=(ShortReconnect(recon.start_s, recon.duration_s, recon.start_m),),
        merged_reconnects=(),
    )
    assert judged_strictly(now, old) and not judged_strictly(now, now)
    got, disagreements = _against_logged(now, old, trace)
    assert got.verdict == "pass" and disagreements == ()
    assert "strict reading of tau_min, says fail on 1 reconnection(s)" in got.reason
    tampered = dataclasses.replace(
        old, outages=(raw[0], dataclasses.replace(raw[1], duration_s=2.0))
    )
    got, disagreements = _against_logged(now, tampered, trace)
    assert got.verdict == "fail" and disagreements
    # a summary of this version that merely disagrees is compared as it is
    got, disagreements = _against_logged(now, dataclasses.replace(now, verdict="fail"), trace)
    assert got.verdict == "fail" and disagreements == ("verdict: recomputed 'pass', logged 'fail'",)


def test_the_run_and_review_table_counts_the_merged_reconnections() -> None:
    from telemetry.report import planned_vs_flown

    trace = tiled(TWO)
    s = summarise(_judge(trace, 7.0, 2.0), trace, scenario="t", method="m", airframe="a", seed=0)
    row = [r for r in planned_vs_flown(s).splitlines() if "short reconnections merged" in r]
    assert len(row) == 1 and row[0].rstrip().endswith("1 (shortest 0.50 s)")
    none = summarise(_judge(trace, 7.0, 0.0), trace, scenario="t", method="m", airframe="a", seed=0)
    assert "short reconnections merged" not in planned_vs_flown(none)  # no tau_min, no row
