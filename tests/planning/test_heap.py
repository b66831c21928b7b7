"""The search kernels' binary heap against Python's heapq on random operation sequences."""

from __future__ import annotations

import heapq

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit

from planning._heap import heap_pop, heap_push, heap_replace_top, new_heap


@njit(cache=False)
def _run(ops, keys_in):
    """Apply ``ops`` (0 push, 1 pop, 2 replace the top) with keys ``keys_in``; the popped
    and replaced-away ``(key, val)`` pairs in order, the pushed value being the op's index."""
    keys, vals = new_heap(1)
    n = 0
    out_k = np.empty(len(ops))
    out_v = np.empty(len(ops), dtype=np.int64)
    m = 0
    for i in range(len(ops)):
        if ops[i] == 0 or n == 0:
            keys, vals, n = heap_push(keys, vals, n, keys_in[i], i)
        elif ops[i] == 1:
            k, v, n = heap_pop(keys, vals, n)
            out_k[m] = k
            out_v[m] = v
            m += 1
        else:
            out_k[m] = keys[0]
            out_v[m] = vals[0]
            m += 1
            heap_replace_top(keys, vals, n, keys_in[i], i)
    while n > 0:
        k, v, n = heap_pop(keys, vals, n)
        out_k[m] = k
        out_v[m] = v
        m += 1
    return out_k[:m], out_v[:m]


@settings(max_examples=200, deadline=None)
@given(
    st.lists(
        st.tuples(st.integers(0, 2), st.integers(-50, 50)),  # small integers: ties
        min_size=1,
        max_size=200,
    )
)
def test_the_heap_pops_what_heapq_pops(seq) -> None:
    ops = np.array([o for o, _ in seq], dtype=np.int64)
    ks = np.array([float(k) for _, k in seq])
    got_k, _ = _run(ops, ks)
    ref: list[float] = []
    want: list[float] = []
    for o, k in seq:
        if o == 0 or not ref:
            heapq.heappush(ref, float(k))
        elif o == 1:
            want.append(heapq.heappop(ref))
        else:
            want.append(heapq.heapreplace(ref, float(k)))
    want += [heapq.heappop(ref) for _ in range(len(ref))]
    assert got_k.tolist() == want
