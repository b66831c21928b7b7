"""The polish of ``exact`` on a radio map (a numba kernel): shorten a feasible polyline bend
by bend, each trial walking only the legs it changes.

The walk of a polyline (:func:`planning._raster_search.path_cost`) carries a state from leg
to leg, ``(covered, connected length, outage run)``; a leg's step profile (its covered
intervals, :func:`planning._steps.fill_step_profile`, scaled by its wind scales) depends on
its two ends only, and the state after the leg on the profile and the state before it only
(:func:`planning._steps.apply_profile`). So the polish keeps, for the last accepted path,
each leg's profile and cost and the state at each waypoint. A trial move of bend ``i``
(drop it, or slide it) changes legs ``i - 1`` and ``i`` (one leg, when dropped). Its cost
comes first, the legs' costs (length times wind scale, known from their ends) summed from
the start in path order as ``path_cost`` sums them; a trial that is not cheaper is rejected
without a walk. Otherwise it walks its changed legs on the cells from the state at waypoint
``i - 1``, then re-applies the kept profiles of the legs after them until its state at a
waypoint equals the old state there; from there on the walk is the old path's, known
feasible. So each trial's ``(feasible, cost)`` decides as ``path_cost``'s on the trial path
would, bit for bit, and the polish takes the same moves.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planning._raster_search import _clear_step_profile
from planning._steps import NO_PAD, apply_profile
from planning._wind import leg_scale, run_scale, scale_profile

#: a trial's ``drop``: dropping bend ``i`` (DROP) or moving it (MOVE), both typed ``bool`` (a
#: literal ``True`` and ``False`` would be two numba types, each trial kernel compiled twice)
DROP = np.bool_(True)
MOVE = np.bool_(False)


@njit(cache=True)
def _leg_profile(ax, ay, bx, by, mask, clear, x0, y0, cell, gp, lo, hi, out):
    """Leg A->B's step profile in metres at V into ``out`` ``(8,)``, as
    :func:`planning._raster_search.path_cost` computes it; ``False`` when the leg cannot be
    flown (an infinite scale; ``out`` is then not written)."""
    ddx = bx - ax
    ddy = by - ay
    sc = leg_scale(gp, ddx, ddy)
    rs = run_scale(gp, ddx, ddy)
    if sc == np.inf or rs == np.inf:
        return False
    _clear_step_profile(ax, ay, bx, by, mask, clear, x0, y0, cell, lo, hi, out)
    scale_profile(out, sc, rs)
    return True


@njit(cache=True)
def _leg_cost(ax, ay, bx, by, gp):
    """Leg A->B's cost in metres at V, as :func:`_leg_profile` puts it in ``out[0]`` (its
    length times its scale, ``inf`` when it cannot be flown): a leg's cost depends on its
    ends only, so a trial's cost is known before any cell is walked."""
    dx = bx - ax
    dy = by - ay
    return math.sqrt(dx * dx + dy * dy) * leg_scale(gp, dx, dy)


