"""Link models: SNR from every station to every sample of a flown track.

A model is a small object with :meth:`LinkModel.sampler` (SNR and line-of-sight state at the
samples of one track, fed to it in blocks) and :meth:`LinkModel.cover` (where along the
track, between samples too, some station is connected). :func:`model_for` picks the
scenario's ``[link] model``:

``free-space``
    The paper's model: ``snr_db = ref_snr_db - 20 log10(d_3D)``, unit gains. Connected means
    within the 3-D range ``10**((ref_snr_db - min_snr_db) / 20)`` of a station, so coverage
    crossings are solved exactly on every sample-to-sample chord; on a track flown exactly
    along the plan at constant altitude this reproduces the planner's checker.
``3gpp-rma-av``, ``3gpp-uma-av``
    3GPP TR 36.777 Annex B aerial-UE models (rural / urban macro): LoS probability, LoS and
    NLoS path loss, log-normal shadow fading, with the station's transmit power, the
    bandwidth and the UAV receiver's noise figure turning path loss into SNR::

        snr_db = tx_power_dbm + G_bs_dbi - PL_db - SF_db - (-174 + 10 log10(B_Hz) + NF_db)

    Defaults (``scenarios.model.Link``): 46 dBm, 10 MHz, 7 dB, so the noise floor is -97 dBm.
    The LoS state and the shadow fading are spatially correlated along the track: each station
    has two unit Gauss-Markov processes in distance flown (decorrelation
    ``shadow_decorrelation_m``); LoS holds where ``Phi(z_los) < P_LoS``, and
    ``SF = sigma(state) * z_sf``. All draws come from the ``rng`` passed in, through two
    children of it (one for the LoS processes, one for the shadowing), a sample's row at a
    time, so a track fed in blocks of any sizes draws the same numbers as fed whole. Crossings
    are located by interpolating each station's SNR margin linearly between samples.

Per station, ``tx_power_dbm`` and ``downtilt_deg`` override the ``[link]`` values (the power
only matters to the 3GPP models: free space takes its budget from ``ref_snr_db``).

Antennas: ``omni`` (0 dBi for the 3GPP models; unit gain for free space) or ``sector``: the
3GPP element pattern (TR 38.901 Table 7.3-1: 65 deg 3 dB beamwidths, 30 dB side-lobe and
front-to-back limits, 8 dBi peak) pointed at the station's ``azimuth_deg`` and tilted down by
``downtilt_deg``. With free space the sector pattern is applied relative to its peak
(``ref_snr_db`` already holds the gains) and crossings are then interpolated, not exact.

Formulas (d in m, f_c in GHz, h = UAV height above ground in m; verified against the
tables of TR 36.777 Annex B, and across independent ports of it):

- LoS probability: 1 if ``d_2D <= d1`` else ``d1/d_2D + exp(-d_2D/p1) (1 - d1/d_2D)``.
  RMa-AV: 1 for h > 40; for 10 < h <= 40 ``p1 = max(15021 log10 h - 16053, 1000)``,
  ``d1 = max(1350.8 log10 h - 1602, 18)``. UMa-AV: 1 for h > 100; for 22.5 < h <= 100
  ``p1 = 4300 log10 h - 3800``, ``d1 = max(460 log10 h - 700, 18)``.
- RMa-AV LoS ``max(23.9 - 1.8 log10 h, 20) log10 d_3D + 20 log10(40 pi f_c / 3)``;
  NLoS ``max(PL_LoS, -12 + (35 - 5.3 log10 h) log10 d_3D + 20 log10(40 pi f_c / 3))``.
- UMa-AV LoS ``28 + 22 log10 d_3D + 20 log10 f_c``;
  NLoS ``-17.5 + (46 - 7 log10 h) log10 d_3D + 20 log10(40 pi f_c / 3)``.
- Shadow fading sigma: RMa-AV LoS ``4.2 exp(-0.0046 h)``, NLoS 6; UMa-AV LoS
  ``4.64 exp(-0.0066 h)``, NLoS 6.

The aerial formulas hold for 10 (RMa) or 22.5 (UMa) < h <= 300 m; heights outside are
clamped into that range (Tether's UAV flies at tens to hundreds of metres) and ``d_3D`` is
floored at 10 m. The correlation is along the track, not a 2-D field: flying over the same
spot twice draws new values.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal, Protocol

import numpy as np
from numpy.typing import NDArray

from scenarios.coverage import max_range_m
from scenarios.model import Link, Scenario, Station
from telemetry import _kernels

#: Thermal noise density at 290 K (dBm/Hz).
THERMAL_NOISE_DBM_PER_HZ = -174.0
#: 3GPP element pattern (TR 38.901 Table 7.3-1).
SECTOR_BEAMWIDTH_DEG = 65.0
SECTOR_SIDE_LOBE_DB = 30.0
SECTOR_FRONT_BACK_DB = 30.0
SECTOR_PEAK_DBI = 8.0
#: Shortest 3-D distance the 3GPP formulas are evaluated at (m).
MIN_DISTANCE_M = 10.0


@dataclass(frozen=True)
class LinkSample:
    """SNR ``snr_db`` ``(N, K)`` (dB) and line-of-sight state ``los`` ``(N, K)``."""

    snr_db: NDArray[np.float64]
    los: NDArray[np.bool_]


class LinkModel(Protocol):
    """What :func:`telemetry.link.evaluate` needs from a link model."""

    @property
    def name(self) -> str:
        """The ``[link] model`` value it implements."""
        ...

    @property
    def min_snr_db(self) -> float:
        """Connection threshold ``S_min`` (dB)."""
        ...

    def sampler(self, rng: np.random.Generator) -> Sampler:
        """A sampler for one track: called with its positions ``(N_b, 3)`` (ENU m, up above
        ground) block after block, in track order (correlated models carry their state from
        block to block), it gives their SNR to every station."""
        ...

    def cover(
        self, pos_enu_m: NDArray[np.float64], snr_db: NDArray[np.float64], first: int = 0
    ) -> NDArray[np.float64]:
        """Merged connected intervals ``(M, 2)`` in the track parameter ``u`` (see
        :mod:`telemetry._kernels`) along the samples ``pos_enu_m`` with their SNR, the first of
        them being sample ``first`` of the track."""
        ...


#: One track's sampler (see :meth:`LinkModel.sampler`).
Sampler = Callable[[NDArray[np.float64]], LinkSample]


def station_positions(stations: tuple[Station, ...]) -> NDArray[np.float64]:
    """``(K, 3)`` antenna positions (x, y, height) in ENU metres."""
    return np.array([(s.x_m, s.y_m, s.height_m) for s in stations], dtype=np.float64).reshape(-1, 3)


def sector_gain_db(
    pos_enu_m: NDArray[np.float64],
    stations: tuple[Station, ...],
    downtilt_deg: float,
) -> NDArray[np.float64]:
    """3GPP sector element gain ``(N, K)`` (dBi, peak :data:`SECTOR_PEAK_DBI`) towards each
    sample, for antennas pointed at each station's ``azimuth_deg`` (clockwise from north) and
    tilted below the horizon by the station's ``downtilt_deg``, or ``downtilt_deg`` where the
    station leaves it unset."""
    st = station_positions(stations)
    d = pos_enu_m[:, None, :] - st[None, :, :]
    horiz = np.hypot(d[..., 0], d[..., 1])
    elev_deg = np.degrees(np.arctan2(d[..., 2], horiz))
    bearing_deg = np.degrees(np.arctan2(d[..., 0], d[..., 1]))
    az = np.array([s.azimuth_deg for s in stations], dtype=np.float64)
    tilt = np.array(
        [downtilt_deg if s.downtilt_deg is None else s.downtilt_deg for s in stations],
        dtype=np.float64,
    )
    phi = (bearing_deg - az[None, :] + 180.0) % 360.0 - 180.0
    a_v = np.minimum(
        12.0 * ((elev_deg + tilt[None, :]) / SECTOR_BEAMWIDTH_DEG) ** 2, SECTOR_SIDE_LOBE_DB
    )
    a_h = np.minimum(12.0 * (phi / SECTOR_BEAMWIDTH_DEG) ** 2, SECTOR_FRONT_BACK_DB)
    return SECTOR_PEAK_DBI - np.minimum(a_v + a_h, SECTOR_FRONT_BACK_DB)


def _distances(
    pos_enu_m: NDArray[np.float64], stations: tuple[Station, ...]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    st = station_positions(stations)
    d = pos_enu_m[:, None, :] - st[None, :, :]
    d2 = np.hypot(d[..., 0], d[..., 1])
    return d2, np.sqrt(d2 * d2 + d[..., 2] ** 2)


def margin_intervals(
    snr_db: NDArray[np.float64], min_snr_db: float, first: int = 0
) -> NDArray[np.float64]:
    """Connected intervals in ``u`` where some station's SNR, interpolated linearly between
    samples, is at least ``min_snr_db`` (the samples from track index ``first``)."""
    return _kernels.intervals(
        _kernels.margin_cover(np.ascontiguousarray(snr_db - min_snr_db), first)
    )


@dataclass(frozen=True)
class FreeSpace:
    """The paper's free-space line-of-sight link (see the module docstring)."""

    stations: tuple[Station, ...]
    ref_snr_db: float
    min_snr_db: float
    sector: bool = False
    downtilt_deg: float = 0.0
    name: str = "free-space"

    def sample(self, pos_enu_m: NDArray[np.float64], rng: np.random.Generator) -> LinkSample:
        """The SNR at ``pos_enu_m`` (free space draws nothing)."""
        return self._sample(pos_enu_m)

    def sampler(self, rng: np.random.Generator) -> Sampler:
        return self._sample

    def _sample(self, pos_enu_m: NDArray[np.float64]) -> LinkSample:
        _, d3 = _distances(pos_enu_m, self.stations)
        snr = self.ref_snr_db - 20.0 * np.log10(d3)
        if self.sector:
            snr = (
                snr + sector_gain_db(pos_enu_m, self.stations, self.downtilt_deg) - SECTOR_PEAK_DBI
            )
        return LinkSample(snr, np.ones(snr.shape, dtype=np.bool_))

    def coverage_probability(self, pos_enu_m: NDArray[np.float64]) -> NDArray[np.float64]:
        """1 where the SNR reaches ``S_min``, else 0 (``(N, K)``: free space draws nothing)."""
        return (self._sample(pos_enu_m).snr_db >= self.min_snr_db).astype(np.float64)

    def cover(
        self, pos_enu_m: NDArray[np.float64], snr_db: NDArray[np.float64], first: int = 0
    ) -> NDArray[np.float64]:
        if self.sector:
            return margin_intervals(snr_db, self.min_snr_db, first)
        reach = max_range_m(self.ref_snr_db, self.min_snr_db)
        radius = np.full(len(self.stations), reach)
        return _kernels.intervals(
            _kernels.sphere_cover(
                np.ascontiguousarray(pos_enu_m), station_positions(self.stations), radius, first
            )
        )


