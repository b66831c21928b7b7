"""Radio maps: ``p_up`` on a raster at the flight altitude, computed from the scenario's link
model or read from the file ``[plan] radio_map`` names.

:func:`radio_map_for` is the one entry point every stage uses: the planners' coverage (the
application hands the map to :func:`planning.api.plan`), the logs' grid under the track, and
``tether radiomap``. The record itself is :class:`scenarios.radiomap.RadioMap`.

What ``p_up`` is (``docs/problem.md``, "Radio maps"): at each cell centre, at the flight
altitude, the probability over the model's randomness there (each site's LoS state and its
shadowing: the ensemble of worlds ``[link] field_seed`` draws one of) that *some* station's
quality reaches the threshold. The quality is the SNR, or the SINR with ``[link] load > 0``
(every other station interfering at ``load`` of its power). The threshold is ``S_min`` for
``outage = "threshold"``; for ``outage = "modem"`` it is ``Qin = S_min + qin_margin_db`` by
default (``level="qin"``: a radio link failure ends only above ``Qin``, so a plan's outages end
where the map says the link is up) or ``Qout = S_min`` with ``level="qout"``.

- Sectors of one mast share its LoS state and shadowing (as the flown link does, TR 38.901
  section 7.5 step 4); distinct masts' fields are independent (each its own stream), so
  without interference ``p_up = 1 - prod_sites (1 - p_site)`` is exact (the kernel
  :func:`telemetry._radiomap.any_server`).
- With interference the probability is estimated from :data:`DEFAULT_SAMPLES` joint draws of
  every site's state (Latin hypercube, the same draws at every cell; a standard error of at most
  ``0.5 / sqrt(samples)``, about 0.014 at ``p = 0.95``).
- "Some station" is the best one at that point (any-server): the flown link is judged on
  every station's quality the same way, while the handover's hysteresis may keep a worse one
  serving for a while.
- The value is each point's own marginal, not the realised field of ``field_seed``: the map
  is what a planner can know before the flight (a measured map from a file is a realisation).
- ``free-space`` draws nothing: ``p_up`` is exactly 0 or 1 (the paper's disks).

Computed maps are cached in memory (per process, the last :data:`CACHE_SIZE`), keyed by the
SHA-256 of the link-relevant part of the scenario (area, ``[link]``, altitude, stations) with
the cell, level and samples; a file's map by its path, size and modification time. A cached
map is shared: its arrays are read-only.
"""

from __future__ import annotations

import hashlib
import math
import statistics
from collections import OrderedDict
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from scenarios import raster_files
from scenarios.coverage import max_range_m
from scenarios.model import Link, Scenario
from scenarios.radiomap import RadioMap
from telemetry import _radiomap
from telemetry.channel import (
    SECTOR_BEAMWIDTH_DEG,
    SECTOR_PEAK_DBI,
    Aerial3gpp,
    Environment,
    FreeSpace,
    LinkModel,
    LinkSample,
    Sampler,
    margin_intervals,
    model_for,
    noise_dbm,
    shadow_sigma_db,
    sites,
    station_positions,
)

#: Which threshold "up" means: ``auto`` is ``qin`` for the modem definition and ``qout``
#: (``S_min``) for the threshold definition.
Level = Literal["auto", "qout", "qin"]

#: The computed map's default cell (m) when ``[plan] radio_map_cell_m`` is 0 (see
#: :func:`default_cell_m`).
DEFAULT_CELL_M = 10.0
#: The automatic cell grows beyond :data:`DEFAULT_CELL_M` only to keep at most this many cells.
MAX_AUTO_CELLS = 4_000_000
#: The vertical attenuation (dB) that makes the hole above a downtilted sector
#: (:func:`hole_radius_m`).
HOLE_ATTENUATION_DB = 10.0
#: With sector antennas the automatic cell is at most the hole's radius over this.
HOLE_CELLS = 6.0
#: On UMa-AV the automatic cell is at most this (m).
UMA_MAX_CELL_M = 11.0
#: Joint draws per cell for the SINR (``[link] load > 0``).
DEFAULT_SAMPLES = 256
#: Cell centres evaluated per block (bounds the ``(N, K)`` temporaries).
BLOCK_POINTS = 32_768
#: Maps kept in the in-memory cache.
CACHE_SIZE = 8
#: The draws' stream: ``default_rng([field_seed, SAMPLE_STREAM])``.
SAMPLE_STREAM = 0x4AD10
#: Without interference, the map leaves out at each cell the stations whose contribution is
#: provably below ``NEGLECT_P / sites`` (:func:`reach_bound_m`), so it is within this of the
#: map over every station (exactly equal for free space and without shadowing).
NEGLECT_P = 1e-6
#: Side (cells) of the square tiles the culled map is computed in, each with the stations
#: that can reach it.
TILE_CELLS = 64
#: A cell of the culled 3GPP map stops adding sites once the ones so far leave its link down
#: with probability at most this (the rest can raise its ``p_up`` by no more).
EXIT_DOWN = 1e-12


