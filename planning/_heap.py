"""An array-backed binary min-heap of ``(key, value)`` pairs (numba kernels, no state).

The heap is two arrays, ``keys`` (float64) and ``vals`` (int64), and a size ``n`` the caller
keeps; :func:`heap_push` grows the arrays when they are full and returns them.

Each is inlined into its callers (``inline="always"``): compiled apart, each was compiled,
optimised and linked into every search on a first run, ``heap_push`` twice (once for the
literal ``0`` of a search's first push, once for ``int64``).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def new_heap(cap):
    """Empty heap arrays with room for ``cap`` entries: ``(keys, vals)``."""
    return np.empty(max(cap, 1)), np.empty(max(cap, 1), dtype=np.int64)


@njit(cache=True, inline="always")
def heap_push(keys, vals, n, key, val):
    """Push ``(key, val)`` onto the heap of size ``n``: ``(keys, vals, n + 1)`` (the arrays
    are new, twice as large, when they were full)."""
    if n == keys.shape[0]:
        k2 = np.empty(2 * n)
        v2 = np.empty(2 * n, dtype=np.int64)
        for i in range(n):  # a loop: a slice copy costs seconds of compilation
            k2[i] = keys[i]
            v2[i] = vals[i]
        keys = k2
        vals = v2
    i = n
    keys[i] = key
    vals[i] = val
    while i > 0:
        p = (i - 1) >> 1
        if keys[p] <= keys[i]:
            break
        keys[p], keys[i] = keys[i], keys[p]
        vals[p], vals[i] = vals[i], vals[p]
        i = p
    return keys, vals, n + 1


@njit(cache=True, inline="always")
def _sift_down(keys, vals, n):
    """Restore the heap order of a heap of size ``n`` whose top entry may be too large."""
    i = 0
    while True:
        a = 2 * i + 1
        if a >= n:
            break
        b = a + 1
        m = b if b < n and keys[b] < keys[a] else a
        if keys[m] >= keys[i]:
            break
        keys[m], keys[i] = keys[i], keys[m]
        vals[m], vals[i] = vals[i], vals[m]
        i = m


@njit(cache=True, inline="always")
def heap_pop(keys, vals, n):
    """Pop the smallest key from a heap of size ``n >= 1``: ``(key, val, new_size)``."""
    key = keys[0]
    val = vals[0]
    n -= 1
    if n > 0:
        keys[0] = keys[n]
        vals[0] = vals[n]
        _sift_down(keys, vals, n)
    return key, val, n


@njit(cache=True, inline="always")
def heap_replace_top(keys, vals, n, key, val):
    """Replace the smallest entry of a heap of size ``n >= 1`` by ``(key, val)`` (one
    sift-down: a pop and a push in one)."""
    keys[0] = key
    vals[0] = val
    _sift_down(keys, vals, n)