Environment = Literal["rma", "uma"]


def los_probability(
    env: Environment, d2d_m: NDArray[np.float64], h_m: NDArray[np.float64]
) -> NDArray[np.float64]:
    """TR 36.777 aerial LoS probability (any matching shapes); heights are clamped into the
    model's range (RMa-AV 10-300 m, UMa-AV 22.5-300 m)."""
    lo_h, flat_h, a_p, b_p, p_floor, a_d, b_d = (
        (10.0, 40.0, 15021.0, -16053.0, 1000.0, 1350.8, -1602.0)
        if env == "rma"
        else (22.5, 100.0, 4300.0, -3800.0, -math.inf, 460.0, -700.0)
    )
    h = np.clip(h_m, lo_h, 300.0)
    lh = np.log10(h)
    p1 = np.maximum(a_p * lh + b_p, p_floor)
    d1 = np.maximum(a_d * lh + b_d, 18.0)
    d = np.maximum(d2d_m, 1e-9)
    p = d1 / d + np.exp(-d / p1) * (1.0 - d1 / d)
    p = np.where(d <= d1, 1.0, p)
    return np.where(h > flat_h, 1.0, np.clip(p, 0.0, 1.0))


def path_loss_db(
    env: Environment,
    los: NDArray[np.bool_] | bool,
    d3d_m: NDArray[np.float64],
    h_m: NDArray[np.float64],
    carrier_ghz: float,
) -> NDArray[np.float64]:
    """TR 36.777 aerial path loss (dB) in LoS (``los`` true) or NLoS."""
    lo_h = 10.0 if env == "rma" else 22.5
    h = np.clip(h_m, lo_h, 300.0)
    lh = np.log10(h)
    ld = np.log10(np.maximum(d3d_m, MIN_DISTANCE_M))
    fs = 20.0 * math.log10(40.0 * math.pi * carrier_ghz / 3.0)
    if env == "rma":
        pl_los = np.maximum(23.9 - 1.8 * lh, 20.0) * ld + fs
        pl_nlos = np.maximum(pl_los, -12.0 + (35.0 - 5.3 * lh) * ld + fs)
    else:
        pl_los = 28.0 + 22.0 * ld + 20.0 * math.log10(carrier_ghz)
        pl_nlos = -17.5 + (46.0 - 7.0 * lh) * ld + fs
    return np.where(los, pl_los, pl_nlos)


