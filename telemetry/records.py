"""Typed records of telemetry: ``FlownTrack -> LinkTrace -> Verdict``.

Everything here is a frozen dataclass with SI units in the field names. Times are seconds of
simulation time from release (``t_s``); lengths are horizontal metres along the flown track
(the same measure the planner's checker uses along the plan's polyline).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import NDArray

from scenarios.coverage import GRAZE_M

#: Slack (seconds) when comparing a flown outage with ``tau_max`` or a stretch with
#: ``tau_min``: absorbs floating-point rounding, nothing more (1 us = 50 um at 50 m/s).
TIME_TOL_S = 1e-6

VerdictWord = Literal["pass", "fail"]

if TYPE_CHECKING:
    from telemetry.modem import OutageRule


@dataclass(frozen=True)
class Degraded:
    """A run of the flight where the quality was below ``S_min`` but the outage definition
    counted no outage (``modem``: a dip the radio link monitoring absorbed)."""

    start_s: float
    end_s: float

    @property
    def duration_s(self) -> float:
        return self.end_s - self.start_s


@dataclass(frozen=True)
class FlownOutage:
    """A maximal stretch of the flown track with no station connected.

    Its ends are located between samples (interpolated), so ``duration_s`` is not a multiple
    of the sample period. ``at_start``/``at_finish``: the run begins at the first sample or
    ends at the last one (such runs count like any other).
    """

    start_s: float
    end_s: float
    start_m: float
    end_m: float
    at_start: bool
    at_finish: bool

    @property
    def duration_s(self) -> float:
        return self.end_s - self.start_s

    @property
    def length_m(self) -> float:
        return self.end_m - self.start_m

    def to_json(self, max_disconnect_s: float) -> dict[str, float | bool]:
        """The outage as ``summary.json`` and ``/link/outage`` give it; ``over_limit``:
        longer than ``max_disconnect_s`` (beyond :data:`TIME_TOL_S`)."""
        return {
            "start_s": self.start_s,
            "end_s": self.end_s,
            "duration_s": self.duration_s,
            "start_m": self.start_m,
            "length_m": self.length_m,
            "at_start": self.at_start,
            "at_finish": self.at_finish,
            "over_limit": self.duration_s > max_disconnect_s + TIME_TOL_S,
        }


@dataclass(frozen=True)
class FlownStretch:
    """A maximal connected stretch of the flown track.

    ``after_outage``: an outage came before it (the tau_min rule applies to it unless it also
    ``at_finish``). ``grazing``: shorter than :data:`planning.checker.GRAZE_M` metres.
    """

    start_s: float
    end_s: float
    start_m: float
    end_m: float
    after_outage: bool
    at_finish: bool

    @property
    def duration_s(self) -> float:
        return self.end_s - self.start_s

    @property
    def length_m(self) -> float:
        return self.end_m - self.start_m

    @property
    def grazing(self) -> bool:
        return self.length_m < GRAZE_M


@dataclass(frozen=True)
class Handover:
    """The serving station changed from ``from_station`` to ``to_station`` (indices into the
    scenario's stations) at ``t_s``, inside one connected stretch."""

    t_s: float
    s_m: float
    from_station: int
    to_station: int


@dataclass(frozen=True)
class LinkTrace:
    """The link measured along a flown track: ``N`` samples, ``K`` stations.

    Arrays: ``t_s`` ``(N,)`` simulation time (s); ``s_m`` ``(N,)`` horizontal arclength flown
    (m, ``s_m[0] == 0``); ``snr_db`` ``(N, K)`` SNR to every station (dB); ``los`` ``(N, K)``
    line-of-sight state drawn by the channel model (all true for free space);
    ``best_station`` ``(N,)`` index of the strongest station (-1 when ``K == 0``);
    ``best_snr_db`` ``(N,)`` its SNR (``-inf`` when ``K == 0``); ``serving_station``
    ``(N,)`` the station serving under the handover rule (-1 out of coverage; not always the
    strongest: see :mod:`telemetry.link`); ``connected`` ``(N,)``
    whether the sample lies in a connected stretch; ``outage_s`` ``(N,)`` how long the
    current outage has lasted at the sample (0 when connected).

    ``outages`` and ``stretches`` alternate and tile ``[t_s[0], t_s[-1]]`` in order; their
    ends come from interpolating between samples (exactly, for the free-space model).

    ``link_state`` ``(N,)``: the link's state at each sample, an index into
    :data:`telemetry.modem.STATE_NAMES` (in-sync, out-of-sync, t310, failure,
    reestablishing; under ``threshold`` only in-sync and failure); ``outage_rule``: the
    outage definition measured with; ``degraded``: the runs below ``S_min`` it counted as no
    outage. ``sinr_db`` and ``rsrp_dbm`` ``(N, K)``: the quality every decision used and each
    station's received reference-signal power (``None`` where a log did not hold them).
    """

    model: str
    station_names: tuple[str, ...]
    min_snr_db: float
    t_s: NDArray[np.float64]
    s_m: NDArray[np.float64]
    snr_db: NDArray[np.float64]
    los: NDArray[np.bool_]
    best_station: NDArray[np.int64]
    best_snr_db: NDArray[np.float64]
    serving_station: NDArray[np.int64]
    connected: NDArray[np.bool_]
    outage_s: NDArray[np.float64]
    outages: tuple[FlownOutage, ...]
    stretches: tuple[FlownStretch, ...]
    handovers: tuple[Handover, ...]
    link_state: NDArray[np.int8] | None = None
    outage_rule: OutageRule | None = field(default=None, compare=False)
    degraded: tuple[Degraded, ...] = ()
    sinr_db: NDArray[np.float64] | None = None
    rsrp_dbm: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        n, k = len(self.t_s), len(self.station_names)
        for name, shape in (
            ("s_m", (n,)),
            ("snr_db", (n, k)),
            ("los", (n, k)),
            ("best_station", (n,)),
            ("best_snr_db", (n,)),
            ("serving_station", (n,)),
            ("connected", (n,)),
            ("outage_s", (n,)),
            ("link_state", (n,)),
            ("sinr_db", (n, k)),
            ("rsrp_dbm", (n, k)),
        ):
            a = getattr(self, name)
            if a is None:
                continue
            if a.shape != shape:
                raise ValueError(f"LinkTrace.{name}: shape {a.shape}, expected {shape}")

    @property
    def n(self) -> int:
        return len(self.t_s)

    @property
    def degraded_s(self) -> float:
        """Total degraded time (s): below ``S_min`` but no outage (see :class:`Degraded`)."""
        return float(sum(d.duration_s for d in self.degraded))

    @property
    def longest_outage_s(self) -> float:
        return longest_outage_s(self.outages)

    @property
    def longest_outage_m(self) -> float:
        return longest_outage_m(self.outages)

    @property
    def length_m(self) -> float:
        return float(self.s_m[-1]) if self.n else 0.0

    def time_over_limit_s(self, max_disconnect_s: float) -> float:
        """Total time spent in outages beyond ``max_disconnect_s`` (s)."""
        return time_over_limit_s(self.outages, max_disconnect_s)

    def short_reconnects(self, min_reconnect_s: float) -> tuple[FlownStretch, ...]:
        """Connected stretches after an outage, not at the finish, shorter than tau_min."""
        if min_reconnect_s <= 0.0:
            return ()
        return tuple(
            s
            for s in self.stretches
            if s.after_outage and not s.at_finish and s.duration_s < min_reconnect_s - TIME_TOL_S
        )

    def merged(self, min_reconnect_s: float) -> MergedOutages:
        """The outages under the merged reading of tau_min (:func:`merge_outages`)."""
        return merge_outages(self.outages, self.short_reconnects(min_reconnect_s))


def longest_outage_s(outages: tuple[FlownOutage, ...]) -> float:
    """The longest of ``outages`` (s; 0 when there is none)."""
    return max((o.duration_s for o in outages), default=0.0)


def longest_outage_m(outages: tuple[FlownOutage, ...]) -> float:
    """The longest of ``outages`` along the track (m; 0 when there is none)."""
    return max((o.length_m for o in outages), default=0.0)


def time_over_limit_s(outages: tuple[FlownOutage, ...], max_disconnect_s: float) -> float:
    """Total time spent in ``outages`` beyond ``max_disconnect_s`` (s)."""
    return float(sum(max(0.0, o.duration_s - max_disconnect_s) for o in outages))


@dataclass(frozen=True)
class MergedOutages:
    """The flown outages as the verdict judges them (:func:`merge_outages`).

    ``outages``: in order, each short reconnection joined with the outages on either side;
    ``merged``: the reconnections shorter than tau_min that were joined so (in order);
    ``unmerged``: reconnections shorter than tau_min without an outage recorded on both
    sides (only where a review cut the outages at a hole in a log's samples), which still
    break the tau_min rule.
    """

    outages: tuple[FlownOutage, ...]
    merged: tuple[FlownStretch, ...]
    unmerged: tuple[FlownStretch, ...]


def merge_outages(
    outages: tuple[FlownOutage, ...], short: tuple[FlownStretch, ...]
) -> MergedOutages:
    """Join every outage to the next across a reconnection in ``short`` between them.

    The merged reading of tau_min in flight (``docs/problem.md``): a reconnection shorter
    than tau_min gives no communication opportunity, so it does not end the outage; the
    outage before it, the reconnection and the outage after it are one outage, from the
    start of the first to the end of the last. Every short reconnection is joined in one
    pass, which is the fixed point of joining them one at a time (joining never changes
    another reconnection's length), so merging a result again changes nothing.

    ``outages`` in time order; ``short`` the connected stretches shorter than tau_min
    (:meth:`LinkTrace.short_reconnects`). A reconnection is joined when an outage ends where
    it begins and another begins where it ends (within :data:`TIME_TOL_S`).
    """
    if not short or not outages:
        return MergedOutages(outages, (), short)
    gaps = {round(s.start_s / TIME_TOL_S): s for s in short}

    def between(a: FlownOutage, b: FlownOutage) -> FlownStretch | None:
        for k in (-1, 0, 1):
            s = gaps.get(round(a.end_s / TIME_TOL_S) + k)
            if (
                s is not None
                and abs(s.start_s - a.end_s) <= TIME_TOL_S
                and abs(s.end_s - b.start_s) <= TIME_TOL_S
            ):
                return s
        return None

    out: list[FlownOutage] = [outages[0]]
    merged: list[FlownStretch] = []
    for o in outages[1:]:
        s = between(out[-1], o)
        if s is None:
            out.append(o)
            continue
        merged.append(s)
        first = out[-1]
        out[-1] = FlownOutage(
            first.start_s, o.end_s, first.start_m, o.end_m, first.at_start, o.at_finish
        )
    used = {id(s) for s in merged}
    return MergedOutages(tuple(out), tuple(merged), tuple(s for s in short if id(s) not in used))


@dataclass(frozen=True)
class Verdict:
    """Planned beside flown, and whether the flight kept the mission's rules.

    ``passed`` when the plan was feasible, the flight completed and every flown outage, as
    judged (``outages``: a reconnection shorter than ``min_reconnect_s`` joined with the
    outages on either side into one, the merged reading of tau_min), lasted at most
    ``max_disconnect_s``. ``merged_reconnects``: the reconnections so joined;
    ``short_reconnects``: short reconnections that could not be joined (no outage recorded
    on one side: a hole in a reviewed log), which break the tau_min rule. ``reasons`` lists
    every broken rule (empty on a pass). Planned figures are ``None`` when there was no
    planned path.
    """

    passed: bool
    reasons: tuple[str, ...]
    max_disconnect_s: float
    min_reconnect_s: float
    planned_feasible: bool
    planned_length_m: float | None
    flown_length_m: float
    planned_longest_outage_s: float | None
    flown_longest_outage_s: float
    flown_longest_outage_m: float
    time_over_limit_s: float
    short_reconnects: tuple[FlownStretch, ...]
    flight_status: str
    flight_reason: str
    outages: tuple[FlownOutage, ...] = ()
    merged_reconnects: tuple[FlownStretch, ...] = ()

    @property
    def word(self) -> VerdictWord:
        return "pass" if self.passed else "fail"

    @property
    def reason(self) -> str:
        if self.passed:
            return (
                f"every outage within {self.max_disconnect_s:g} s "
                f"(longest {self.flown_longest_outage_s:.2f} s)" + merged_text(self)
            )
        return "; ".join(self.reasons)


def merged_text(verdict: Verdict) -> str:
    """What the verdict merged, as its reason states it (empty when nothing was merged):
    ``"; 3 reconnection(s) shorter than 2 s merged into the outages around them (shortest
    7.5 ms)"``."""
    m = verdict.merged_reconnects
    if not m:
        return ""
    return (
        f"; {len(m)} reconnection(s) shorter than {verdict.min_reconnect_s:g} s merged into "
        f"the outages around them (shortest {duration_text(min(s.duration_s for s in m))})"
    )


def duration_text(d_s: float) -> str:
    """A reconnection's length as a verdict states it: in s to 10 ms, and in ms below
    10 ms (a ``modem`` reconnection can be shorter than one 10 ms indication), never 0.00."""
    return f"{d_s:.2f} s" if d_s >= 0.01 else f"{d_s * 1e3:.2g} ms"