def hole_radius_m(scenario: Scenario) -> float:
    """The radius (m) of the narrowest hole a sector antenna's pattern cuts in the coverage
    at the flight altitude: over every sector, ``|dz| cot(theta_10)``, ``dz`` the flight's
    height above the antenna and ``theta_10`` the elevation (on the flight's side) at which
    the element's vertical attenuation ``12 ((theta + tilt) / 65)^2`` (TR 38.901 Table
    7.3-1) reaches :data:`HOLE_ATTENUATION_DB`, clipped to 5-85 degrees; ``inf`` without
    sector antennas."""
    if scenario.link.antenna != "sector" or not scenario.stations:
        return math.inf
    edge = SECTOR_BEAMWIDTH_DEG * math.sqrt(HOLE_ATTENUATION_DB / 12.0)
    out = math.inf
    for st in scenario.stations:
        tilt = scenario.link.downtilt_deg if st.downtilt_deg is None else st.downtilt_deg
        dz = scenario.uav.altitude_m - st.height_m
        theta = min(max(edge - math.copysign(tilt, dz), 5.0), 85.0)
        out = min(out, abs(dz) / math.tan(math.radians(theta)))
    return out


def default_cell_m(scenario: Scenario) -> float:
    """The cell size (m) used when the scenario does not set one: ``[plan] radio_map_cell_m``,
    else :data:`DEFAULT_CELL_M` (halving it moves ``exact``'s length and smallest feasible
    limit by under 1% on the bundled 3GPP examples and seeded random maps:
    ``benchmarks/radiomap_cell.py``, ``docs/radio-maps.md``), coarsened only so that the map
    has at most :data:`MAX_AUTO_CELLS` cells, but never coarser than the channel allows
    (nor finer than :data:`DEFAULT_CELL_M` for it): with sector antennas :func:`hole_radius_m`
    over :data:`HOLE_CELLS` (a coarser cell does not resolve the holes above downtilted masts
    and the sector edges), on UMa-AV :data:`UMA_MAX_CELL_M` (its LoS probability and NLoS loss
    give its covered lobes sharp edges); free space and RMa-AV omni masts coarsen freely
    (``docs/radio-maps.md``, "The cell")."""
    if scenario.plan.radio_map_cell_m > 0.0:
        return scenario.plan.radio_map_cell_m
    area = scenario.area.width_m * scenario.area.height_m
    cell = max(DEFAULT_CELL_M, math.sqrt(area / MAX_AUTO_CELLS))
    cell = min(cell, hole_radius_m(scenario) / HOLE_CELLS)
    if scenario.link.model == "3gpp-uma-av":
        cell = min(cell, UMA_MAX_CELL_M)
    return max(DEFAULT_CELL_M, cell)


def threshold_db(link: Link, level: Level = "auto") -> float:
    """The quality (dB) at which the map counts the link up (see the module docstring)."""
    if level == "auto":
        level = "qin" if link.outage_definition == "modem" else "qout"
    return link.min_snr_db + (link.qin_margin_db if level == "qin" else 0.0)


def map_file(scenario: Scenario) -> Path | None:
    """The radio map file ``[plan] radio_map`` names (relative to the scenario file's
    folder), or ``None``."""
    name = scenario.plan.radio_map
    if not name:
        return None
    p = Path(name)
    if p.is_absolute():
        return p
    src = scenario.source
    in_memory = not src or src.startswith(("bundled:", "<"))
    return (Path.cwd() if in_memory else Path(src).parent) / p


_CACHE: OrderedDict[tuple[object, ...], RadioMap] = OrderedDict()


def _cached(key: tuple[object, ...], make: Callable[[], RadioMap]) -> RadioMap:
    hit = _CACHE.get(key)
    if hit is not None:
        _CACHE.move_to_end(key)
        return hit
    value = make()
    for a in (value.p_up, value.sinr_db):  # shared by every caller: nobody may write to it
        if a is not None:
            a.flags.writeable = False
    _CACHE[key] = value
    while len(_CACHE) > CACHE_SIZE:
        _CACHE.popitem(last=False)
    return value


def scenario_key(scenario: Scenario) -> str:
    """SHA-256 of what the computed map depends on (area, ``[link]``, altitude, stations)."""
    text = repr((scenario.area, scenario.link, scenario.uav.altitude_m, scenario.stations))
    return hashlib.sha256(text.encode()).hexdigest()