def shadow_sigma_db(
    env: Environment, los: NDArray[np.bool_] | bool, h_m: NDArray[np.float64]
) -> NDArray[np.float64]:
    """TR 36.777 aerial shadow-fading standard deviation (dB)."""
    lo_h = 10.0 if env == "rma" else 22.5
    h = np.clip(h_m, lo_h, 300.0)
    sig_los = 4.2 * np.exp(-0.0046 * h) if env == "rma" else 4.64 * np.exp(-0.0066 * h)
    return np.where(los, sig_los, 6.0)


def noise_dbm(bandwidth_mhz: float, noise_figure_db: float) -> float:
    """Receiver noise power (dBm): thermal noise over the bandwidth plus the noise figure."""
    return THERMAL_NOISE_DBM_PER_HZ + 10.0 * math.log10(bandwidth_mhz * 1e6) + noise_figure_db


@dataclass(frozen=True)
class Aerial3gpp:
    """TR 36.777 aerial-UE link (see the module docstring)."""

    env: Environment
    stations: tuple[Station, ...]
    link: Link
    name: str
    min_snr_db: float

    def sample(self, pos_enu_m: NDArray[np.float64], rng: np.random.Generator) -> LinkSample:
        """The SNR along the whole track ``pos_enu_m``, drawn from ``rng``."""
        return self.sampler(rng)(pos_enu_m)

    def sampler(self, rng: np.random.Generator) -> Sampler:
        los_rng, sf_rng = rng.spawn(2)
        none = np.zeros((0, len(self.stations)))
        return _Aerial3gppSampler(self, los_rng, sf_rng, np.zeros((0, 3)), none, none)

    def snr_db(
        self, pos_enu_m: NDArray[np.float64], z_los: NDArray[np.float64], z_sf: NDArray[np.float64]
    ) -> LinkSample:
        """The SNR at ``pos_enu_m`` given the unit LoS and shadowing processes there."""
        n, k = len(pos_enu_m), len(self.stations)
        d2, d3 = _distances(pos_enu_m, self.stations)
        h = np.broadcast_to(pos_enu_m[:, 2:3], (n, k))
        los = _kernels.std_normal_cdf(z_los) < los_probability(self.env, d2, h)
        pl = path_loss_db(self.env, los, d3, h, self.link.carrier_ghz)
        if self.link.shadowing:
            pl = pl + shadow_sigma_db(self.env, los, h) * z_sf
        gain = (
            sector_gain_db(pos_enu_m, self.stations, self.link.downtilt_deg)
            if self.link.antenna == "sector"
            else 0.0
        )
        power = np.array(
            [
                self.link.tx_power_dbm if st.tx_power_dbm is None else st.tx_power_dbm
                for st in self.stations
            ],
            dtype=np.float64,
        )
        snr = (
            power[None, :]
            + gain
            - pl
            - noise_dbm(self.link.bandwidth_mhz, self.link.noise_figure_db)
        )
        return LinkSample(np.asarray(snr, dtype=np.float64).reshape(n, k), los)

    def cover(
        self, pos_enu_m: NDArray[np.float64], snr_db: NDArray[np.float64], first: int = 0
    ) -> NDArray[np.float64]:
        return margin_intervals(snr_db, self.min_snr_db, first)

    def coverage_probability(self, pos_enu_m: NDArray[np.float64]) -> NDArray[np.float64]:
        """``P(SNR >= S_min)`` ``(N, K)`` from each station at each of ``pos_enu_m``: the
        marginal of the sampler's draws at one point, the LoS/NLoS mixture
        ``P_LoS Phi(m_LoS / sigma_LoS) + (1 - P_LoS) Phi(m_NLoS / sigma_NLoS)`` with ``m`` the
        median SNR's excess over ``S_min`` in that state (:meth:`snr_db` with the shadowing
        process at 0) and ``sigma`` the state's shadow spread (a step without shadowing)."""
        n, k = len(pos_enu_m), len(self.stations)
        d2, _ = _distances(pos_enu_m, self.stations)
        h = np.broadcast_to(pos_enu_m[:, 2:3], (n, k))
        p_los = los_probability(self.env, d2, h)
        zero = np.zeros((n, k))
        out = np.zeros((n, k))
        for los, weight in ((True, p_los), (False, 1.0 - p_los)):
            # Phi(-inf) = 0 < P_LoS: the LoS state wherever it has any probability; +inf: NLoS
            z_los = np.full((n, k), -np.inf if los else np.inf)
            excess = self.snr_db(pos_enu_m, z_los, zero).snr_db - self.min_snr_db
            if self.link.shadowing:
                sigma = shadow_sigma_db(self.env, los, h)
                covered = _kernels.std_normal_cdf(np.ascontiguousarray(excess / sigma))
            else:
                covered = (excess >= 0.0).astype(np.float64)
            out += weight * covered
        return np.clip(out, 0.0, 1.0)


