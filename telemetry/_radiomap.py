"""Hot kernels of the computed radio map (numba): ``p_up`` at cell centres from each station's
median quality in each line-of-sight state.

Both kernels take, per cell ``i`` and station ``j``, what :mod:`telemetry.radiomap` computes
from the link model: the median quality in LoS and in NLoS (the shadowing at 0), and the LoS
probability; ``site`` ``(K,)`` numbers the masts (the sectors of one mast share its LoS state
and its shadowing, so their medians differ only by their antenna gains).

:func:`any_server` is exact for the SNR (no interference): the link is up where *some*
station's quality reaches the threshold; one site's best sector is the one with the largest
median (they share the shadowing), and the sites' fields are independent, so
``p_up = 1 - prod_s (1 - p_s)`` with ``p_s = P_LoS Phi(m_LoS / sigma_LoS) + (1 - P_LoS)
Phi(m_NLoS / sigma_NLoS)``, ``m`` the best sector's median excess over the threshold (dB).

:func:`sinr_sampled` estimates the same probability for the SINR (interference at ``load``):
``M`` joint draws of every site's LoS state and shadowing (the same draws at every cell, so the
map is smooth), counting the draws where the best station's SINR reaches the threshold.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _phi(x):
    return 0.5 * (1.0 + math.erf(x / math.sqrt(2.0)))


@njit(cache=True)
def any_server(m_los, m_nlos, p_los, site, n_sites, sigma_los, sigma_nlos, shadowing):
    """``(N,)`` the probability that some station's quality reaches the threshold, from the
    median excesses ``m_los, m_nlos`` ``(N, K)`` (dB over the threshold) and the LoS
    probabilities ``p_los`` ``(N, K)``; ``sigma_*`` the shadow spreads (dB); without
    ``shadowing`` a state's link is up where its median excess is at least 0."""
    n, k = m_los.shape
    out = np.zeros(n)
    best_l = np.empty(n_sites)
    best_n = np.empty(n_sites)
    pl = np.empty(n_sites)
    for i in range(n):
        for s in range(n_sites):
            best_l[s] = -np.inf
            best_n[s] = -np.inf
            pl[s] = 0.0
        for j in range(k):
            s = site[j]
            best_l[s] = max(best_l[s], m_los[i, j])
            best_n[s] = max(best_n[s], m_nlos[i, j])
            pl[s] = p_los[i, j]
        down = 1.0
        for s in range(n_sites):
            if shadowing:
                a = _phi(best_l[s] / sigma_los)
                b = _phi(best_n[s] / sigma_nlos)
            else:
                a = 1.0 if best_l[s] >= 0.0 else 0.0
                b = 1.0 if best_n[s] >= 0.0 else 0.0
            down *= 1.0 - (pl[s] * a + (1.0 - pl[s]) * b)
        out[i] = min(max(1.0 - down, 0.0), 1.0)
    return out


