"""The outage definition every measurement uses: ``[link] outage = "threshold" | "modem"``.

``threshold`` is the paper's: the UAV is down wherever the best station's quality (SINR) is
below ``S_min``. ``modem`` declares disconnections as a UE does (:mod:`telemetry._rlm`):
short dips that T310 absorbs are no outage (they are reported as degraded time), a failure
is an outage from the start of the bad stretch that led to it until the link is back. Each
handover costs the machine ``handover_interruption_s`` of no signal (``-inf``), which T310
absorbs like any dip unless the bad stretch it belongs to outlasts it.

:class:`OutageRule` is the definition with its parameters (what a log records, and what
``tether review`` reads back to measure a log again the same way); :class:`Monitor` runs the
``modem`` machine over a track's samples fed in blocks, the quality interpolated linearly
between samples onto the 10 ms indication grid.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from scenarios.model import REESTABLISH_S, Link, OutageDefinition
from telemetry import _rlm

#: ``LinkTrace.link_state`` codes (the per-sample state ``/link/state`` carries).
STATE_NAMES = ("in-sync", "out-of-sync", "t310", "failure", "reestablishing")


@dataclass(frozen=True)
class OutageRule:
    """An outage definition and its parameters (``Qout = min_snr_db``,
    ``Qin = Qout + qin_margin_db``)."""

    definition: OutageDefinition = "threshold"
    qin_margin_db: float = 2.0
    t310_s: float = 2.0
    n310: int = 10
    n311: int = 1
    reestablish_s: float = REESTABLISH_S
    handover_interruption_s: float = 0.0

    @classmethod
    def from_link(cls, link: Link) -> OutageRule:
        """The scenario's ``[link]`` definition (its model's default where unset)."""
        return cls(
            link.outage_definition,
            link.qin_margin_db,
            link.t310_ms / 1000.0,
            link.n310,
            link.n311,
            link.reestablish_s,
            link.handover_interruption_s,
        )

    @property
    def modem(self) -> bool:
        return self.definition == "modem"

    def record(self) -> dict[str, Any]:
        """The definition as the log's ``tether.run`` record holds it (JSON)."""
        return {
            "definition": self.definition,
            "qin_margin_db": self.qin_margin_db,
            "t310_s": self.t310_s,
            "n310": self.n310,
            "n311": self.n311,
            "reestablish_s": self.reestablish_s,
            "handover_interruption_s": self.handover_interruption_s,
            "indication_s": _rlm.INDICATION_S,
            "oos_window_s": _rlm.OOS_WINDOW_S,
            "is_window_s": _rlm.IS_WINDOW_S,
        }

    @classmethod
    def from_record(cls, text: str) -> OutageRule:
        """The rule from :meth:`record`'s JSON text (``ValueError`` if it is not one)."""
        d = json.loads(text)
        if not isinstance(d, dict) or d.get("definition") not in ("threshold", "modem"):
            raise ValueError(f"not an outage definition: {text[:60]!r}")
        return cls(
            d["definition"],
            float(d["qin_margin_db"]),
            float(d["t310_s"]),
            int(d["n310"]),
            int(d["n311"]),
            float(d["reestablish_s"]),
            float(d.get("handover_interruption_s", 0.0)),
        )