def reach_m(
    model: FreeSpace | Aerial3gpp,
    altitude_m: float,
    quantile: float,
    max_range_m: float = 100_000.0,
    tol_m: float = 0.01,
) -> NDArray[np.float64]:
    """Per station, the largest horizontal distance (m) at which a UAV at ``altitude_m``
    is connected to it with probability at least ``quantile`` (``coverage_probability``),
    along the station's best direction: its ``azimuth_deg`` (the sector's boresight; any
    direction for an omni antenna). 0 where no distance up to ``max_range_m`` reaches the
    quantile. The outer edge of coverage: a nearer hole (a downtilted sector right above
    its mast) is not looked for. Scanned at 1 m to 5 km (geometrically beyond), then
    bisected to ``tol_m``."""
    if not 0.0 < quantile < 1.0:
        raise ValueError(f"quantile must be in (0, 1), got {quantile!r}")
    near = np.arange(0.0, min(5000.0, max_range_m) + 1.0, 1.0)
    far = np.geomspace(5000.0, max_range_m, 400) if max_range_m > 5000.0 else np.zeros(0)
    grid = np.concatenate([near, far[1:]])
    out = np.zeros(len(model.stations))
    for j, st in enumerate(model.stations):
        one = dataclasses.replace(model, stations=(st,))
        direction = (math.sin(math.radians(st.azimuth_deg)), math.cos(math.radians(st.azimuth_deg)))

        def p(d: NDArray[np.float64], one: FreeSpace | Aerial3gpp = one, u: Any = direction) -> Any:
            s0 = one.stations[0]
            pos = np.column_stack(
                [s0.x_m + d * u[0], s0.y_m + d * u[1], np.full(len(d), altitude_m)]
            )
            return one.coverage_probability(pos)[:, 0]

        ok = np.flatnonzero(p(grid) >= quantile)
        if not len(ok):
            continue
        i = int(ok[-1])
        if i == len(grid) - 1:
            out[j] = grid[i]
            continue
        lo, hi = float(grid[i]), float(grid[i + 1])
        while hi - lo > tol_m:
            mid = 0.5 * (lo + hi)
            if p(np.array([mid]))[0] >= quantile:
                lo = mid
            else:
                hi = mid
        out[j] = lo
    return out