@njit(cache=True)
def sinr_sampled(lin_los, lin_nlos, p_los, site, u, f_los, f_nlos, threshold, load):
    """``(N,)`` the fraction of the draws in which the best station's SINR reaches
    ``threshold`` (linear). ``lin_los, lin_nlos`` ``(N, K)``: each station's median SNR
    (linear) in each state; ``p_los`` ``(N, K)``; ``u`` ``(S, M)``: the LoS draws (a site is in
    LoS where ``u < P_LoS``); ``f_los, f_nlos`` ``(S, M)``: the shadowing factors
    ``10**(-sigma z / 10)`` of each draw. The best station's SINR is ``S_b / (1 + load
    (T - S_b))`` with ``T`` the sum of all SNRs (the SINR grows with the station's own SNR, so
    the best by SNR is the best by SINR). A site's sectors share its draw, so a draw needs
    only each site's sum and best median in its state (computed once a cell)."""
    n, k = lin_los.shape
    m = u.shape[1]
    ns = u.shape[0]
    out = np.zeros(n)
    sum_l = np.empty(ns)
    sum_n = np.empty(ns)
    top_l = np.empty(ns)
    top_n = np.empty(ns)
    pl = np.empty(ns)
    # each site's extreme shadowing factors over the draws: bounds that settle a cell at once
    lo_l = np.empty(ns)
    hi_l = np.empty(ns)
    lo_n = np.empty(ns)
    hi_n = np.empty(ns)
    for s in range(ns):
        lo_l[s] = f_los[s].min()
        hi_l[s] = f_los[s].max()
        lo_n[s] = f_nlos[s].min()
        hi_n[s] = f_nlos[s].max()
    for i in range(n):
        for s in range(ns):
            sum_l[s] = 0.0
            sum_n[s] = 0.0
            top_l[s] = 0.0
            top_n[s] = 0.0
        for j in range(k):
            s = site[j]
            sum_l[s] += lin_los[i, j]
            sum_n[s] += lin_nlos[i, j]
            top_l[s] = max(top_l[s], lin_los[i, j])
            top_n[s] = max(top_n[s], lin_nlos[i, j])
            pl[s] = p_los[i, j]
        # every draw's best lies in [best_lo, best_hi] and its total in [tot_lo, tot_hi] (a
        # site in the states it can be in): the best's SINR reaches the threshold in no
        # draw if best_hi < thr (1 + load (tot_lo - best_hi)), in every draw if best_lo >= thr
        # (1 + load (tot_hi - best_lo))
        best_lo = 0.0
        best_hi = 0.0
        tot_lo = 0.0
        tot_hi = 0.0
        for s in range(ns):
            a_lo = np.inf
            a_hi = 0.0
            t_lo = np.inf
            t_hi = 0.0
            if pl[s] > 0.0:
                a_lo = min(a_lo, top_l[s] * lo_l[s])
                a_hi = max(a_hi, top_l[s] * hi_l[s])
                t_lo = min(t_lo, sum_l[s] * lo_l[s])
                t_hi = max(t_hi, sum_l[s] * hi_l[s])
            if pl[s] < 1.0:
                a_lo = min(a_lo, top_n[s] * lo_n[s])
                a_hi = max(a_hi, top_n[s] * hi_n[s])
                t_lo = min(t_lo, sum_n[s] * lo_n[s])
                t_hi = max(t_hi, sum_n[s] * hi_n[s])
            best_lo = max(best_lo, a_lo)
            best_hi = max(best_hi, a_hi)
            tot_lo += t_lo
            tot_hi += t_hi
        if best_hi < threshold * (1.0 + load * max(tot_lo - best_hi, 0.0)):
            continue
        if best_lo >= threshold * (1.0 + load * (tot_hi - best_lo)):
            out[i] = 1.0
            continue
        count = 0
        for t in range(m):
            tot = 0.0
            best = 0.0
            for s in range(ns):
                if u[s, t] < pl[s]:
                    f = f_los[s, t]
                    tot += sum_l[s] * f
                    v = top_l[s] * f
                else:
                    f = f_nlos[s, t]
                    tot += sum_n[s] * f
                    v = top_n[s] * f
                if v > best:
                    best = v
            if best >= threshold * (1.0 + load * (tot - best)):
                count += 1
        out[i] = count / m
    return out


@njit(cache=True, inline="always")
def _path_losses(d3, a_l, b_l, a_n, b_n, floor):
    """``(pl_los, pl_nlos)`` (dB) at 3-D distance ``d3``: ``a log10(max(d_3D, 10)) + b``, the
    NLoS one at least the LoS one where ``floor`` (the coefficients as :func:`medians`
    takes them)."""
    ld = math.log10(max(d3, 10.0))
    pl_los = a_l * ld + b_l
    pl_nlos = a_n * ld + b_n
    if floor and pl_nlos < pl_los:
        pl_nlos = pl_los
    return pl_los, pl_nlos


@njit(cache=True, inline="always")
def _los_probability(d2, flat, d1, p1):
    """TR 36.777's LoS probability at 2-D distance ``d2`` (as :func:`medians` takes it)."""
    d = max(d2, 1e-9)
    if flat or d <= d1:
        return 1.0
    return min(max(d1 / d + math.exp(-d / p1) * (1.0 - d1 / d), 0.0), 1.0)