@njit(cache=True)
def _trial(
    i, drop, qx, qy, x, y, m, prof, s_cov, s_c, s_run,
    mask, clear, x0, y0, cell, gp, d_max, m_r, lo, hi, pa, pb, t_cov, t_c, t_run,
):  # fmt: skip
    """Walk the path of ``m`` waypoints with bend ``i`` dropped (``drop``) or moved to
    ``(qx, qy)``: ``(ok, upto)``. The changed legs' profiles go to ``pa`` (the dropped path's
    leg, or leg ``i - 1``) and ``pb`` (leg ``i``); the states at the old waypoints ``i + 1 ..
    upto - 1`` to ``t_*`` (``t_*[i]``: the moved bend's), and at waypoint ``upto`` the state
    equals the old one (``upto == m - 1``: possibly not, the finish reached)."""
    cov = s_cov[i - 1]
    c = s_c[i - 1]
    run = s_run[i - 1]
    if drop:
        if not _leg_profile(
            x[i - 1], y[i - 1], x[i + 1], y[i + 1], mask, clear, x0, y0, cell, gp, lo, hi, pa
        ):
            return False, 0
        ok, cov, c, run, _ = apply_profile(pa, cov, c, run, d_max, m_r, NO_PAD)
        if not ok:
            return False, 0
    else:
        if not _leg_profile(x[i - 1], y[i - 1], qx, qy, mask, clear, x0, y0, cell, gp, lo, hi, pa):
            return False, 0
        ok, cov, c, run, _ = apply_profile(pa, cov, c, run, d_max, m_r, NO_PAD)
        if not ok:
            return False, 0
        t_cov[i] = cov
        t_c[i] = c
        t_run[i] = run
        if not _leg_profile(qx, qy, x[i + 1], y[i + 1], mask, clear, x0, y0, cell, gp, lo, hi, pb):
            return False, 0
        ok, cov, c, run, _ = apply_profile(pb, cov, c, run, d_max, m_r, NO_PAD)
        if not ok:
            return False, 0
    k = i + 1  # the state after the changed legs, at old waypoint k
    while k < m - 1:
        if cov == s_cov[k] and c == s_c[k] and run == s_run[k]:
            return True, k  # the old path's walk from here on: feasible, unchanged
        t_cov[k] = cov
        t_c[k] = c
        t_run[k] = run
        ok, cov, c, run, _ = apply_profile(prof[k], cov, c, run, d_max, m_r, NO_PAD)
        if not ok:
            return False, 0
        k += 1
    return True, k


@njit(cache=True)
def _trial_cost(i, drop, qx, qy, x, y, gp, lc, pre, m):
    """The cost of the path of ``m`` waypoints with bend ``i`` dropped (``drop``) or moved to
    ``(qx, qy)``: its legs' costs summed from the start in path order, as
    :func:`planning._raster_search.path_cost` sums them (``pre[i - 1]``, the old legs before
    the change summed, then the changed legs, then the old legs after them)."""
    if drop:
        cst = pre[i - 1] + _leg_cost(x[i - 1], y[i - 1], x[i + 1], y[i + 1], gp)
    else:
        cst = pre[i - 1] + _leg_cost(x[i - 1], y[i - 1], qx, qy, gp)
        cst += _leg_cost(qx, qy, x[i + 1], y[i + 1], gp)
    for k in range(i + 1, m - 1):
        cst += lc[k]
    return cst


@njit(cache=True)
def _sums(lc, pre, m):
    """``pre[k]``: the costs of legs ``0 .. k - 1`` summed in order (``pre[0] = 0``)."""
    pre[0] = 0.0
    for k in range(m - 1):
        pre[k + 1] = pre[k] + lc[k]


