"""A bounded store of answers kept for reuse: the planners' caches (a plan's checks, its
folded disks, a radio map's search aids) keep their last few answers, the oldest dropped
first."""

from __future__ import annotations

from typing import TypeVar

K = TypeVar("K")
V = TypeVar("V")


def keep(store: dict[K, V], key: K, value: V, most: int) -> V:
    """Put ``value`` in ``store`` under ``key``, first dropping the oldest entries (in
    insertion order) so that at most ``most`` are kept (a key already there is updated in
    its place, nothing dropped); returns ``value``."""
    if key not in store:
        while store and len(store) >= most:
            del store[next(iter(store))]
    store[key] = value
    return value
