"""The map's ``exact`` search does bounded work: its label store walks live labels only, every
loop of the search counts against one budget, and the dominance slack on the connected length
(``flyable``'s base) keeps paths feasible.

References: a brute-force label store in Python (every label kept with a dead flag, each new
one compared with every live one: the store before dead labels left the lists), and
:func:`planning._raster_search.path_cost` for a path's feasibility."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from planning import _raster_search as rs
from planning._raster_kernels import clearance, point_covered
from tests.planning.raster_calls import search
from tests.planning.test_raster_search import _blob_mask, _graph

#: the search, its optional arguments given as the planner gives them
_search = search


def _store(cap: int, n: int) -> tuple[Any, ...]:
    return rs._new_labels(cap, n, 5.0, True)


def _add(store: tuple[Any, ...], v: int, d: float, c: float, nl: int, eps: float, eps_c: float):
    l_node, l_d, l_c, l_run, l_cov, l_par, l_next, l_dead, head = store
    return rs._add_label(
        v, d, c, 0.0, True, 0, nl, len(l_node), eps, eps_c,
        head, l_node, l_d, l_c, l_run, l_cov, l_par, l_next, l_dead,
    )  # fmt: skip


def _live(store: tuple[Any, ...], v: int) -> list[int]:
    l_next, head = store[6], store[8]
    out, j = [], int(head[v])
    while j >= 0:
        out.append(j)
        j = int(l_next[j])
    return out


def test_a_label_that_beats_the_last_walks_one_label_not_every_dead_one():
    """At one node, each new label dominates the one before (shorter and more connected):
    one label lives at a time, so each addition walks at most two labels. The store that
    kept dead labels in the node's list walked every label ever made there: 1 + 2 + ... + N
    comparisons, here 2 * N at most."""
    n_labels = 2000
    store = _store(n_labels + 1, 3)
    total = 0
    for i in range(n_labels):
        got, walked = _add(store, 2, 1000.0 - i, float(i) / n_labels, 1 + i, 0.0, 0.0)
        assert got == 1 + i
        assert walked <= 2
        total += walked
        assert _live(store, 2) == [1 + i]
    assert total <= 2 * n_labels
    assert int(np.count_nonzero(store[7][1 : n_labels + 1])) == n_labels - 1  # all but the last


def _reference_add(labels: list[list[Any]], d: float, c: float, eps: float, eps_c: float) -> bool:
    """The brute-force store: ``labels`` ``[d, c, dead]`` at one node, every one kept."""
    for ld, lc, dead in labels:
        if not dead and ld <= d + eps and lc >= c - eps_c - 1e-12:
            return False
    for lab in labels:
        if not lab[2] and d <= lab[0] and c >= lab[1]:
            lab[2] = True
    labels.append([d, c, False])
    return True


def test_the_live_lists_make_the_brute_force_stores_choices():
    """Random labels at a few nodes, exact and epsilon dominance (on the length, and on the
    connected length): the store accepts exactly the labels the brute-force store accepts,
    its lists hold exactly the live labels, and a walk never exceeds twice the live ones."""
    rng = np.random.default_rng(4)
    for trial in range(40):
        eps = float(rng.choice([0.0, 0.5]))
        eps_c = float(rng.choice([0.0, 0.0, 1.0]))
        nodes = 3
        cap = 400
        store = _store(cap, nodes)
        ref: dict[int, list[list[Any]]] = {v: [] for v in range(nodes)}
        ids: dict[int, list[int]] = {v: [] for v in range(nodes)}
        nl = 1
        for _ in range(300):
            v = int(rng.integers(1, nodes))
            d = float(np.round(rng.uniform(0.0, 50.0), 1))
            c = float(np.round(rng.uniform(0.0, 5.0), 1))
            live_before = len(_live(store, v))
            got, walked = _add(store, v, d, c, nl, eps, eps_c)
            assert walked <= 2 * live_before
            want = _reference_add(ref[v], d, c, eps, eps_c)
            assert (got >= 0) == want, trial
            if got >= 0:
                assert got == nl
                ids[v].append(nl)
                nl += 1
            live = {i for i, lab in zip(ids[v], ref[v], strict=True) if not lab[2]}
            assert set(_live(store, v)) == live


def _case(seed: int = 8) -> tuple[tuple[Any, ...], np.ndarray, Any]:
    rng = np.random.default_rng(seed)
    mask = _blob_mask(rng, 14, 18)
    px, py, cover = _graph(mask, 10.0, (0.0, 0.0), (170.0, 130.0))
    m, x0, y0, cell = cover.args
    cov0 = bool(point_covered(0.0, 0.0, m, x0, y0, cell))
    args = (px, py, m, x0, y0, cell, cov0, 40.0, 10.0, np.zeros(0), math.inf, 0.0, 10**6, math.inf)
    return args, clearance(m), cover


def test_the_work_budget_binds_on_the_counted_work():
    """The search's tally counts its pops, the labels walked, the candidate edges listed and
    the grid lines its walks may cross; given exactly that much work it finds the same path,
    given less, it stops with status -4 within one step of passing the budget, wherever the
    budget falls (the count is of the search's own loops, not a time)."""
    args, clear, _ = _case()
    tally = np.zeros(4, dtype=np.int64)
    s_full, path, cost, labels, _ = _search(
        *args, clear, rs.QUEUE_ENTRIES, rs.EDGE_POPS, rs.WORK_STEPS, tally
    )
    assert s_full == 1 and labels > 20
    pops, walked, listed, crossed = (int(t) for t in tally)
    assert pops > 0 and walked > 0 and listed > 0 and crossed > 0
    work = int(tally.sum())
    t2 = np.zeros(4, dtype=np.int64)
    s_fits, path2, cost2, _, _ = _search(*args, clear, rs.QUEUE_ENTRIES, rs.EDGE_POPS, work, t2)
    assert s_fits == 1 and cost2 == cost and list(path2) == list(path)
    assert list(t2) == list(tally)
    # cut short anywhere, it stops at the first check past the budget: within one step's
    # work (a pop, one edge walked, one label added, one node's candidates listed)
    px, m = args[0], args[2]
    step = 1 + (m.shape[0] + m.shape[1] + 4) + 2 * labels + len(px)
    for frac in (0.5, 0.7, 0.8, 0.9, 0.95):
        budget = int(frac * work)
        s_less, *_ = _search(*args, clear, rs.QUEUE_ENTRIES, rs.EDGE_POPS, budget, t2)
        assert s_less == -4
        assert budget < int(t2.sum()) <= budget + step
        assert all(int(a) <= int(b) for a, b in zip(t2, tally, strict=True))


def test_the_planner_names_the_work_budget_when_its_search_stops(monkeypatch):
    """``exact`` on a map whose search outgrows a (shrunk) work budget: one
    :class:`~scenarios.errors.PlanningError` line naming the steps of work."""
    import planning.raster_exact as rx
    from planning.api import plan
    from scenarios.errors import PlanningError
    from tests.planning.test_raster import _scenario_on

    mask = _blob_mask(np.random.default_rng(11), 14, 18)
    sc, rm = _scenario_on(mask, 10.0, (0.0, 0.0), (170.0, 130.0), 4.5)
    assert plan(sc, "exact", radio_map=rm).feasible
    real: Any = rs.search_aided

    def little(*a: Any) -> Any:  # the problem's 15 arguments, the budgets, then the rest
        return real(*a[:15], rs.QUEUE_ENTRIES, rs.EDGE_POPS, 50, *a[18:])

    monkeypatch.setattr(rx.rs, "search_aided", little)
    with pytest.raises(PlanningError, match="steps of work"):
        plan(sc, "exact", radio_map=rm)


def test_slack_on_the_connected_length_keeps_paths_feasible():
    """On random maps under ``tau_min``, with a dominance slack on the connected length: a
    path is found only where the exact search finds one, it is feasible (replayed by
    ``path_cost`` at the limits, at the cost the search says) and never shorter than the
    exact search's (the graph's optimum: no slack at all); on some maps it is longer (the
    slack acts)."""
    from tests.planning.test_raster_search import _random_mask

    found = longer = 0
    for seed in range(30):
        rng = np.random.default_rng(200 + seed)
        ny, nx = 16, 22
        mask = _random_mask(rng, ny, nx, 0.45) if seed % 2 else _blob_mask(rng, ny, nx)
        px, py, cover = _graph(mask, 10.0, (0.0, 0.0), (nx * 10.0, ny * 10.0))
        m, x0, y0, cell = cover.args
        cov0 = bool(point_covered(0.0, 0.0, m, x0, y0, cell))
        d_max = float(rng.uniform(15.0, 40.0))
        m_r = float(rng.uniform(10.0, 40.0))
        args = (px, py, m, x0, y0, cell, cov0, d_max, m_r, np.zeros(0), math.inf, 0.0, 10**6)
        clear = clearance(m)
        s0, _, cost0, _, _ = _search(*args, math.inf, clear)
        budgets = (rs.QUEUE_ENTRIES, rs.EDGE_POPS, rs.WORK_STEPS, None)
        s1, path1, cost1, _, _ = _search(*args, math.inf, clear, *budgets, 3.0)
        if s1 != 1:
            continue
        found += 1
        assert s0 == 1 and cost1 >= cost0 - 1e-9
        longer += int(cost1 > cost0 + 1e-6)
        ok, cost = rs.path_cost(px[path1], py[path1], m, x0, y0, cell, cov0, d_max, m_r,
                                np.zeros(0), clear)  # fmt: skip
        assert ok and math.isclose(cost, cost1, rel_tol=1e-9, abs_tol=1e-6)
    assert found >= 10 and longer >= 2


def test_the_search_aids_kept_per_cover_are_those_of_the_nodes_limit_and_wind():
    """``raster_exact._search_aids`` remembers :func:`planning._raster_search.search_aids` per
    cover: asked in turn for other limits, winds and nodes on one cover, each answer is the
    one computed afresh for them (and they differ, so a key that dropped one would show)."""
    import planning.raster_exact as rx

    mask = _blob_mask(np.random.default_rng(11), 14, 18)
    px, py, cover = _graph(mask, 10.0, (0.0, 0.0), (170.0, 130.0))
    qx, qy = px.copy(), py.copy()
    qx[1], qy[1] = 20.0, 130.0  # another finish: other nodes
    m, x0, y0, cell = cover.args
    still, wind = np.zeros(0), np.array([13.0, 6.0, 0.0, 13.0, 1.0, 0.0])
    asks = [
        (px, py, 40.0, still),
        (px, py, 15.0, still),
        (px, py, 40.0, wind),
        (qx, qy, 40.0, still),
    ]
    first = []
    for ax, ay, d_max, gp in asks * 2:  # the second round reads what the first remembered
        got = rx._search_aids(cover, ax, ay, d_max, gp)
        fresh = rs.search_aids(ax, ay, m, x0, y0, cell, d_max, gp)
        assert len(got) == len(fresh) == 5
        for a, b in zip(got, fresh, strict=True):
            np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
        first.append(np.asarray(got[0]))
    for i in range(1, len(asks)):  # each ask's heuristic is its own
        assert not np.array_equal(first[0], first[i])
