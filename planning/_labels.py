"""The label store of the label-setting searches (numba kernels over one structured array).

A *label* is a partial path ending at a node: its length ``d`` (m), the state there (``cov``
covered, ``c`` connected length, ``run`` outage run so far; see :mod:`planning._steps`), the
padding ``pad`` (m) inserted at the previous node before leaving it, its predecessor label
``prev`` and whether it is still ``alive`` (not dominated). The labels of one node form a
linked list through ``next``, starting at ``head[node]`` (-1: none).

The store is one array of :data:`LABEL` records plus the ``head`` array and a count ``nl`` the
caller keeps; :func:`add_label` grows the array and returns it.
"""

from __future__ import annotations

import numpy as np
from numba import njit

LABEL = np.dtype(
    [
        ("d", np.float64),
        ("c", np.float64),
        ("run", np.float64),
        ("pad", np.float64),
        ("node", np.int64),
        ("prev", np.int64),
        ("next", np.int64),
        ("cov", np.bool_),
        ("alive", np.bool_),
    ],
    align=True,
)


@njit(cache=True)
def new_labels(cap):
    """An empty store with room for ``cap`` labels."""
    return np.empty(max(cap, 1), dtype=LABEL)


@njit(cache=True)
def add_label(lab, head, nl, node, prev, d, cov, c, run, pad):
    """Append a live label at ``node`` (first in its list): ``(lab, nl + 1)``."""
    if nl == lab.shape[0]:
        grown = np.empty(2 * nl, dtype=LABEL)
        for k in range(nl):  # a loop: a slice copy costs seconds of compilation
            grown[k] = lab[k]
        lab = grown
    q = lab[nl]
    q.node = node
    q.prev = prev
    q.next = head[node]
    q.d = d
    q.c = c
    q.run = run
    q.cov = cov
    q.alive = True
    q.pad = pad
    head[node] = nl
    return lab, nl + 1


@njit(cache=True)
def any_shorter(lab, head, v, d):
    """Whether a live label at ``v`` is no longer than ``d``."""
    k = head[v]
    while k >= 0:
        if lab[k].alive and lab[k].d <= d:
            return True
        k = lab[k].next
    return False


@njit(cache=True)
def relax(lab, head, nl, v, d, cov, c, run, pad, prev, slack, eps):
    """Insert label ``(d, cov, c, run)`` at ``v`` unless a live one dominates it, and kill the
    live labels it dominates: ``(lab, nl, inserted)``.

    A label dominates another of the same ``cov`` when it is no longer, carries no less
    connected length and no longer a run. ``slack``: with padding, a covered label ``(D, c)``
    also dominates every covered label longer than ``D + slack - c`` (``slack`` = ``m_r``;
    negative disables). ``eps`` (m) relaxes the test for the new label (epsilon-dominance;
    0 for exact).
    """
    k = head[v]
    while k >= 0:
        q = lab[k]
        if (
            q.alive
            and q.cov == cov
            and (
                (q.d <= d + eps and q.c >= c - eps and q.run <= run + eps)
                or (cov and slack >= 0.0 and q.d + slack - q.c <= d + eps)
            )
        ):
            return lab, nl, False
        k = q.next
    k = head[v]
    while k >= 0:
        q = lab[k]
        if (
            q.alive
            and q.cov == cov
            and (
                (d <= q.d and c >= q.c and run <= q.run)
                or (cov and slack >= 0.0 and d + slack - c <= q.d)
            )
        ):
            lab[k].alive = False
        k = q.next
    lab, nl = add_label(lab, head, nl, v, prev, d, cov, c, run, pad)
    return lab, nl, True


@njit(cache=True)
def path_of(lab, li):
    """The nodes from the first label to label ``li`` and the padding (m) to insert at each
    before leaving it: ``(nodes, pads)``."""
    cnt = 0
    k = li
    while k >= 0:
        cnt += 1
        k = lab[k].prev
    nodes = np.empty(cnt, dtype=np.int64)
    pads = np.zeros(cnt)
    k = li
    for q in range(cnt - 1, -1, -1):
        nodes[q] = lab[k].node
        if q > 0:
            pads[q - 1] = lab[k].pad
        k = lab[k].prev
    return nodes, pads
