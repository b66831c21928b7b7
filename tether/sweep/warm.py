"""Importing this module warms a process for sweep tasks: the heavy modules imported and
numba's kernels loaded from their on-disk cache (compiled, the first time on a machine).

Local sweeps name it in the fork server's preload list, so the warm-up happens once and
every worker forked from the server starts with the kernels loaded (about 1.5 s saved per
worker, and per replacement of a dead one); Dask workers run :func:`warm_up` before their
first task (``tether.sweep.pool``). The warmed objects are then frozen out of the garbage
collector (:func:`gc.freeze`, as :mod:`tether.sweep.warm_flight` does), so that a forked
worker's collections do not walk, and copy, the pages it shares with the server.
"""

from __future__ import annotations

import gc
import time


def warm_up() -> float:
    """Plan Map 1 with every planner's kernels and measure an ideal flight along it; the
    seconds it took (well under a second with warm caches)."""
    t0 = time.perf_counter()
    import flightsim.simulate  # noqa: F401  (JSBSim)
    from flightsim.navigation import warm_kernels
    from planning import plan
    from scenarios import library
    from tether.run import IDEAL_AIRFRAME, RunOptions, run

    warm_kernels()  # the navigation filter's, for flown tasks and --verify's seeds
    s = library.load("paper/map1")
    run(s, RunOptions(airframe=IDEAL_AIRFRAME))
    for method in ("paper-dp", "grid-exact"):
        plan(s, method)
    return time.perf_counter() - t0


WARM_S = warm_up()
gc.collect()
gc.freeze()
