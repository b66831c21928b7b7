"""``tether review`` measures a short ``modem`` reconnection again from the log: the logged
SNR of a 3GPP run replaced by a hand-worked sequence (a real gap, the link back for a
moment after its re-establishment, a second gap), reviewed with the definition the log
records."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from telemetry.link import measure_samples
from telemetry.modem import OutageRule
from telemetry.review import review_log
from tests.telemetry.test_review_input import rewrite

OTHERS_DB = -40.0  # every other station, relative to S_min: never serving


def _relative_db(t_s: float) -> float:
    """Station 0's SNR less S_min at a 20 Hz sample: good (+30) but in 2-10 s and from 10.20 to
    16 s (-12); the sample at 10.15 s is -70, so the quality falls from +30 at 10.10 s through
    Qout (0) at 10.115 s exactly. With the default timers (N310 10, T310 2 s, N311 1) and
    ``[link] reestablish_s = 0.1`` (set by the test, not the default) the 100 ms in-sync
    mean passes Qin = +2 at 10.01 s (4.8 dB; 0.6 at 10.00 s), the link is back at 10.11 s on
    a good indication (+10), and the second gap, from 10.115 s, outlasts T310: a
    reconnection of 5 ms."""
    t = round(t_s, 6)
    if 2.0 <= t < 10.0 or 10.2 <= t < 16.0:
        return -12.0
    return -70.0 if t == 10.15 else 30.0


def test_review_finds_a_5_ms_reconnection_after_a_re_establishment(
    tmp_path: Path, scenario
) -> None:
    from tether.run import RunOptions, run

    sc = scenario.with_changes("link", model="3gpp-uma-av").with_changes("plan", coverage="disks")
    sc = sc.with_changes("mission", min_reconnect_s=1.0).with_changes("link", reestablish_s=0.1)
    run(sc, RunOptions(airframe="ideal", out_dir=tmp_path / "run"))
    times: list[float] = []
    snrs: list[list[float]] = []

    def mutate(topic: str, k: int, data: bytes) -> Any:
        if topic != "/link/snr":
            return data
        msg = json.loads(data)
        smin, t = float(msg["min_snr_db"]), float(msg["t_s"])
        snr = [smin + _relative_db(t)] + [smin + OTHERS_DB] * (len(msg["snr_db"]) - 1)
        offset = [r - s for r, s in zip(msg["rsrp_dbm"], msg["snr_db"], strict=True)]
        times.append(t)
        snrs.append(snr)
        new = {**msg, "snr_db": snr, "best_station": 0, "best_snr_db": snr[0],
               "rsrp_dbm": [s + o for s, o in zip(snr, offset, strict=True)]}  # fmt: skip
        return json.dumps(new).encode()

    log = rewrite(tmp_path / "run" / "run.mcap", tmp_path / "edited.mcap", mutate, decode=False)
    review = review_log(log)
    rule = OutageRule.from_record(review.metadata["outage_rule"])
    assert rule == OutageRule("modem", 2.0, 2.0, 10, 1, 0.1)
    trace = review.trace
    short = [s for s in trace.stretches if s.after_outage and s.duration_s < 1.0]
    assert len(short) == 1
    (s,) = short
    assert s.start_s == pytest.approx(10.11, abs=1e-9)  # the re-establishment's indication
    assert s.end_s == pytest.approx(10.115, abs=1e-9)  # the crossing below Qout
    assert s.duration_s == pytest.approx(0.005, abs=1e-9)
    # judged against the logged plan's tau_min (1 s), merged: the two failures and the 5 ms
    # between them are one outage, from 2 s to the return after 16 s, over the 12 s limit
    # (the log's /summary, of the run's own link, disagrees: the samples were replaced)
    assert review.summary.verdict == "fail"
    (m,) = review.summary.merged_reconnects
    assert (m.start_s, m.duration_s) == (s.start_s, s.duration_s)
    assert "2 outages joined across reconnection(s) shorter than 1 s" in review.summary.reason
    (o,) = [o for o in review.summary.outages if o.start_s < s.start_s < o.end_s]
    assert o.start_s < 2.0 and o.end_s > 16.0 and o.over_limit
    # the review is the meter run on the logged samples with the logged rule
    t = np.asarray(times)
    direct = measure_samples(
        t, np.asarray(review.trace.s_m)[:, None] * [1.0, 0.0, 0.0] + [0.0, 0.0, 90.0],
        np.asarray(snrs), float(trace.min_snr_db), trace.station_names, rule=rule,
        handover=(sc.link.handover_hysteresis_db, sc.link.handover_ttt_s),
        l3_filter_k=sc.link.l3_filter_k,
    )  # fmt: skip
    assert [(o.start_s, o.end_s) for o in direct.outages] == [
        (o.start_s, o.end_s) for o in trace.outages
    ]