def radio_map_for(
    scenario: Scenario,
    cell_m: float | None = None,
    *,
    level: Level = "auto",
    samples: int = DEFAULT_SAMPLES,
    use_file: bool = True,
) -> RadioMap:
    """The scenario's radio map: the file ``[plan] radio_map`` names (when ``use_file``;
    ``cell_m`` then does not apply), else computed over the area at ``cell_m`` (``None``:
    :func:`default_cell_m`) by :func:`computed_map`."""
    path = map_file(scenario) if use_file else None
    thr = threshold_db(scenario.link, level)
    if path is not None:
        try:
            st = path.stat()
            stamp: tuple[object, ...] = (st.st_size, st.st_mtime_ns)
        except OSError:
            stamp = ()
        key: tuple[object, ...] = ("file", str(path), stamp, repr(scenario.area), thr)
        return _cached(
            key,
            lambda: raster_files.read_radio_map(
                path, scenario.area, thr, altitude_m=scenario.uav.altitude_m
            ),
        )
    cell = default_cell_m(scenario) if cell_m is None else float(cell_m)
    key = ("model", scenario_key(scenario), cell, thr, int(samples))
    return _cached(key, lambda: computed_map(scenario, cell, level=level, samples=samples))


@dataclass(frozen=True)
class _Medians:
    """Per cell and station of one block: the median quality's excess over the threshold
    (dB) in LoS and NLoS ``(N, K)``, the LoS probability ``(N, K)``."""

    m_los: NDArray[np.float64]
    m_nlos: NDArray[np.float64]
    p_los: NDArray[np.float64]


def kernel_constants(
    env: Environment, altitude_m: float, carrier_ghz: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(los_c, pl_c)`` of :func:`telemetry._radiomap.medians`: TR 36.777 Annex B's LoS
    probability and path loss at one UAV height (the formulas of :mod:`telemetry.channel`,
    heights clamped the same way; a test holds the two equal)."""
    lo_h, flat_h, a_p, b_p, p_floor, a_d, b_d = (
        (10.0, 40.0, 15021.0, -16053.0, 1000.0, 1350.8, -1602.0)
        if env == "rma"
        else (22.5, 100.0, 4300.0, -3800.0, -math.inf, 460.0, -700.0)
    )
    h = min(max(altitude_m, lo_h), 300.0)
    lh = math.log10(h)
    p1 = max(a_p * lh + b_p, p_floor)
    d1 = max(a_d * lh + b_d, 18.0)
    los_c = np.array([1.0 if h > flat_h else 0.0, d1, p1])
    fs = 20.0 * math.log10(40.0 * math.pi * carrier_ghz / 3.0)
    if env == "rma":
        pl_c = np.array([max(23.9 - 1.8 * lh, 20.0), fs, 35.0 - 5.3 * lh, -12.0 + fs, 1.0])
    else:
        pl_c = np.array(
            [22.0, 28.0 + 20.0 * math.log10(carrier_ghz), 46.0 - 7.0 * lh, -17.5 + fs, 0.0]
        )
    return los_c, pl_c


def _medians(model: Aerial3gpp, pos: NDArray[np.float64], thr_db: float) -> _Medians:
    link = model.link
    power = np.array(
        [link.tx_power_dbm if s.tx_power_dbm is None else s.tx_power_dbm for s in model.stations]
    )
    base = power - noise_dbm(link.bandwidth_mhz, link.noise_figure_db) - thr_db
    az = np.array([s.azimuth_deg for s in model.stations], dtype=np.float64)
    tilt = np.array(
        [link.downtilt_deg if s.downtilt_deg is None else s.downtilt_deg for s in model.stations],
        dtype=np.float64,
    )
    alt = float(pos[0, 2])
    masts, mast = np.unique(station_positions(model.stations), axis=0, return_inverse=True)
    mast = np.ascontiguousarray(mast.reshape(-1), dtype=np.int64)
    masts = np.ascontiguousarray(masts)
    los_c, pl_c = kernel_constants(model.env, alt, link.carrier_ghz)
    n, k = len(pos), len(model.stations)
    out = _Medians(np.empty((n, k)), np.empty((n, k)), np.empty((n, k)))
    _radiomap.medians(
        np.ascontiguousarray(pos[:, 0]), np.ascontiguousarray(pos[:, 1]), alt,
        masts, mast, az, tilt, base, link.antenna == "sector",
        los_c, pl_c, out.m_los, out.m_nlos, out.p_los,
    )  # fmt: skip
    return out


def _draws(
    model: Aerial3gpp, n_sites: int, samples: int, altitude_m: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``(u, f_los, f_nlos)`` ``(S, M)``: Latin-hypercube LoS draws and shadowing factors."""
    rng = np.random.default_rng([model.link.field_seed, SAMPLE_STREAM])
    nd = statistics.NormalDist()

    def lhs() -> NDArray[np.float64]:
        return (
            rng.permuted(np.tile(np.arange(samples), (n_sites, 1)), axis=1)
            + rng.random((n_sites, samples))
        ) / samples

    u = lhs()
    out = [u]
    for los in (True, False):
        z = np.vectorize(nd.inv_cdf)(np.clip(lhs(), 1e-12, 1.0 - 1e-12)) if n_sites else u
        sigma = float(shadow_sigma_db(model.env, los, np.array(altitude_m)))
        out.append(10.0 ** (-sigma * z / 10.0) if model.link.shadowing else np.ones_like(u))
    return out[0], out[1], out[2]


def computed_map(
    scenario: Scenario,
    cell_m: float,
    *,
    level: Level = "auto",
    samples: int = DEFAULT_SAMPLES,
    cull: bool = True,
) -> RadioMap:
    """The map from the link model over the scenario's area (uncached; see the module
    docstring for what ``p_up`` is). Free space: 1 where some station's quality reaches the
    threshold, else 0.

    Without interference (``[link] load = 0``) and with ``cull``, each tile of
    :data:`TILE_CELLS` cells is computed from only the stations whose
    :func:`reach_bound_m` reaches it: the result is within :data:`NEGLECT_P` of every
    station's map at every cell (equal to it for free space and without shadowing), in time
    proportional to the cells times the stations near each. With interference every station
    counts everywhere (the far ones' interference does not vanish): ``cells x sites x
    samples``."""
    if not (math.isfinite(cell_m) and cell_m > 0.0):
        raise ValueError(f"cell_m must be a positive number, got {cell_m!r}")
    nx = max(1, math.ceil(scenario.area.width_m / cell_m))
    ny = max(1, math.ceil(scenario.area.height_m / cell_m))
    thr = threshold_db(scenario.link, level)
    model = model_for(scenario)
    xs = (np.arange(nx) + 0.5) * cell_m
    ys = (np.arange(ny) + 0.5) * cell_m
    gx, gy = np.meshgrid(xs, ys)
    alt = scenario.uav.altitude_m
    pts = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, alt)])
    p = np.zeros(len(pts))
    load = scenario.link.load
    if scenario.stations and load == 0.0 and cull:
        if isinstance(model, Aerial3gpp):
            p = _culled_3gpp(model, xs, ys, alt, thr).ravel()
        else:
            assert isinstance(model, FreeSpace)
            p = _culled(model, xs, ys, alt, thr, reach_bound_m(model, thr, alt)).ravel()
    elif scenario.stations:
        site = sites(scenario.stations)
        n_sites = int(site.max()) + 1
        draws = None
        if isinstance(model, Aerial3gpp) and load > 0.0:
            draws = _draws(model, n_sites, samples, alt)
        for a in range(0, len(pts), BLOCK_POINTS):
            block = pts[a : a + BLOCK_POINTS]
            p[a : a + len(block)] = _block(model, block, thr, site, n_sites, load, draws)
    return RadioMap(
        0.0,
        0.0,
        float(cell_m),
        p.reshape(ny, nx),
        source=f"model:{scenario.link.model}:{scenario_key(scenario)[:16]}",
        altitude_m=alt,
    )