@dataclass
class Monitor:
    """The ``modem`` machine along one track, fed its samples in blocks.

    :meth:`add` takes the next samples' times ``(N,)`` and quality ``(N, K)`` (dB, every
    station; the best counts) and runs the indications up to the newest sample. What it has
    decided: :attr:`failures` (closed ``(start_s, end_s)`` outages), :attr:`open_failure`
    (the start of one still running, or ``None``) and :meth:`settled_s` (every time before it
    is decided: nothing that comes later can put it in an outage).

    :meth:`interrupt` adds a stretch of no signal (a handover's interruption) that begins
    after the last :meth:`commit` time: the indications from the commit point on run again
    with it. :meth:`commit` fixes the machine up to a time no later interruption can reach
    (the meter's last final row)."""

    rule: OutageRule
    qout_db: float
    failures: list[tuple[float, float]] = field(default_factory=list)
    open_failure: float | None = None
    interruptions: list[tuple[float, float]] = field(default_factory=list)
    _codes: NDArray[np.int8] = field(default_factory=lambda: np.zeros(1024, dtype=np.int8))
    _state: NDArray[np.float64] = field(default_factory=_rlm.new_state)
    _t0: float = math.nan
    _k: int = 0  # indications run
    _last_t: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    _last_q: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 0)))
    # the indication grid so far (times, best quality) and the committed machine
    _tau: NDArray[np.float64] = field(default_factory=lambda: np.zeros(1024))
    _best: NDArray[np.float64] = field(default_factory=lambda: np.zeros(1024))
    _c_k: int = 0
    _c_state: NDArray[np.float64] = field(default_factory=_rlm.new_state)
    _c_failures: int = 0
    _c_open: float | None = None

    def add(self, t_s: NDArray[np.float64], quality_db: NDArray[np.float64]) -> None:
        if not len(t_s):
            return
        if math.isnan(self._t0):
            self._t0 = float(t_s[0])
        t = np.concatenate([self._last_t, t_s])
        q = np.concatenate([self._last_q.reshape(-1, quality_db.shape[1]), quality_db])
        k_end = int(math.floor((float(t[-1]) - self._t0) / _rlm.INDICATION_S + 1e-9))
        if self._t0 + k_end * _rlm.INDICATION_S > t[-1]:  # the same grid however cut
            k_end -= 1
        ks = np.arange(self._k, k_end + 1)
        self._last_t, self._last_q = t[-1:], q[-1:]
        if not len(ks):
            return
        tau = self._t0 + ks * _rlm.INDICATION_S
        i = np.clip(np.searchsorted(t, tau, side="right") - 1, 0, max(len(t) - 2, 0))
        if len(t) >= 2:
            dt = t[i + 1] - t[i]
            f = np.where(dt > 0, (tau - t[i]) / np.where(dt > 0, dt, 1.0), 0.0)
            qi = q[i] + f[:, None] * (q[i + 1] - q[i])
        else:
            qi = q[i]
        best = qi.max(axis=1) if qi.shape[1] else np.full(len(tau), -math.inf)
        k1 = k_end + 1
        if k1 > len(self._tau):
            size = max(k1, 2 * len(self._tau))
            self._tau = np.concatenate([self._tau, np.zeros(size - len(self._tau))])
            self._best = np.concatenate([self._best, np.zeros(size - len(self._best))])
            self._codes = np.concatenate(
                [self._codes, np.zeros(size - len(self._codes), dtype=np.int8)]
            )
        self._tau[self._k : k1] = tau
        self._best[self._k : k1] = best
        self._run(self._k, k1)

    def _grid(self, k0: int, k1: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Indications ``k0:k1``: times and the best quality, interruptions applied."""
        tau = self._tau[k0:k1]
        best = self._best[k0:k1]
        if self.interruptions and len(tau):
            best = best.copy()
            for a, b in self.interruptions:
                if b > tau[0]:
                    best[(tau > a) & (tau < b)] = -math.inf
        return tau, best

    def _run(self, k0: int, k1: int) -> None:
        """Run indications ``k0:k1`` from the machine's current state."""
        tau, best = self._grid(k0, k1)
        r = self.rule
        codes, kind, a, b, m = _rlm.monitor(
            tau, best, self.qout_db, self.qout_db + r.qin_margin_db, r.n310, r.n311, r.t310_s,
            r.reestablish_s, self._state,
        )  # fmt: skip
        self._codes[k0:k1] = codes
        self._k = k1
        for e in range(m):
            if kind[e] == 0:
                self.open_failure = float(a[e])
            elif self.open_failure is not None:
                self.failures.append((self.open_failure, float(a[e])))
                self.open_failure = None

    def _rewind(self) -> None:
        """Back to the committed machine (its state, events and codes)."""
        self._state = self._c_state.copy()
        del self.failures[self._c_failures :]
        self.open_failure = self._c_open
        self._k = self._c_k

    def interrupt(self, start_s: float, end_s: float) -> None:
        """No signal over ``(start_s, end_s)``: the indications after the handover's instant
        (``start_s`` after the last commit); the indications from the commit point on are run
        again."""
        self.interruptions.append((start_s, end_s))
        k_end = self._k
        self._rewind()
        self._run(self._c_k, k_end)

    def commit(self, t_s: float) -> None:
        """Fix the machine up to the last indication before ``t_s``."""
        if math.isnan(self._t0) or not self.rule.handover_interruption_s:
            return
        k = min(int(math.ceil((t_s - self._t0) / _rlm.INDICATION_S - 1e-6)), self._k)
        if k <= self._c_k:
            return
        k_end = self._k
        self._rewind()
        self._run(self._c_k, k)
        self._c_k = k
        self._c_state = self._state.copy()
        self._c_failures = len(self.failures)
        self._c_open = self.open_failure
        self._run(k, k_end)

    def settled_s(self) -> float:
        """Every time before this is decided (``-inf`` before the first indication)."""
        if self._k == 0:
            return -math.inf
        s = self._state
        now = self._t0 + (self._k - 1) * _rlm.INDICATION_S
        phase = s[_rlm.PHASE]
        if self.open_failure is not None:
            return self.open_failure
        if phase == _rlm.T310_RUNNING:
            return float(s[_rlm.EPISODE])
        if phase == _rlm.IN_SYNC and s[_rlm.LAST_BELOW] < now - _rlm.OOS_WINDOW_S - 1e-9:
            return float(self._last_t[-1])
        return min(float(s[_rlm.LAST_CROSS]), now)

    def code_at(self, t_s: NDArray[np.float64]) -> NDArray[np.int8]:
        """The machine's phase at times ``t_s`` (those of indications run): that of the last
        indication at or before each."""
        codes = self._codes[: self._k]
        if not len(codes):
            return np.zeros(len(t_s), dtype=np.int8)
        k = np.floor((np.asarray(t_s) - self._t0) / _rlm.INDICATION_S + 1e-9).astype(np.int64)
        return codes[np.clip(k, 0, len(codes) - 1)]