@njit(cache=True, inline="always")
def _mast_terms(dx, dy, dz, flat, d1, p1, a_l, b_l, a_n, b_n, floor, sector):
    """One antenna seen from a point ``(dx, dy, dz)`` away (m, point minus antenna):
    ``(m_los, m_nlos, p_los, el_deg, bearing_deg)``, the negated path losses, the LoS
    probability, and (where ``sector``, else 0) the elevation and bearing the pattern reads;
    the coefficients as :func:`medians` takes them."""
    d2 = math.hypot(dx, dy)
    pl_los, pl_nlos = _path_losses(math.sqrt(d2 * d2 + dz * dz), a_l, b_l, a_n, b_n, floor)
    p_los = _los_probability(d2, flat, d1, p1)
    el = 0.0
    be = 0.0
    if sector:
        deg = 180.0 / math.pi
        el = math.atan2(dz, d2) * deg
        be = math.atan2(dx, dy) * deg
    return -pl_los, -pl_nlos, p_los, el, be


@njit(cache=True, inline="always")
def _sector_gain(el, be, az_deg, tilt_deg):
    """The 3GPP element's gain (dBi) toward elevation ``el`` and bearing ``be`` (deg) of a
    sector at boresight ``az_deg`` and downtilt ``tilt_deg`` (TR 38.901 Table 7.3-1, as
    :func:`telemetry.channel.sector_gain_db`)."""
    phi = be - az_deg + 180.0
    phi = phi - 360.0 * math.floor(phi / 360.0) - 180.0
    ev = (el + tilt_deg) / 65.0
    a_v = min(12.0 * ev * ev, 30.0)
    eh = phi / 65.0
    a_h = min(12.0 * eh * eh, 30.0)
    return 8.0 - min(a_v + a_h, 30.0)


@njit(cache=True)
def medians(
    x, y, alt, masts, mast, az_deg, tilt_deg, base_db, sector, los_c, pl_c, out_los, out_nlos, out_p
):
    """Fill ``out_los, out_nlos, out_p`` ``(N, K)``: each station's median excess (dB) in LoS
    and NLoS and its LoS probability at the points ``(x, y)`` ``(N,)`` at height ``alt``.

    ``masts`` ``(A, 3)`` the distinct antenna positions, ``mast`` ``(K,)`` each station's;
    ``az_deg, tilt_deg, base_db`` ``(K,)``: boresight, downtilt and ``P_tx - N - threshold``
    (dB); ``sector``: apply the 3GPP element pattern (TR 38.901 Table 7.3-1, as
    :func:`telemetry.channel.sector_gain_db`). ``los_c = (flat, d1, p1)``: the TR 36.777 LoS
    probability at this height (1 where ``flat`` or ``d_2D <= d1``, else ``d1/d +
    exp(-d/p1)(1 - d1/d)``); ``pl_c = (a_los, b_los, a_nlos, b_nlos, floor)``: the path losses
    ``a log10(max(d_3D, 10)) + b``, the NLoS one at least the LoS one where ``floor``
    (RMa-AV), as :func:`telemetry.channel.path_loss_db`."""
    n = x.shape[0]
    k = mast.shape[0]
    na = masts.shape[0]
    flat, d1, p1 = los_c[0] > 0.5, los_c[1], los_c[2]
    a_l, b_l, a_n, b_n, floor = pl_c[0], pl_c[1], pl_c[2], pl_c[3], pl_c[4] > 0.5
    m_l = np.empty(na)
    m_n = np.empty(na)
    p_a = np.empty(na)
    el = np.empty(na)
    be = np.empty(na)
    for i in range(n):
        for a in range(na):
            m_l[a], m_n[a], p_a[a], el[a], be[a] = _mast_terms(
                x[i] - masts[a, 0], y[i] - masts[a, 1], alt - masts[a, 2],
                flat, d1, p1, a_l, b_l, a_n, b_n, floor, sector,
            )  # fmt: skip
        for j in range(k):
            a = mast[j]
            g = _sector_gain(el[a], be[a], az_deg[j], tilt_deg[j]) if sector else 0.0
            out_los[i, j] = base_db[j] + g + m_l[a]
            out_nlos[i, j] = base_db[j] + g + m_n[a]
            out_p[i, j] = p_a[a]