def reach_bound_m(
    model: FreeSpace | Aerial3gpp, thr_db: float, altitude_m: float
) -> NDArray[np.float64]:
    """``(K,)`` per station, a horizontal distance (m) beyond which its contribution to
    ``p_up`` (load 0) at ``altitude_m`` is negligible: exactly 0 for free space and without
    shadowing, at most ``NEGLECT_P / sites`` with shadowing; ``-1`` where that holds
    everywhere.

    Free space: the 3-D range ``10**((ref_snr_db - thr) / 20)`` (a sector's gain relative to
    its peak is at most 0). The 3GPP models: a station's per-state coverage is
    ``Phi(m / sigma)`` with ``m = P - N - thr + G - PL(d_3D)``, ``G <= 8`` dBi (sector peak;
    0 omni) and ``PL`` increasing in ``d_3D`` in both states (the NLoS one at least the LoS
    one in RMa-AV); so past the distance where ``PL = P - N - thr + G_max + z sigma`` in both
    states, with ``Phi(-z) = NEGLECT_P / sites`` (``z = 0`` without shadowing), it is at most
    that, whatever the LoS probability. The sites' contributions combine as ``1 - prod (1 -
    p_s)``, which moves by at most the sum of the neglected ``p_s``."""
    st = station_positions(model.stations)
    dz = altitude_m - st[:, 2]
    if isinstance(model, FreeSpace):
        d3 = np.full(len(st), max_range_m(model.ref_snr_db, thr_db))
        ld = np.log10(np.maximum(d3, 1e-300))
        floor_ld = -np.inf
    else:
        link = model.link
        n_sites = int(sites(model.stations).max()) + 1
        z = 0.0
        if link.shadowing:
            z = -statistics.NormalDist().inv_cdf(NEGLECT_P / n_sites)
        h = np.array(altitude_m)
        sig_l = float(shadow_sigma_db(model.env, True, h)) * z
        sig_n = float(shadow_sigma_db(model.env, False, h)) * z
        power = np.array(
            [
                link.tx_power_dbm if s.tx_power_dbm is None else s.tx_power_dbm
                for s in model.stations
            ],
        )
        gmax = SECTOR_PEAK_DBI if link.antenna == "sector" else 0.0
        base = power - noise_dbm(link.bandwidth_mhz, link.noise_figure_db) - thr_db + gmax
        _, pl_c = kernel_constants(model.env, altitude_m, link.carrier_ghz)
        a_l, b_l, a_n, b_n, floor = pl_c
        assert a_l > 0.0 and a_n > 0.0  # both path losses grow with distance
        ld_l = (base + sig_l - b_l) / a_l
        ld_n = (base + sig_n - b_n) / a_n
        if floor > 0.5:  # PL_NLoS = max(PL_LoS, the NLoS formula)
            ld_n = np.minimum(ld_n, (base + sig_n - b_l) / a_l)
        ld = np.maximum(ld_l, ld_n)
        floor_ld = 1.0  # the formulas take log10(max(d_3D, 10 m))
    d3 = 10.0 ** np.minimum(ld, 12.0)
    out = np.sqrt(np.maximum(d3 * d3 - dz * dz, 0.0)) * (1.0 + 1e-9) + 1e-6
    return np.where((ld <= floor_ld) | (d3 <= np.abs(dz)), -1.0, out)


