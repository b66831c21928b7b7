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
    The LoS state and the shadow fading are spatially consistent (TR 38.901 section 7.6.3,
    section 7.4.4): per site (the sectors of one mast share them, TR 38.901 section 7.5 step 4)
    three unit Gaussian fields on the plane (:mod:`telemetry._field`), one for the LoS state
    and one for the shadowing in each state, with exponential correlation over the model's
    distances (:func:`decorrelation_m`). LoS holds where ``Phi(z_los) < P_LoS`` and ``SF =
    sigma(state) * z_sf(state)``. The fields are drawn from ``[link] field_seed`` alone: every
    flight, every pass over a place and the plan see the same value there. Crossings are
    located by interpolating each station's margin linearly between samples.

Interference (``[link] load``, both models): every station but the one measured radiates at
``load`` of its power, so the quality of station ``j`` is its SINR
``S_j / (N + load * sum_{i != j} S_i)`` (sectors of the same site included); with ``load = 0``
it is the SNR itself. The reference signal's received power ``rsrp_dbm`` is the received power
per resource element: ``snr_db + noise_dbm - 10 log10(12 N_RB)`` with ``N_RB = 5`` resource
blocks per MHz (LTE: 50 in 10 MHz).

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
floored at 10 m.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal, Protocol

import numpy as np
from numpy.typing import NDArray

from scenarios.coverage import free_space_snr_db, max_range_m
from scenarios.model import Link, Scenario, Station
from telemetry import _field, _kernels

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
    """SNR ``snr_db`` ``(N, K)`` (dB) and line-of-sight state ``los`` ``(N, K)``; ``sinr_db``
    ``(N, K)`` the quality with interference (the SNR itself without) and ``rsrp_dbm``
    ``(N, K)`` (``None``: not known, as from a log of SNR alone)."""

    snr_db: NDArray[np.float64]
    los: NDArray[np.bool_]
    sinr_db: NDArray[np.float64] | None = None
    rsrp_dbm: NDArray[np.float64] | None = None

    @property
    def quality_db(self) -> NDArray[np.float64]:
        """What the link is judged on: the SINR (the SNR where there is none)."""
        return self.snr_db if self.sinr_db is None else self.sinr_db


#: Resource blocks per MHz of bandwidth (LTE: 50 in 10 MHz) and subcarriers per block.
RB_PER_MHZ = 5.0
SUBCARRIERS_PER_RB = 12


def sinr_db(snr_db: NDArray[np.float64], load: float) -> NDArray[np.float64]:
    """SINR ``(N, K)`` of every station against the others radiating at ``load`` of their
    power: ``S_j / (N + load * sum_{i != j} S_i)`` from the SNRs ``S / N`` ``(N, K)`` (dB).
    ``load = 0`` returns ``snr_db`` itself."""
    if load == 0.0:
        return snr_db
    lin = 10.0 ** (snr_db / 10.0)
    others = lin.sum(axis=1, keepdims=True) - lin
    return np.asarray(snr_db - 10.0 * np.log10(1.0 + load * others), dtype=np.float64)