# the side neighbours first, then the corner ones
_NEIGHBOUR_DI = np.array([-1, 1, 0, 0, -1, -1, 1, 1], dtype=np.int64)
_NEIGHBOUR_DJ = np.array([0, 0, -1, 1, -1, 1, -1, 1], dtype=np.int64)


@njit(cache=True)
def label_regions(mask, diagonal=False):
    """``(labels, count)``: the connected regions of ``mask`` ``(ny, nx)`` numbered
    ``0 .. count - 1`` (``-1`` outside ``mask``), by a breadth-first flood fill. Cells join
    across their sides (4-connected), and across their corners too where ``diagonal``
    (8-connected)."""
    ny, nx = mask.shape
    labels = np.full((ny, nx), -1, dtype=np.int64)
    queue = np.empty(ny * nx, dtype=np.int64)
    count = 0
    for i0 in range(ny):
        for j0 in range(nx):
            if not mask[i0, j0] or labels[i0, j0] >= 0:
                continue
            labels[i0, j0] = count
            head = 0
            tail = 1
            queue[0] = i0 * nx + j0
            while head < tail:
                c = queue[head]
                head += 1
                i = c // nx
                j = c - i * nx
                for k in range(8 if diagonal else 4):
                    a = i + _NEIGHBOUR_DI[k]
                    b = j + _NEIGHBOUR_DJ[k]
                    if 0 <= a < ny and 0 <= b < nx and mask[a, b] and labels[a, b] < 0:
                        labels[a, b] = count
                        queue[tail] = a * nx + b
                        tail += 1
            count += 1
    return labels, count


@njit(cache=True)
def _edt_1d(f, d, v, z):
    """Felzenszwalb & Huttenlocher's lower envelope: ``d[q] = min_p (q - p)^2 + f[p]``."""
    n = f.shape[0]
    k = 0
    v[0] = 0
    z[0] = -np.inf
    z[1] = np.inf
    for q in range(1, n):
        if f[q] == np.inf:
            continue
        while True:
            p = v[k]
            s = -np.inf if f[p] == np.inf else (f[q] + q * q - f[p] - p * p) / (2.0 * (q - p))
            if s <= z[k] and k > 0:
                k -= 1
                continue
            if s <= z[k]:  # k == 0 and the first parabola is empty
                v[0] = q
                z[0] = -np.inf
                z[1] = np.inf
                break
            k += 1
            v[k] = q
            z[k] = s
            z[k + 1] = np.inf
            break
    k = 0
    for q in range(n):
        while z[k + 1] < q:
            k += 1
        p = v[k]
        d[q] = np.inf if f[p] == np.inf else (q - p) * (q - p) + f[p]


@njit(cache=True)
def distance_to(mask):
    """``(ny, nx)`` the exact Euclidean distance (in cells) from each cell's centre to the
    nearest cell of ``mask`` (0 on it; ``inf`` everywhere if ``mask`` is empty): two passes of
    the 1-D squared distance transform (Felzenszwalb & Huttenlocher 2012)."""
    ny, nx = mask.shape
    n = max(ny, nx)
    g = np.empty((ny, nx))
    f = np.empty(n)
    d = np.empty(n)
    v = np.empty(n, dtype=np.int64)
    z = np.empty(n + 1)
    for j in range(nx):
        for i in range(ny):
            f[i] = 0.0 if mask[i, j] else np.inf
        _edt_1d(f[:ny], d[:ny], v, z)
        for i in range(ny):
            g[i, j] = d[i]
    out = np.empty((ny, nx))
    for i in range(ny):
        for j in range(nx):
            f[j] = g[i, j]
        _edt_1d(f[:nx], d[:nx], v, z)
        for j in range(nx):
            out[i, j] = math.sqrt(d[j])
    return out