def _culled(
    model: FreeSpace,
    xs: NDArray[np.float64],
    ys: NDArray[np.float64],
    alt: float,
    thr: float,
    reach: NDArray[np.float64],
) -> NDArray[np.float64]:
    """``(ny, nx)`` the free-space map at the cell centres ``xs, ys`` tile by tile, each tile
    from the stations whose ``reach`` (m, horizontal) comes within it."""
    st3 = station_positions(model.stations)
    st = st3[:, :2]
    stations = model.stations
    p = np.zeros((len(ys), len(xs)))
    az = np.array([s.azimuth_deg for s in stations], dtype=np.float64)
    tilt = np.array(
        [model.downtilt_deg if s.downtilt_deg is None else s.downtilt_deg for s in stations],
        dtype=np.float64,
    )
    r3 = max_range_m(model.ref_snr_db, thr) * (1.0 + 1e-9)
    for rows, cols, gap in _tiles(xs, ys, st):
        near = np.flatnonzero(gap <= reach)
        if not len(near):
            continue
        p[rows, cols] = _radiomap.free_space_up(
            xs[cols], ys[rows], alt, np.ascontiguousarray(st3[near]),
            model.ref_snr_db, az[near], tilt[near], model.sector, thr, r3,
        )  # fmt: skip
    return p


def _tiles(
    xs: NDArray[np.float64], ys: NDArray[np.float64], xy_m: NDArray[np.float64]
) -> Iterator[tuple[slice, slice, NDArray[np.float64]]]:
    """The :data:`TILE_CELLS`-square tiles of the cell centres ``xs, ys``: ``(rows, cols,
    gap_m)``, ``gap_m`` ``(P,)`` the horizontal distance from each point of ``xy_m``
    ``(P, 2)`` to the tile's nearest cell centre."""
    t = TILE_CELLS
    for r0 in range(0, len(ys), t):
        r1 = min(r0 + t, len(ys))
        gap_y = np.maximum(np.maximum(ys[r0] - xy_m[:, 1], xy_m[:, 1] - ys[r1 - 1]), 0.0)
        for c0 in range(0, len(xs), t):
            c1 = min(c0 + t, len(xs))
            gap_x = np.maximum(np.maximum(xs[c0] - xy_m[:, 0], xy_m[:, 0] - xs[c1 - 1]), 0.0)
            yield slice(r0, r1), slice(c0, c1), np.hypot(gap_x, gap_y)


@dataclass(frozen=True)
class SiteTable:
    """A 3GPP model's stations grouped by site for :func:`telemetry._radiomap.sites_up`:
    ``start`` ``(S + 1,)`` (site ``s``'s stations are rows ``start[s] .. start[s + 1] - 1``),
    per station ``pos_m`` ``(K, 3)``, ``az_deg``, ``tilt_deg``, ``base_db`` ``(K,)``
    (``P_tx - N - threshold``); per site ``xy_m`` ``(S, 2)``, ``dz_m`` ``(S,)`` (the least
    height difference to the flight altitude) and ``base_max_db`` ``(S,)`` (its best
    ``base_db`` plus the pattern's peak gain); the kernels' constants."""

    start: NDArray[np.int64]
    pos_m: NDArray[np.float64]
    az_deg: NDArray[np.float64]
    tilt_deg: NDArray[np.float64]
    base_db: NDArray[np.float64]
    xy_m: NDArray[np.float64]
    dz_m: NDArray[np.float64]
    base_max_db: NDArray[np.float64]
    sector: bool
    los_c: NDArray[np.float64]
    pl_c: NDArray[np.float64]
    sigma_los_db: float
    sigma_nlos_db: float
    shadowing: bool

    def bounds(self, gap_m: NDArray[np.float64]) -> NDArray[np.float64]:
        """``(S,)`` :func:`telemetry._radiomap.site_bounds` at horizontal distances ``gap_m``
        ``(S,)`` from each site."""
        return np.asarray(
            _radiomap.site_bounds(
                np.ascontiguousarray(gap_m, dtype=np.float64), self.dz_m, self.base_max_db,
                self.los_c, self.pl_c, self.sigma_los_db, self.sigma_nlos_db, self.shadowing,
            )
        )  # fmt: skip