@dataclass
class _Aerial3gppSampler:
    """One track's draws: the two Gauss-Markov processes carried from block to block."""

    model: Aerial3gpp
    los_rng: np.random.Generator
    sf_rng: np.random.Generator
    last_pos: NDArray[np.float64]  # the block before's last sample: (1, 3), or (0, 3) at first
    last_los: NDArray[np.float64]  # ... and the two processes there, (1 or 0, K)
    last_sf: NDArray[np.float64]

    def __call__(self, pos_enu_m: NDArray[np.float64]) -> LinkSample:
        n, k = len(pos_enu_m), len(self.model.stations)
        step = np.linalg.norm(np.diff(np.concatenate([self.last_pos, pos_enu_m]), axis=0), axis=1)
        if not len(self.last_pos):
            step = np.concatenate([[0.0], step])
        dec = self.model.link.shadow_decorrelation_m
        # both draws are made whether or not shadowing is on, so toggling it keeps LoS states
        z_los = _kernels.ar1_along(step, dec, self.los_rng.standard_normal((n, k)), self.last_los)
        z_sf = _kernels.ar1_along(step, dec, self.sf_rng.standard_normal((n, k)), self.last_sf)
        if n:
            self.last_pos, self.last_los, self.last_sf = pos_enu_m[-1:], z_los[-1:], z_sf[-1:]
        return self.model.snr_db(pos_enu_m, z_los, z_sf)


def model_for(scenario: Scenario) -> LinkModel:
    """The link model named by ``scenario.link.model``."""
    link = scenario.link
    if link.model == "free-space":
        return FreeSpace(
            scenario.stations,
            link.ref_snr_db,
            link.min_snr_db,
            sector=link.antenna == "sector",
            downtilt_deg=link.downtilt_deg,
        )
    env: Environment = "rma" if link.model == "3gpp-rma-av" else "uma"
    return Aerial3gpp(env, scenario.stations, link, link.model, link.min_snr_db)
