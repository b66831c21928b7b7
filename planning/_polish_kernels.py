"""Stage 2 of ``exact`` without ``tau_min`` as one numba kernel (no Python per round).

:func:`tube_polish` is :func:`planning.polish.tube_pass` after its tube's nodes are chosen:
the search over the tube, the string pulling (:func:`planning.polish.pulled`) and the polish
rounds (:func:`planning.polish.polish`), each round's corridor built point for point as the
Python rounds build it (the same order, the same arithmetic) and searched with the same
kernel (:func:`planning._searches.shortest_path`, every call with the argument types of
the stage-1 search's, integers as ``int64`` and never literals, so that no other
specialisation of it is compiled), so every decision and every coordinate is bit for bit
that of the Python code (``tests/planning/test_polish_kernel.py`` compares
the two). The constants are :mod:`planning.polish`'s, passed in by the caller.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planning._kernels import near_polyline
from planning._searches import shortest_path
from planning._wind import leg_scale
from planning.exact_graph import AREA_TOL_M


@njit(cache=True, inline="always")
def _inside(x, y, w, h):
    """:func:`planning.exact_graph.inside` of one point."""
    return (x >= -AREA_TOL_M) & (x <= w + AREA_TOL_M) & (y >= -AREA_TOL_M) & (y <= h + AREA_TOL_M)


@njit(cache=True)
def tube_arrays(nx, ny, nca, nta, ncb, ntb, vx, vy, use, cx, cy, r, w, h, fine, stride, tube_m):
    """:func:`planning.polish.tube_nodes` as arrays: the nodes ``(nx, ny, nca, nta, ncb,
    ntb)`` (shape ``(N,)`` each) within ``tube_m`` of the path ``(vx, vy)`` (the first two
    always), then the samples of ``fine`` per circle within it on the circles ``use`` (a
    mask ``(K,)``, the usable disks), tested first every ``stride``-th; the same points in
    the same order, from the same arithmetic. Returns ``(x, y, ca, ta, cb, tb)``."""
    t = 2.0 * math.pi * np.arange(fine) / fine
    keep = near_polyline(nx, ny, vx, vy, np.full(nx.shape[0], tube_m))
    keep[:2] = True
    near_c_disk = near_polyline(cx, cy, vx, vy, r + tube_m)
    nk = 0
    for k in range(cx.shape[0]):
        if use[k] and near_c_disk[k]:
            nk += 1
    ks = np.empty(nk, dtype=np.int64)
    q = 0
    for k in range(cx.shape[0]):
        if use[k] and near_c_disk[k]:
            ks[q] = k
            q += 1
    if fine % stride != 0:
        stride = 1
    nc = (fine + stride - 1) // stride
    qx = np.empty(nk * nc)
    qy = np.empty(nk * nc)
    slack = np.empty(nk * nc)
    for a in range(nk):
        k = ks[a]
        sl = tube_m + r[k] * math.pi * stride / fine
        for b in range(nc):
            tc = t[b * stride]
            qx[a * nc + b] = cx[k] + r[k] * math.cos(tc)
            qy[a * nc + b] = cy[k] + r[k] * math.sin(tc)
            slack[a * nc + b] = sl
    near_c = near_polyline(qx, qy, vx, vy, slack)
    # fine sample j's nearest coarse sample is round(j / stride), cyclically
    cand = 0
    for a in range(nk):
        for j in range(fine):
            if near_c[a * nc + ((j + stride // 2) // stride) % nc]:
                cand += 1
    px = np.empty(cand)
    py = np.empty(cand)
    pk = np.empty(cand, dtype=np.int64)
    pt = np.empty(cand)
    q = 0
    for a in range(nk):
        k = ks[a]
        for j in range(fine):
            if near_c[a * nc + ((j + stride // 2) // stride) % nc]:
                px[q] = cx[k] + r[k] * math.cos(t[j])
                py[q] = cy[k] + r[k] * math.sin(t[j])
                pk[q] = k
                pt[q] = t[j]
                q += 1
    near_p = near_polyline(px, py, vx, vy, np.full(cand, tube_m))
    n0 = 0
    for i in range(nx.shape[0]):
        n0 += keep[i]
    n1 = 0
    for i in range(cand):
        n1 += near_p[i] and _inside(px[i], py[i], w, h)
    x = np.empty(n0 + n1)
    y = np.empty(n0 + n1)
    ca = np.empty(n0 + n1, dtype=np.int64)
    ta = np.empty(n0 + n1)
    cb = np.full(n0 + n1, -1, dtype=np.int64)
    tb = np.zeros(n0 + n1)
    q = 0
    for i in range(nx.shape[0]):
        if keep[i]:
            x[q] = nx[i]
            y[q] = ny[i]
            ca[q] = nca[i]
            ta[q] = nta[i]
            cb[q] = ncb[i]
            tb[q] = ntb[i]
            q += 1
    for i in range(cand):
        if near_p[i] and _inside(px[i], py[i], w, h):
            x[q] = px[i]
            y[q] = py[i]
            ca[q] = pk[i]
            ta[q] = pt[i]
            q += 1
    return x, y, ca, ta, cb, tb


@njit(cache=True)
def slide_rows(ca, ta, cb, tb):
    """The slide rows of a path's bends (:func:`planning.polish.polish`): for each bend in
    order its row on circle ``ca`` (when ``>= 0``) then on ``cb``: ``(s_bend, s_circ,
    s_ang)`` (shapes ``(S,)``). ``ca, ta, cb, tb``: shape ``(N,)``, the bends' nodes'."""
    n = ca.shape[0]
    s = 0
    for i in range(n):
        s += (ca[i] >= 0) + (cb[i] >= 0)
    s_bend = np.empty(s, dtype=np.int64)
    s_circ = np.empty(s, dtype=np.int64)
    s_ang = np.empty(s)
    q = 0
    for i in range(n):
        if ca[i] >= 0:
            s_bend[q] = i
            s_circ[q] = ca[i]
            s_ang[q] = ta[i]
            q += 1
        if cb[i] >= 0:
            s_bend[q] = i
            s_circ[q] = cb[i]
            s_ang[q] = tb[i]
            q += 1
    return s_bend, s_circ, s_ang


@njit(cache=True)
def polish_rounds(
    bx,
    by,
    s_bend,
    s_circ,
    s_ang,
    window0,
    cx,
    cy,
    r,
    w,
    h,
    index,
    d_max,
    gp,
    side,
    coarse_rounds,
    fine_shrink,
    tol,
    gain,
    max_rounds,
    stale_rounds,
):
    """:func:`planning.polish.polish` without ``tau_min``: the bends ``bx, by`` (shape
    ``(N,)``, the start and finish included) and their slide rows (:func:`slide_rows`), every
    window ``window0`` (rad) at first. Returns ``(bx, by, rounds)``, the best path found."""
    m = side
    ks = np.empty(2 * m)
    q = 0
    for k in range(-m, m + 1):
        if k != 0:
            ks[q] = k
            q += 1
    kq = ks / m
    s_win = np.full(s_bend.shape[0], window0)
    best_len = np.inf
    best_x = bx
    best_y = by
    stale = 0
    rounds = 0
    for rounds in range(1, max_rounds + 1):
        fine = rounds > coarse_rounds
        shrink = fine_shrink if fine else 2.0
        nb = bx.shape[0]
        ns = s_bend.shape[0]
        # the corridor, in the order of its layers: each copy's own point, then the samples
        # of each of its bend's slide rows (in row order), in the order of the offsets
        cap = 2 * nb - 2 + 2 * ns * 2 * m
        xs = np.empty(cap)
        ys = np.empty(cap)
        lay = np.empty(cap, dtype=np.int64)
        src_row = np.empty(cap, dtype=np.int64)
        src_k = np.empty(cap, dtype=np.int64)
        src_bend = np.empty(cap, dtype=np.int64)
        src_ang = np.empty(cap)
        n = 0
        j0 = 0  # the first slide row of the bend of the layer
        for lv in range(2 * nb - 2):
            b = 0 if lv == 0 else (nb - 1 if lv == 2 * nb - 3 else (lv + 1) // 2)
            xs[n] = bx[b]
            ys[n] = by[b]
            lay[n] = lv
            src_row[n] = -1
            src_k[n] = 0
            src_bend[n] = b
            src_ang[n] = 0.0
            n += 1
            if b == 0 or b == nb - 1:
                continue
            while j0 < ns and s_bend[j0] < b:
                j0 += 1
            j = j0
            while j < ns and s_bend[j] == b:
                c = s_circ[j]
                for k in range(2 * m):
                    a = s_ang[j] + s_win[j] * kq[k]
                    x = cx[c] + r[c] * math.cos(a)
                    y = cy[c] + r[c] * math.sin(a)
                    if _inside(x, y, w, h):
                        xs[n] = x
                        ys[n] = y
                        lay[n] = lv
                        src_row[n] = j
                        src_k[n] = k
                        src_bend[n] = b
                        src_ang[n] = a
                        n += 1
                j += 1
        p, length, _, _ = shortest_path(
            xs[:n],
            ys[:n],
            lay[:n],
            np.int64(1 if fine else 3),
            np.int64(0),
            np.int64(n - 1),
            index,
            np.inf,
            d_max,
            np.inf,
            gp,
        )
        if p.shape[0] == 0:
            break
        # both copies of a bend at one point: one bend (the first copy's)
        nq = 1
        for i in range(1, p.shape[0]):
            if xs[p[i]] != xs[p[i - 1]] or ys[p[i]] != ys[p[i - 1]]:
                nq += 1
        qq = np.empty(nq, dtype=np.int64)
        qq[0] = p[0]
        t = 1
        for i in range(1, p.shape[0]):
            if xs[p[i]] != xs[p[i - 1]] or ys[p[i]] != ys[p[i - 1]]:
                qq[t] = p[i]
                t += 1
        # the new slide rows: a bend that moved keeps the circle it moved on, its window
        # shrunk unless it moved to the window's edge; one that stayed keeps its rows, every
        # window shrunk
        cnt = 0
        for i in range(nq):
            e = qq[i]
            if src_row[e] >= 0:
                cnt += 1
            else:
                b = src_bend[e]
                for j in range(ns):
                    if s_bend[j] == b:
                        cnt += 1
        n_bend = np.empty(cnt, dtype=np.int64)
        n_circ = np.empty(cnt, dtype=np.int64)
        n_ang = np.empty(cnt)
        n_win = np.empty(cnt)
        t = 0
        for i in range(nq):
            e = qq[i]
            j = src_row[e]
            if j >= 0:
                n_bend[t] = i
                n_circ[t] = s_circ[j]
                n_ang[t] = src_ang[e]
                n_win[t] = s_win[j] if abs(ks[src_k[e]]) == m else s_win[j] / shrink
                t += 1
            else:
                b = src_bend[e]
                for j in range(ns):
                    if s_bend[j] == b:
                        n_bend[t] = i
                        n_circ[t] = s_circ[j]
                        n_ang[t] = s_ang[j]
                        n_win[t] = s_win[j] / shrink
                        t += 1
        s_bend, s_circ, s_ang, s_win = n_bend, n_circ, n_ang, n_win
        bx = xs[qq]
        by = ys[qq]
        improved = length < best_len - gain
        if length < best_len:
            best_x = bx
            best_y = by
        stale = 0 if improved else stale + 1
        best_len = min(best_len, length)
        widest = 0.0
        for j in range(s_bend.shape[0]):
            if s_bend[j] > 0 and s_bend[j] < nq - 1:
                widest = max(widest, s_win[j] * r[s_circ[j]])
        if (widest < tol and not improved) or stale >= stale_rounds:
            break
    return best_x, best_y, rounds


@njit(cache=True, nogil=True)
def tube_polish(
    x,
    y,
    ca,
    ta,
    cb,
    tb,
    radius,
    bound,
    window0,
    cx,
    cy,
    r,
    w,
    h,
    index,
    d_max,
    gp,
    side,
    coarse_rounds,
    fine_shrink,
    tol,
    gain,
    max_rounds,
    stale_rounds,
):
    """:func:`planning.polish.tube_pass` on the tube's nodes (:func:`tube_arrays`): the
    search within ``bound`` over edges up to ``radius``, the string pulling, then
    :func:`polish_rounds`. Returns ``(found, bx, by, rounds)``."""
    no_layers = np.full(x.shape[0], -1, dtype=np.int64)
    zero, one = np.int64(0), np.int64(1)
    path, _, _, _ = shortest_path(x, y, no_layers, zero, zero, one, index, radius, d_max, bound, gp)
    if path.shape[0] == 0:
        return False, np.zeros(0), np.zeros(0), 0
    # the string pulling (planning.polish.pulled)
    n = path.shape[0]
    sx = np.ascontiguousarray(x[path])
    sy = np.ascontiguousarray(y[path])
    keep, _, _, _ = shortest_path(
        sx, sy, np.arange(n), np.int64(n), zero, np.int64(n - 1), index, np.inf, d_max, np.inf, gp
    )
    if keep.shape[0]:
        path = path[keep]
    s_bend, s_circ, s_ang = slide_rows(ca[path], ta[path], cb[path], tb[path])
    bx, by, rounds = polish_rounds(
        x[path],
        y[path],
        s_bend,
        s_circ,
        s_ang,
        window0,
        cx,
        cy,
        r,
        w,
        h,
        index,
        d_max,
        gp,
        side,
        coarse_rounds,
        fine_shrink,
        tol,
        gain,
        max_rounds,
        stale_rounds,
    )
    return True, bx, by, rounds


#: Golden-section steps of :func:`line_bound` along each side of the tube (the bracket
#: shrinks by 0.618 a step: 60 steps take a 100 km side to 30 nanometres).
LINE_BOUND_STEPS = 60
#: Samples on each end cap of the tube in :func:`line_bound`.
LINE_BOUND_CAP_SAMPLES = 64


@njit(cache=True, inline="always")
def _via(gp, sx, sy, fx, fy, px, py):
    """``N(p - s) + N(f - p)``: the time (metres at V) of the two legs ``s -> p -> f``."""
    ax, ay = px - sx, py - sy
    bx, by = fx - px, fy - py
    return math.sqrt(ax * ax + ay * ay) * leg_scale(gp, ax, ay) + math.sqrt(
        bx * bx + by * by
    ) * leg_scale(gp, bx, by)


@njit(cache=True)
def line_bound(sx, sy, fx, fy, rho, gp):
    """A lower bound (metres at V) on ``f(p) = N(p - s) + N(f - p)`` over the boundary of
    the tube of half-width ``rho`` round the segment ``s f`` (its two sides and its two end
    caps), ``N`` the time rule ``gp``'s leg cost (a norm): every path from ``s`` to ``f``
    of cost below it lies inside the tube (``docs/wind.md``, "The small-map pipeline").

    On each side ``f`` is convex in the distance along it: a golden-section search
    brackets its minimum (a discarded stretch never holds a value below the kept one's),
    and the two chords through the final bracket's points, extended, bound ``f`` from below
    inside it. On a cap ``f`` is ``2 N_max``-Lipschitz (``N_max`` the largest leg scale,
    at most ``V / min(V, a - |w|)``, ``a`` the
    airspeed): its samples less that constant times half
    their spacing. ``-inf`` for a degenerate segment."""
    dx, dy = fx - sx, fy - sy
    ln = math.sqrt(dx * dx + dy * dy)
    if not ln > 0.0:
        return -np.inf
    ux, uy = dx / ln, dy / ln
    nx, ny = -uy, ux
    low = np.inf
    phi = 0.5 * (math.sqrt(5.0) - 1.0)
    for side in (-1.0, 1.0):
        ox, oy = sx + side * rho * nx, sy + side * rho * ny
        a, b = 0.0, ln
        c = b - phi * (b - a)
        d = a + phi * (b - a)
        fa = _via(gp, sx, sy, fx, fy, ox + a * ux, oy + a * uy)
        fb = _via(gp, sx, sy, fx, fy, ox + b * ux, oy + b * uy)
        fc = _via(gp, sx, sy, fx, fy, ox + c * ux, oy + c * uy)
        fd = _via(gp, sx, sy, fx, fy, ox + d * ux, oy + d * uy)
        for _ in range(LINE_BOUND_STEPS):
            if fc <= fd:
                b, fb = d, fd
                d, fd = c, fc
                c = b - phi * (b - a)
                fc = _via(gp, sx, sy, fx, fy, ox + c * ux, oy + c * uy)
            else:
                a, fa = c, fc
                c, fc = d, fd
                d = a + phi * (b - a)
                fd = _via(gp, sx, sy, fx, fy, ox + d * ux, oy + d * uy)
        # the kept bracket [a, b] holds the minimum; m its lower interior point
        m, fm = (c, fc) if fc <= fd else (d, fd)
        side_low = min(fa, fb, fm)
        if m > a and b > m:
            # left of m, f lies above the chord through m and b; right of m, above the
            # chord through a and m
            side_low = min(side_low, fm - (fb - fm) / (b - m) * (m - a))
            side_low = min(side_low, fm + (fm - fa) / (m - a) * (b - m))
        low = min(low, side_low)
    # the caps: behind s (directions with v.u <= 0) and beyond f (v.u >= 0)
    n_max = 1.0
    if gp.shape[0] > 0:
        slow = min(gp[0], gp[3] - math.hypot(gp[1], gp[2]))
        n_max = gp[0] / slow if slow > 0.0 else np.inf
    k = LINE_BOUND_CAP_SAMPLES
    margin = 2.0 * n_max * 0.5 * rho * math.pi / (k - 1)
    base = math.atan2(ny, nx)
    for e in range(2):
        cx, cy = (sx, sy) if e == 0 else (fx, fy)
        for j in range(k):
            # from +n round the back of s to -n, or from -n round the front of f to +n
            a = base + math.pi * j / (k - 1) + (0.0 if e == 0 else math.pi)
            px, py = cx + rho * math.cos(a), cy + rho * math.sin(a)
            low = min(low, _via(gp, sx, sy, fx, fy, px, py) - margin)
    return low


@njit(cache=True)
def line_gap(sx, sy, fx, fy, rho, cx, cy, r):
    """The longest stretch of the segment ``s f``'s axis, between two covered stretches,
    over which the strip of half-width ``rho`` round the line meets no disk ``(cx, cy, r)``
    (shape ``(K,)`` each; the disks grown by a millimetre): a path that stays within
    ``rho`` of the segment crosses such a stretch uncovered in one run, so it has an outage
    at least that long (m of the ground). 0 when there is none."""
    dx, dy = fx - sx, fy - sy
    ln = math.sqrt(dx * dx + dy * dy)
    if not ln > 0.0:
        return 0.0
    ux, uy = dx / ln, dy / ln
    lo = np.empty(cx.shape[0])
    hi = np.empty(cx.shape[0])
    n = 0
    for k in range(cx.shape[0]):
        rk = r[k] + 1e-3
        if not r[k] > 0.0:
            continue
        s = (cx[k] - sx) * ux + (cy[k] - sy) * uy
        off = abs((cy[k] - sy) * ux - (cx[k] - sx) * uy)
        if off >= rk + rho:
            continue
        # the disk's reach along the axis inside the strip: its whole width when its centre
        # is in the strip, else its chord on the strip's nearer edge
        half = rk if off <= rho else math.sqrt(rk * rk - (off - rho) * (off - rho))
        lo[n] = s - half
        hi[n] = s + half
        n += 1
    if n == 0:
        return 0.0
    order = np.argsort(lo[:n])
    best = 0.0
    reach = hi[order[0]]
    for q in range(1, n):
        k = order[q]
        if lo[k] > reach and reach > 0.0 and lo[k] < ln:
            best = max(best, lo[k] - reach)
        reach = max(reach, hi[k])
    return best