def sites_of(model: Aerial3gpp, altitude_m: float, thr_db: float) -> SiteTable:
    """``model``'s :class:`SiteTable` at ``altitude_m`` against the threshold ``thr_db``."""
    link = model.link
    stations = model.stations
    site = sites(stations)
    by_site = np.argsort(site, kind="stable")
    n_sites = int(site.max()) + 1
    start = np.searchsorted(site[by_site], np.arange(n_sites + 1)).astype(np.int64)
    pos = np.ascontiguousarray(station_positions(stations)[by_site])
    power = np.array(
        [link.tx_power_dbm if s.tx_power_dbm is None else s.tx_power_dbm for s in stations]
    )[by_site]
    base = power - noise_dbm(link.bandwidth_mhz, link.noise_figure_db) - thr_db
    tilts = [link.downtilt_deg if s.downtilt_deg is None else s.downtilt_deg for s in stations]
    first = start[:-1]
    gmax = SECTOR_PEAK_DBI if link.antenna == "sector" else 0.0
    los_c, pl_c = kernel_constants(model.env, altitude_m, link.carrier_ghz)
    h = np.array(altitude_m)
    return SiteTable(
        start=start,
        pos_m=pos,
        az_deg=np.array([stations[i].azimuth_deg for i in by_site], dtype=np.float64),
        tilt_deg=np.array([tilts[i] for i in by_site], dtype=np.float64),
        base_db=base,
        xy_m=np.ascontiguousarray(pos[first, :2]),
        dz_m=np.minimum.reduceat(np.abs(altitude_m - pos[:, 2]), first),
        base_max_db=np.maximum.reduceat(base, first) + gmax,
        sector=link.antenna == "sector",
        los_c=los_c,
        pl_c=pl_c,
        sigma_los_db=float(shadow_sigma_db(model.env, True, h)),
        sigma_nlos_db=float(shadow_sigma_db(model.env, False, h)),
        shadowing=bool(link.shadowing),
    )


def _culled_3gpp(
    model: Aerial3gpp,
    xs: NDArray[np.float64],
    ys: NDArray[np.float64],
    alt: float,
    thr: float,
) -> NDArray[np.float64]:
    """``(ny, nx)`` the load-0 map of a 3GPP model at the cell centres ``xs, ys``, tile by
    tile: each tile from the sites left once the ones whose bounds
    (:func:`telemetry._radiomap.site_bounds`, at the tile's nearest cell) sum to at most
    :data:`NEGLECT_P` are left out (the smallest bounds first), the rest taken largest bound
    first so that a cell stops at :data:`EXIT_DOWN` (:func:`telemetry._radiomap.sites_up`).
    The map moves by at most the sum of the left-out sites' probabilities, and by at most
    the down probability where a cell stops, so it is within :data:`NEGLECT_P` of the map
    over every station at every cell (and equal to it without shadowing, where a left-out
    site's bound is 0)."""
    st = sites_of(model, alt, thr)
    p = np.zeros((len(ys), len(xs)))
    for rows, cols, gap in _tiles(xs, ys, st.xy_m):
        u = st.bounds(gap)
        rank = np.argsort(u, kind="stable")
        left_out = int(np.searchsorted(np.cumsum(u[rank]), NEGLECT_P, side="right"))
        keep = np.ascontiguousarray(rank[left_out:][::-1], dtype=np.int64)
        if not len(keep):
            continue
        p[rows, cols] = _radiomap.sites_up(
            xs[cols], ys[rows], alt, st.pos_m, st.az_deg, st.tilt_deg, st.base_db,
            st.sector, st.los_c, st.pl_c, st.start, keep, st.sigma_los_db,
            st.sigma_nlos_db, st.shadowing, EXIT_DOWN, st.base_max_db,
        )  # fmt: skip
    return p


def _block(
    model: object,
    pos: NDArray[np.float64],
    thr: float,
    site: NDArray[np.int64],
    n_sites: int,
    load: float,
    draws: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None,
) -> NDArray[np.float64]:
    if isinstance(model, FreeSpace):
        q = model.sampler(np.random.default_rng(0))(pos).quality_db
        return (q.max(axis=1) >= thr).astype(np.float64)
    assert isinstance(model, Aerial3gpp)
    med = _medians(model, pos, thr)
    alt = np.array(pos[0, 2])
    if draws is None:
        return np.asarray(
            _radiomap.any_server(
                med.m_los, med.m_nlos, med.p_los, site, n_sites,
                float(shadow_sigma_db(model.env, True, alt)),
                float(shadow_sigma_db(model.env, False, alt)),
                bool(model.link.shadowing),
            )
        )  # fmt: skip
    u, f_los, f_nlos = draws
    return np.asarray(
        _radiomap.sinr_sampled(
            np.ascontiguousarray(10.0 ** (med.m_los / 10.0)),
            np.ascontiguousarray(10.0 ** (med.m_nlos / 10.0)),
            med.p_los, site, u, f_los, f_nlos, 1.0, load * 10.0 ** (thr / 10.0),
        )
    )  # fmt: skip


