"""The radio-map searches called as the planner calls them, every argument given.

numba types an argument left to its default as that default's literal value and compiles the
callee again for each literal: ``rs.search(*args, clear)`` would compile the lazy search
(:func:`planning._raster_search._search`, the largest kernel) once with the three budgets as
literals, ``rs.search(*args, clear, budget)`` once more, and so on, each apart from the one
``planning.raster_exact`` calls (int64 budgets, an int64 tally, a float slack). Given in
full, with those types, every test's search runs that one compiled search; the answers are
the same (the tally only receives the counts)."""

from __future__ import annotations

from typing import Any

import numpy as np

from planning import _raster_search as rs

#: :func:`planning._raster_search.search`'s arguments before its optional ones
REQUIRED = 15


def search(*args: Any) -> Any:
    """``rs.search(*args)`` with the omitted optional arguments given their defaults, and an
    int64 tally ``(4,)`` for a ``None`` one (as ``planning.raster_exact`` passes)."""
    given = list(args[REQUIRED:])
    full: list[Any] = [rs.QUEUE_ENTRIES, rs.EDGE_POPS, rs.WORK_STEPS, None, 0.0]
    full[: len(given)] = given
    if full[3] is None:
        full[3] = np.zeros(4, dtype=np.int64)
    return rs.search(*args[:REQUIRED], *full)


def search_eager(*args: Any) -> Any:
    """``rs.search_eager(*args)`` with ``hops`` given (its default, True) when omitted."""
    eager: Any = rs.search_eager  # a numba dispatcher: its optional argument is beyond mypy
    return eager(*args, True) if len(args) == 14 else eager(*args)