@njit(cache=True)
def polish(px, py, mask, x0, y0, cell, cov0, d_max, m_r, gp, w, h, tol, clear):
    """Shorten a feasible polyline in place of its bends: drop a bend where the path stays
    feasible, else slide it along either axis (the boundary's edges are axis-aligned) by
    steps halving from one cell down to ``tol`` metres, keeping every move that is feasible
    and cheaper (``clear``: the mask's clearance, for the striding walk). Returns
    ``(x, y, cost, rounds)``; the ends never move. Each trial's feasibility and cost are
    :func:`planning._raster_search.path_cost`'s on the trial path, found from the legs it
    changes (the module's docstring)."""
    n = px.shape[0]
    x = px.copy()
    y = py.copy()
    kb = mask.shape[0] + mask.shape[1] + 8
    lo = np.empty(kb)
    hi = np.empty(kb)
    prof = np.empty((n, 8))  # leg k (waypoint k -> k + 1): its profile
    lc = np.empty(n)  # its cost
    pre = np.empty(n)  # the costs of legs 0 .. k - 1 summed in order
    s_cov = np.empty(n, dtype=np.bool_)  # the state at waypoint k
    s_c = np.empty(n)
    s_run = np.empty(n)
    t_cov = np.empty(n, dtype=np.bool_)  # a trial's states
    t_c = np.empty(n)
    t_run = np.empty(n)
    pa = np.empty(8)
    pb = np.empty(8)
    cov = cov0
    c = m_r
    run = 0.0
    s_cov[0] = cov
    s_c[0] = c
    s_run[0] = run
    best = 0.0
    for k in range(n - 1):
        row = prof[k]
        if not _leg_profile(
            x[k], y[k], x[k + 1], y[k + 1], mask, clear, x0, y0, cell, gp, lo, hi, row
        ):
            return x, y, np.inf, 0
        ok, cov, c, run, _ = apply_profile(row, cov, c, run, d_max, m_r, NO_PAD)
        if not ok:
            return x, y, np.inf, 0
        s_cov[k + 1] = cov
        s_c[k + 1] = c
        s_run[k + 1] = run
        lc[k] = row[0]
        best += row[0]
    _sums(lc, pre, n)
    m = n
    rounds = 0
    step = cell
    while step >= tol:
        improved = True
        while improved:
            improved = False
            rounds += 1
            # int64 from the start: from the literal 1 numba would type the calls below
            # once more for Literal[int](1) (and compile each trial kernel apart for it)
            i = np.int64(1)
            while i < m - 1:
                # drop bend i: kept when feasible and no costlier (the cost first: it needs
                # no walk)
                cst = _trial_cost(i, DROP, 0.0, 0.0, x, y, gp, lc, pre, m)
                ok = False
                upto = 0
                if cst <= best + 1e-12:
                    ok, upto = _trial(
                        i, DROP, 0.0, 0.0, x, y, m, prof, s_cov, s_c, s_run,
                        mask, clear, x0, y0, cell, gp, d_max, m_r, lo, hi, pa, pb,
                        t_cov, t_c, t_run,
                    )  # fmt: skip
                if ok:
                    for k in range(i + 1, upto):
                        s_cov[k] = t_cov[k]
                        s_c[k] = t_c[k]
                        s_run[k] = t_run[k]
                    prof[i - 1, :] = pa
                    lc[i - 1] = pa[0]
                    for k in range(i, m - 1):
                        x[k] = x[k + 1]
                        y[k] = y[k + 1]
                        s_cov[k] = s_cov[k + 1]
                        s_c[k] = s_c[k + 1]
                        s_run[k] = s_run[k + 1]
                        if k < m - 2:
                            prof[k, :] = prof[k + 1, :]
                            lc[k] = lc[k + 1]
                    m -= 1
                    _sums(lc, pre, m)
                    best = cst
                    improved = True
                    continue
                for mv in range(4):
                    qx = x[i]
                    qy = y[i]
                    if mv == 0:
                        qx = min(qx + step, w)
                    elif mv == 1:
                        qx = max(qx - step, 0.0)
                    elif mv == 2:
                        qy = min(qy + step, h)
                    else:
                        qy = max(qy - step, 0.0)
                    cst = _trial_cost(i, MOVE, qx, qy, x, y, gp, lc, pre, m)
                    if not cst < best - 1e-9:
                        continue  # kept only when cheaper (and feasible)
                    ok, upto = _trial(
                        i, MOVE, qx, qy, x, y, m, prof, s_cov, s_c, s_run,
                        mask, clear, x0, y0, cell, gp, d_max, m_r, lo, hi, pa, pb,
                        t_cov, t_c, t_run,
                    )  # fmt: skip
                    if ok:
                        x[i] = qx
                        y[i] = qy
                        for k in range(i, upto):
                            s_cov[k] = t_cov[k]
                            s_c[k] = t_c[k]
                            s_run[k] = t_run[k]
                        prof[i - 1, :] = pa
                        prof[i, :] = pb
                        lc[i - 1] = pa[0]
                        lc[i] = pb[0]
                        _sums(lc, pre, m)
                        best = cst
                        improved = True
                i += 1
            if rounds > 10000:
                break
        step *= 0.5
    return x[:m].copy(), y[:m].copy(), best, rounds