@dataclass(frozen=True)
class Gap:
    """One uncovered region of a map: 4-connected cells with ``p_up < q``. ``area_m2``;
    ``bbox_m`` ``(x0, y0, x1, y1)`` its bounding box; ``cells`` its cell count; ``depth_m``
    the largest distance from one of its cells to the nearest covered cell (centre to centre;
    ``inf`` on a map with nothing covered): a path through that cell is out of coverage for at
    least ``2 depth_m`` around it."""

    area_m2: float
    bbox_m: tuple[float, float, float, float]
    cells: int
    depth_m: float


@dataclass(frozen=True)
class CoverageStats:
    """A map's coverage at confidence ``q``: ``covered_fraction`` of its cells; ``gaps`` the
    largest uncovered regions, largest first (at most the number asked), of ``gap_count``;
    ``island_count`` the covered regions (8-connected: covered cells are closed, so two that
    touch at a corner join there, as the planners join them); along the straight line from the
    start to the finish (sampled at a quarter cell), ``line_m`` its length,
    ``line_uncovered_m`` the uncovered total and ``line_longest_gap_m`` the longest
    uncovered stretch."""

    q: float
    covered_fraction: float
    gap_count: int
    island_count: int
    gaps: tuple[Gap, ...]
    line_m: float
    line_uncovered_m: float
    line_longest_gap_m: float


def coverage_stats(
    rmap: RadioMap,
    q: float,
    start_m: tuple[float, float],
    finish_m: tuple[float, float],
    largest: int = 3,
) -> CoverageStats:
    """The coverage statistics of ``rmap`` at confidence ``q`` (see :class:`CoverageStats`)."""
    covered = rmap.covered(q)
    labels, count = _radiomap.label_regions(np.ascontiguousarray(~covered), False)
    islands = int(_radiomap.label_regions(np.ascontiguousarray(covered), True)[1])
    gaps: list[Gap] = []
    if count:
        depth = _radiomap.distance_to(np.ascontiguousarray(covered)) * rmap.cell_m
        sizes = np.bincount(labels[labels >= 0], minlength=count)
        for lab in np.argsort(-sizes, kind="stable")[:largest]:
            rows, cols = np.nonzero(labels == lab)
            c = rmap.cell_m
            bbox = (
                rmap.x0_m + float(cols.min()) * c,
                rmap.y0_m + float(rows.min()) * c,
                rmap.x0_m + float(cols.max() + 1) * c,
                rmap.y0_m + float(rows.max() + 1) * c,
            )
            deep = float(depth[rows, cols].max())
            gaps.append(Gap(float(sizes[lab]) * c * c, bbox, int(sizes[lab]), deep))
    a, b = np.asarray(start_m, dtype=np.float64), np.asarray(finish_m, dtype=np.float64)
    length = float(np.hypot(*(b - a)))
    n = max(2, math.ceil(length / (0.25 * rmap.cell_m)) + 1)
    s = np.linspace(0.0, 1.0, n)
    ok = rmap.p_at(a[None, :] + s[:, None] * (b - a)[None, :]) >= q
    step = length / (n - 1)
    # a sample stands for the stretch of one step around it (half a step at the ends)
    weight = np.full(n, step)
    weight[[0, -1]] = 0.5 * step
    longest, run = 0.0, 0.0
    for up, w in zip(ok, weight, strict=True):
        run = 0.0 if up else run + w
        longest = max(longest, run)
    return CoverageStats(
        q=float(q),
        covered_fraction=float(covered.mean()),
        gap_count=int(count),
        island_count=islands,
        gaps=tuple(gaps),
        line_m=length,
        line_uncovered_m=float(weight[~ok].sum()),
        line_longest_gap_m=longest,
    )


#: Most cells of the map a run's logs carry (the viewers' layer: about 1 MB of float32).
LOG_MAX_CELLS = 250_000