@njit(cache=True)
def free_space_up(xs, ys, alt, st, ref_db, az_deg, tilt_deg, sector, thr_db, r3_max):
    """``(len(ys), len(xs))`` 1.0 where some station's free-space SNR at the cell centre
    ``(xs[j], ys[i])`` at height ``alt`` reaches ``thr_db``, else 0.0: ``ref_db - 20
    log10(d_3D)``, plus the sector pattern relative to its peak where ``sector`` (as
    :mod:`telemetry.channel`'s free space; at most 0 dB, so a station farther than
    ``r3_max``, the 3-D range, is skipped unevaluated). ``st`` ``(C, 3)`` the stations'
    antennas, ``az_deg, tilt_deg`` ``(C,)``."""
    ny = ys.shape[0]
    nx = xs.shape[0]
    c = st.shape[0]
    deg = 180.0 / math.pi
    r2 = r3_max * r3_max
    out = np.zeros((ny, nx))
    for i in range(ny):
        for j in range(nx):
            for s in range(c):
                dx = xs[j] - st[s, 0]
                dy = ys[i] - st[s, 1]
                dz = alt - st[s, 2]
                h2 = dx * dx + dy * dy
                if h2 + dz * dz > r2:
                    continue
                d2 = math.sqrt(h2)
                q = ref_db - 20.0 * math.log10(math.sqrt(d2 * d2 + dz * dz))
                if sector:
                    el = math.atan2(dz, d2) * deg
                    phi = math.atan2(dx, dy) * deg - az_deg[s] + 180.0
                    phi = phi - 360.0 * math.floor(phi / 360.0) - 180.0
                    ev = (el + tilt_deg[s]) / 65.0
                    eh = phi / 65.0
                    q -= min(min(12.0 * ev * ev, 30.0) + min(12.0 * eh * eh, 30.0), 30.0)
                if q >= thr_db:
                    out[i, j] = 1.0
                    break
    return out


#: ``Phi(-8.3) = 5.2e-17``, under half of float64's spacing below 1.0 (``2^-53 = 1.1e-16``).
_NEGLIGIBLE_Z = 8.3


@njit(cache=True)
def _phi_up(m, sigma, shadowing):
    """One state's coverage probability at median excess ``m`` (dB)."""
    if shadowing:
        return _phi(m / sigma)
    return 1.0 if m >= 0.0 else 0.0


@njit(cache=True)
def site_bounds(gap, dz, base_max, los_c, pl_c, sigma_los, sigma_nlos, shadowing):
    """``(S,)`` an upper bound on each site's coverage probability anywhere in a tile whose
    nearest cell centre is ``gap`` ``(S,)`` metres (horizontally) from the site: its state
    probabilities ``Phi(m / sigma)`` at the tile's least 3-D distance (``dz`` ``(S,)`` the
    height difference), with ``base_max`` ``(S,)`` its sectors' best ``P_tx - N - threshold +
    G_max`` (dB; ``G_max`` the sector peak, 0 omni). The path loss grows with the distance in
    both states, and so does ``1 - P_LoS`` (TR 36.777's LoS probability falls with ``d_2D``):
    with ``P_LoS <= P_max`` (its value at ``gap``), ``P_LoS Phi_LoS + (1 - P_LoS) Phi_NLoS``
    is at most ``max(Phi_NLoS, P_max Phi_LoS + (1 - P_max) Phi_NLoS)`` of the bounds (``Phi_LoS``
    alone where the LoS probability is 1 at every distance, ``los_c[0]``)."""
    s_n = gap.shape[0]
    flat, d1, p1 = los_c[0] > 0.5, los_c[1], los_c[2]
    a_l, b_l, a_n, b_n, floor = pl_c[0], pl_c[1], pl_c[2], pl_c[3], pl_c[4] > 0.5
    out = np.empty(s_n)
    for s in range(s_n):
        d3 = math.sqrt(gap[s] * gap[s] + dz[s] * dz[s])
        pl_los, pl_nlos = _path_losses(d3, a_l, b_l, a_n, b_n, floor)
        a = _phi_up(base_max[s] - pl_los, sigma_los, shadowing)
        b = _phi_up(base_max[s] - pl_nlos, sigma_nlos, shadowing)
        p_max = _los_probability(gap[s], flat, d1, p1)
        out[s] = a if flat else max(b, p_max * a + (1.0 - p_max) * b)
    return out