def rsrp_dbm(snr_db: NDArray[np.float64], link: Link) -> NDArray[np.float64]:
    """RSRP ``(N, K)`` (dBm per resource element) from the SNR over the whole band."""
    n_sc = SUBCARRIERS_PER_RB * RB_PER_MHZ * link.bandwidth_mhz
    return np.asarray(
        snr_db + noise_dbm(link.bandwidth_mhz, link.noise_figure_db) - 10.0 * math.log10(n_sc),
        dtype=np.float64,
    )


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
    link: Link | None = None

    def sample(self, pos_enu_m: NDArray[np.float64], rng: np.random.Generator) -> LinkSample:
        """The SNR at ``pos_enu_m`` (free space draws nothing)."""
        return self._sample(pos_enu_m)

    def sampler(self, rng: np.random.Generator) -> Sampler:
        return self._sample

    def _sample(self, pos_enu_m: NDArray[np.float64]) -> LinkSample:
        _, d3 = _distances(pos_enu_m, self.stations)
        snr = free_space_snr_db(self.ref_snr_db, d3)
        if self.sector:
            snr = (
                snr + sector_gain_db(pos_enu_m, self.stations, self.downtilt_deg) - SECTOR_PEAK_DBI
            )
        los = np.ones(snr.shape, dtype=np.bool_)
        if self.link is None:
            return LinkSample(snr, los)
        return LinkSample(snr, los, sinr_db(snr, self.link.load), rsrp_dbm(snr, self.link))

    @property
    def _load(self) -> float:
        return 0.0 if self.link is None else self.link.load

    def coverage_probability(self, pos_enu_m: NDArray[np.float64]) -> NDArray[np.float64]:
        """1 where the quality reaches ``S_min``, else 0 (``(N, K)``: free space draws
        nothing)."""
        return (self._sample(pos_enu_m).quality_db >= self.min_snr_db).astype(np.float64)

    def cover(
        self, pos_enu_m: NDArray[np.float64], snr_db: NDArray[np.float64], first: int = 0
    ) -> NDArray[np.float64]:
        if self.sector or self._load > 0.0:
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
        """The fields' sampler (``rng`` is not drawn from: the fields are the world's)."""
        return self.at

    @functools.cached_property
    def fields(self) -> ShadowFields:
        """The LoS and shadowing fields of this model's stations."""
        return ShadowFields.draw(self.env, self.stations, self.link)

    def at(self, pos_enu_m: NDArray[np.float64]) -> LinkSample:
        """The link at ``pos_enu_m`` ``(N, 3)``: the same wherever and whenever asked."""
        d2, d3, h = self._geometry(pos_enu_m)
        p = los_probability(self.env, d2, h)
        # each field is evaluated only where it is read (the others' values stay 0): the LoS
        # state where 0 < P_LoS < 1, then the shadowing of the state each link is in
        f = self.fields
        z_los = f.where(pos_enu_m, 0, (p > 0.0) & (p < 1.0))
        # C-contiguous as every call's (a field's columns picked per station are F-ordered)
        los = _kernels.std_normal_cdf(np.ascontiguousarray(z_los)) < p
        sf = self.link.shadowing
        z_sf = f.where(pos_enu_m, 1, los & sf)
        z_sf_nlos = f.where(pos_enu_m, 2, ~los & sf)
        return self._sample(pos_enu_m, d3, h, los, z_sf, z_sf_nlos)

    def snr_db(
        self,
        pos_enu_m: NDArray[np.float64],
        z_los: NDArray[np.float64],
        z_sf: NDArray[np.float64],
        z_sf_nlos: NDArray[np.float64] | None = None,
    ) -> LinkSample:
        """The SNR at ``pos_enu_m`` given the unit LoS and shadowing fields there (``z_sf``
        in LoS, ``z_sf_nlos`` in NLoS; ``None``: ``z_sf`` in both)."""
        d2, d3, h = self._geometry(pos_enu_m)
        # C-contiguous as every call's (a field's columns picked per station are F-ordered)
        p_los = los_probability(self.env, d2, h)
        los = _kernels.std_normal_cdf(np.ascontiguousarray(z_los)) < p_los
        return self._sample(pos_enu_m, d3, h, los, z_sf, z_sf_nlos)

    def _geometry(
        self, pos_enu_m: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """The 2-D and 3-D distances to each station and the UAV's height, ``(N, K)``."""
        d2, d3 = _distances(pos_enu_m, self.stations)
        h = np.broadcast_to(pos_enu_m[:, 2:3], (len(pos_enu_m), len(self.stations)))
        return d2, d3, h

    def _sample(
        self,
        pos_enu_m: NDArray[np.float64],
        d3: NDArray[np.float64],
        h: NDArray[np.float64],
        los: NDArray[np.bool_],
        z_sf: NDArray[np.float64],
        z_sf_nlos: NDArray[np.float64] | None,
    ) -> LinkSample:
        """The link given the 3-D distances and heights ``(N, K)``, the LoS states and the
        unit shadowing fields there (:meth:`snr_db`'s, with the geometry already at hand)."""
        n, k = len(pos_enu_m), len(self.stations)
        pl = path_loss_db(self.env, los, d3, h, self.link.carrier_ghz)
        if self.link.shadowing:
            z = z_sf if z_sf_nlos is None else np.where(los, z_sf, z_sf_nlos)
            pl = pl + shadow_sigma_db(self.env, los, h) * z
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
        snr = np.asarray(snr, dtype=np.float64).reshape(n, k)
        return LinkSample(snr, los, sinr_db(snr, self.link.load), rsrp_dbm(snr, self.link))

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


#: Correlation distances (m) of the spatially consistent fields, TR 38.901 Table 7.5-6 (shadow
#: fading, LoS and NLoS) and Table 7.6.3.1-2 (the LoS state), which TR 36.777 Annex B keeps
#: for the aerial scenarios: ``(sf_los, sf_nlos, los_state)``.
DECORRELATION_M: dict[str, tuple[float, float, float]] = {
    "rma": (37.0, 120.0, 60.0),
    "uma": (37.0, 50.0, 50.0),
}


def decorrelation_m(env: Environment, link: Link) -> tuple[float, float, float]:
    """``(sf_los, sf_nlos, los_state)`` correlation distances (m): the model's, or
    ``[link] shadow_decorrelation_m`` (both shadowing states) / ``los_decorrelation_m``."""
    sf_los, sf_nlos, los = DECORRELATION_M[env]
    if link.shadow_decorrelation_m is not None:
        sf_los = sf_nlos = link.shadow_decorrelation_m
    if link.los_decorrelation_m is not None:
        los = link.los_decorrelation_m
    return sf_los, sf_nlos, los


def sites(stations: tuple[Station, ...]) -> NDArray[np.int64]:
    """``(K,)`` the site of each station: stations at the same ``(x, y)`` share one (the
    sectors of one mast), numbered in order of first appearance."""
    seen: dict[tuple[float, float], int] = {}
    return np.array(
        [seen.setdefault((st.x_m, st.y_m), len(seen)) for st in stations], dtype=np.int64
    )


@dataclass(frozen=True)
class ShadowFields:
    """Per site, the LoS-state field and the shadowing field of each state (unit Gaussian,
    :mod:`telemetry._field`), drawn from ``[link] field_seed``: ``kx, ky, phase``
    ``(3 S, M)`` (rows ``3 s``: LoS state, ``3 s + 1``: shadowing in LoS, ``3 s + 2``: in
    NLoS, for site ``s``), ``site`` ``(K,)``."""

    kx: NDArray[np.float64]
    ky: NDArray[np.float64]
    phase: NDArray[np.float64]
    site: NDArray[np.int64]

    @classmethod
    def draw(cls, env: Environment, stations: tuple[Station, ...], link: Link) -> ShadowFields:
        site = sites(stations)
        n_sites = int(site.max()) + 1 if len(site) else 0
        sf_los, sf_nlos, los = decorrelation_m(env, link)
        parts = []
        for s in range(n_sites):  # each site its own stream: adding one keeps the others
            rng = np.random.default_rng([link.field_seed, FIELD_STREAM, s])
            parts.append(_field.draw_features(rng, np.array([los, sf_los, sf_nlos])))
        if not parts:
            empty = np.zeros((0, _field.FEATURES))
            return cls(empty, empty, empty, site)
        kx, ky, ph = (np.concatenate([p[i] for p in parts]) for i in range(3))
        return cls(kx, ky, ph, site)

    def _all(self, pos_enu_m: NDArray[np.float64], rows: NDArray[np.int64]) -> NDArray[np.float64]:
        """Fields ``rows`` at the points: ``(N, 3 S)``, zero in the other columns."""
        p = np.ascontiguousarray(pos_enu_m[:, :2])
        out = np.zeros((len(p), len(self.kx)))
        if len(rows):
            out[:, rows] = _field.evaluate_where(
                np.ascontiguousarray(p[:, 0]), np.ascontiguousarray(p[:, 1]),
                np.ascontiguousarray(self.kx[rows]), np.ascontiguousarray(self.ky[rows]),
                np.ascontiguousarray(self.phase[rows]), np.ones((len(p), len(rows)), np.bool_),
            )  # fmt: skip
        return out

    def where(
        self, pos_enu_m: NDArray[np.float64], which: int, mask: NDArray[np.bool_]
    ) -> NDArray[np.float64]:
        """Field ``which`` (0: LoS state, 1: shadowing in LoS, 2: in NLoS) of each station's
        site ``(N, K)`` at the points, where ``mask`` ``(N, K)`` holds for some station of the
        site (0 elsewhere; the values are those of :meth:`at`)."""
        need = (mask.astype(np.float64) @ self._members) > 0.0
        kx, ky, phase = self._kind[which]
        z = _field.evaluate_where(
            np.ascontiguousarray(pos_enu_m[:, 0]), np.ascontiguousarray(pos_enu_m[:, 1]),
            kx, ky, phase, need,
        )  # fmt: skip
        return z[:, self.site]

    @functools.cached_property
    def _members(self) -> NDArray[np.float64]:
        """``(K, S)`` 1 where station ``k`` is of site ``s``."""
        n_sites = len(self.kx) // 3
        return (self.site[:, None] == np.arange(n_sites)[None, :]).astype(np.float64)

    @functools.cached_property
    def _kind(self) -> list[tuple[NDArray[np.float64], ...]]:
        """Per field kind (0: LoS state, 1: shadowing in LoS, 2: in NLoS), the ``(S, M)``
        wave vectors and phases of every site's field of that kind (contiguous)."""
        rows = [3 * np.arange(len(self.kx) // 3) + which for which in range(3)]
        return [
            tuple(np.ascontiguousarray(a[r]) for a in (self.kx, self.ky, self.phase)) for r in rows
        ]

    def at(
        self, pos_enu_m: NDArray[np.float64], need: NDArray[np.bool_] | None = None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``(z_los, z_sf_los, z_sf_nlos)`` ``(N, K)`` at the points (each station its
        site's); ``need`` ``(K, 3)``: which of the three each station reads (``None``: all;
        the fields no station of a site needs are left at 0)."""
        wanted = np.zeros((len(self.kx) // 3, 3), dtype=np.bool_)
        if need is None:
            wanted[:] = True
        else:
            np.logical_or.at(wanted, self.site, need)
        z = self._all(pos_enu_m, np.flatnonzero(wanted.ravel()))
        return z[:, 3 * self.site], z[:, 3 * self.site + 1], z[:, 3 * self.site + 2]


#: The fields' stream: ``default_rng([field_seed, FIELD_STREAM, site])``.
FIELD_STREAM = 0x5F1E1D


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
            link=link,
        )
    env: Environment = "rma" if link.model == "3gpp-rma-av" else "uma"
    return Aerial3gpp(env, scenario.stations, link, link.model, link.min_snr_db)