def coarsened(rmap: RadioMap, max_cells: int) -> RadioMap:
    """``rmap`` itself if it has at most ``max_cells`` cells, else every ``k``-th cell of it
    in both directions (``k`` the smallest odd factor that fits, so each kept cell's centre
    is its coarse cell's centre)."""
    ny, nx = rmap.shape
    if ny * nx <= max_cells:
        return rmap
    k = math.ceil(math.sqrt(ny * nx / max_cells))
    k += 1 - k % 2
    h = k // 2

    def pick(a: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.ascontiguousarray(a[h::k, h::k][: ny // k, : nx // k])

    return RadioMap(
        rmap.x0_m,
        rmap.y0_m,
        rmap.cell_m * k,
        pick(rmap.p_up),
        sinr_db=None if rmap.sinr_db is None else pick(rmap.sinr_db),
        source=rmap.source,
        altitude_m=rmap.altitude_m,
    )


def log_map(scenario: Scenario, rmap: RadioMap | None = None) -> RadioMap:
    """The map a run's logs show: ``rmap`` (the one planned on) or :func:`radio_map_for`'s,
    computed no finer than :data:`LOG_MAX_CELLS` cells over the area, and
    :func:`coarsened` to at most that many."""
    if rmap is None:
        area = scenario.area.width_m * scenario.area.height_m
        cell = max(default_cell_m(scenario), math.sqrt(area / LOG_MAX_CELLS))
        rmap = radio_map_for(scenario, cell)
    return coarsened(rmap, LOG_MAX_CELLS)


#: The quality (dB) the flown link reads off a SINR map where the map has none (off the raster,
#: or a NaN cell): far below any threshold, finite so that margins interpolate.
NO_MAP_SINR_DB = -300.0


def sinr_at(rmap: RadioMap, xy_m: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(N,)`` the map's ``sinr_db`` at the points ``xy_m`` ``(N, 2)``: bilinear between the
    four cell centres around each point (the edge cells' values held out to the raster's
    edge), the nearest cell's value where one of the four has no data (NaN);
    :data:`NO_MAP_SINR_DB` off the raster and on a no-data cell."""
    if rmap.sinr_db is None:
        raise ValueError("the radio map holds no sinr_db")
    pts = np.asarray(xy_m, dtype=np.float64).reshape(-1, 2)
    v = rmap.sinr_db
    ny, nx = rmap.shape
    fx = np.clip((pts[:, 0] - rmap.x0_m) / rmap.cell_m - 0.5, 0.0, nx - 1.0)
    fy = np.clip((pts[:, 1] - rmap.y0_m) / rmap.cell_m - 0.5, 0.0, ny - 1.0)
    j0 = np.minimum(np.floor(fx).astype(np.int64), max(nx - 2, 0))
    i0 = np.minimum(np.floor(fy).astype(np.int64), max(ny - 2, 0))
    j1 = np.minimum(j0 + 1, nx - 1)
    i1 = np.minimum(i0 + 1, ny - 1)
    wx = fx - j0
    wy = fy - i0
    bil = (1.0 - wy) * ((1.0 - wx) * v[i0, j0] + wx * v[i0, j1]) + wy * (
        (1.0 - wx) * v[i1, j0] + wx * v[i1, j1]
    )
    rows, cols = rmap.cell_of(pts)
    out = np.where(np.isnan(bil), v[rows, cols], bil)
    out = np.where(rmap.inside(pts) & ~np.isnan(out), out, NO_MAP_SINR_DB)
    return np.asarray(out, dtype=np.float64)


@dataclass(frozen=True)
class MapSinr:
    """A link model whose quality is a radio map's SINR (``docs/radio-maps.md``): the flown
    link of a scenario whose ``[plan] radio_map`` file gives ``sinr_db``.

    ``model`` (the scenario's own model) still gives each station's SNR, line-of-sight state
    and RSRP, so who serves and when it hands over stay the model's; the quality the link is
    judged on is the map's, :func:`sinr_at` at each sample, given to the station strongest
    there and to every other station lowered by its SNR deficit to that one (``q_j =
    sinr_map - (max_i SNR_i - SNR_j)``), so the best quality is exactly the map's. Coverage
    crossings are located by interpolating the margin linearly between samples."""

    model: LinkModel
    rmap: RadioMap

    @property
    def name(self) -> str:
        return f"{self.model.name}+map-sinr"

    @property
    def min_snr_db(self) -> float:
        return self.model.min_snr_db

    def sampler(self, rng: np.random.Generator) -> Sampler:
        inner = self.model.sampler(rng)

        def at(pos_enu_m: NDArray[np.float64]) -> LinkSample:
            s = inner(pos_enu_m)
            snr = np.asarray(s.snr_db, dtype=np.float64).reshape(len(pos_enu_m), -1)
            sinr = sinr_at(self.rmap, pos_enu_m[:, :2])
            q = sinr[:, None] - (snr.max(axis=1, keepdims=True) - snr)
            return LinkSample(snr, s.los, q, s.rsrp_dbm)

        return at

    def cover(
        self, pos_enu_m: NDArray[np.float64], snr_db: NDArray[np.float64], first: int = 0
    ) -> NDArray[np.float64]:
        return margin_intervals(snr_db, self.min_snr_db, first)


def flown_model(scenario: Scenario) -> LinkModel:
    """The model the flight's link is measured with: the scenario's own
    (:func:`telemetry.channel.model_for`), or :class:`MapSinr` over it when ``[plan]
    radio_map`` names a file that gives ``sinr_db`` (and the scenario has stations)."""
    model = model_for(scenario)
    if map_file(scenario) is None or not scenario.stations:
        return model
    rmap = radio_map_for(scenario)
    return model if rmap.sinr_db is None else MapSinr(model, rmap)