@njit(cache=True)
def sites_up(
    xs, ys, alt, pos, az_deg, tilt_deg, base_db, sector, los_c, pl_c,
    start, order, sigma_los, sigma_nlos, shadowing, exit_down, base_max,
):  # fmt: skip
    """``(len(ys), len(xs))`` :func:`any_server`'s probability at the cell centres ``(xs[j],
    ys[i])`` at height ``alt``, computed site by site without the ``(N, K)`` medians: the
    stations ``start[s] .. start[s + 1] - 1`` are site ``s``'s (``pos`` ``(K, 3)`` their
    antennas, ``az_deg, tilt_deg, base_db`` ``(K,)`` as in :func:`medians`), taken in the
    order ``order`` (sites); the medians are :func:`medians`'s, the site's probability and
    the product :func:`any_server`'s. A cell stops once the sites so far leave it down with
    probability at most ``exit_down``: the rest can raise ``p_up`` by no more than that.
    With shadowing, a site whose best case (``base_max`` ``(S,)``: its best ``base_db`` plus
    the pattern's peak, at its nearest antenna) is under :data:`_NEGLIGIBLE_Z` spreads in both
    states is skipped unevaluated: its probability is under ``Phi(-8.3) = 5.2e-17``, so ``1 -
    p`` is 1.0 in float64 (to within one rounding) and the product moves by under 1e-16."""
    ny = ys.shape[0]
    nx = xs.shape[0]
    flat, d1, p1 = los_c[0] > 0.5, los_c[1], los_c[2]
    a_l, b_l, a_n, b_n, floor = pl_c[0], pl_c[1], pl_c[2], pl_c[3], pl_c[4] > 0.5
    out = np.empty((ny, nx))
    for i in range(ny):
        for j in range(nx):
            down = 1.0
            for o in range(order.shape[0]):
                s = order[o]
                if shadowing:
                    t0 = start[s]
                    dz0 = alt - pos[t0, 2]
                    near2 = (xs[j] - pos[t0, 0]) ** 2 + (ys[i] - pos[t0, 1]) ** 2 + dz0 * dz0
                    for t in range(t0 + 1, start[s + 1]):
                        dzt = alt - pos[t, 2]
                        near2 = min(
                            near2, (xs[j] - pos[t, 0]) ** 2 + (ys[i] - pos[t, 1]) ** 2 + dzt * dzt
                        )
                    pl_l, pl_n = _path_losses(math.sqrt(near2), a_l, b_l, a_n, b_n, floor)
                    top_l = base_max[s] - pl_l
                    top_n = base_max[s] - pl_n
                    if top_l < -_NEGLIGIBLE_Z * sigma_los and top_n < -_NEGLIGIBLE_Z * sigma_nlos:
                        continue
                best_l = -np.inf
                best_n = -np.inf
                pl = 0.0
                m_l = 0.0
                m_n = 0.0
                el = 0.0
                be = 0.0
                for t in range(start[s], start[s + 1]):
                    if t == start[s] or (
                        pos[t, 0] != pos[t - 1, 0]
                        or pos[t, 1] != pos[t - 1, 1]
                        or pos[t, 2] != pos[t - 1, 2]
                    ):
                        m_l, m_n, pl, el, be = _mast_terms(
                            xs[j] - pos[t, 0], ys[i] - pos[t, 1], alt - pos[t, 2],
                            flat, d1, p1, a_l, b_l, a_n, b_n, floor, sector,
                        )  # fmt: skip
                    g = _sector_gain(el, be, az_deg[t], tilt_deg[t]) if sector else 0.0
                    best_l = max(best_l, base_db[t] + g + m_l)
                    best_n = max(best_n, base_db[t] + g + m_n)
                a = _phi_up(best_l, sigma_los, shadowing)
                b = _phi_up(best_n, sigma_nlos, shadowing)
                down *= 1.0 - (pl * a + (1.0 - pl) * b)
                if down <= exit_down:
                    break
            out[i, j] = min(max(1.0 - down, 0.0), 1.0)
    return out
