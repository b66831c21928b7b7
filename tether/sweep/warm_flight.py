"""Importing this module warms a fork server for seeded flights (``--verify``, calibration).

A process's first flight pays for what every later one reuses: numba's own start-up (its
typing and target registries, the runtime's compiled helpers: about 0.25 s of CPU), then the
flight's and the link measurement's kernels loaded from numba's on-disk cache; and a worker
imports the pool's loop (:mod:`tether.sweep.pool`, with multiprocessing's connections: 0.02 s
of a worker's 0.03 s start-up) unless the server has. Done here, in the fork server the
pool's workers are forked from, it is paid once, while the run plans, instead of once per
worker on the pool's critical path. The server's objects are then frozen out of the garbage
collector (:func:`gc.freeze`), so that a worker's collections do not walk, and copy, the
pages it shares with the server.

A warm-up that fails leaves the server as it was: each worker then pays for it itself.
"""

from __future__ import annotations

import contextlib
import gc
import time


def warm_up() -> float:
    """Import the flight and telemetry modules and load their kernels; the seconds it took."""
    t0 = time.perf_counter()
    import flightsim.simulate  # noqa: F401  (JSBSim)
    import telemetry.stream  # noqa: F401
    import tether.run
    import tether.sweep.pool  # the workers' loop, else imported by each
    import tether.verify  # noqa: F401
    from flightsim.navigation import warm_kernels
    from telemetry.link import warm_up as warm_link

    warm_kernels()
    warm_link()
    return time.perf_counter() - t0


WARM_S = float("nan")
with contextlib.suppress(Exception):  # never the fork server's death: workers warm themselves
    WARM_S = warm_up()
gc.collect()
gc.freeze()
