"""The first run's compilation: the warm-ups of :mod:`planning.warm` compile exactly what the
planner then calls (a plan after them compiles nothing), and on an empty numba cache no kernel
is compiled twice (no second specialisation for a literal or another integer type)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numba
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planning._disk_index import build_index, index_of_no_disks
from planning.warm import uses_search
from tests.kernel_calls import CALLERS, KERNEL_PACKAGES, offences, sources

PLAN_AFTER_WARM_UPS = """
import json
from planning import bottleneck, plan
from planning import _disk_index, _searches
from planning.warm import warm_search, warm_setup
from scenarios import library

kernels = {
    "shortest_path": _searches.shortest_path,
    "build_index": _disk_index.build_index,
    "_weights": bottleneck._weights,
    "_minimax": bottleneck._minimax,
}
warm_setup()
warm_search()
before = {k: len(d.signatures) for k, d in kernels.items()}
p = plan(library.load("paper/map2"), "exact")
after = {k: len(d.signatures) for k, d in kernels.items()}
print(json.dumps({"before": before, "after": after, "feasible": p.feasible}))
"""

COMPILES_ON_AN_EMPTY_CACHE = """
import collections, json
from numba.core import event

seen = collections.Counter()

class Count(event.Listener):
    def on_start(self, ev):
        pass

    def on_end(self, ev):
        f = ev.data["dispatcher"].py_func
        if f.__module__.split(".")[0] in ("planning", "telemetry"):
            seen[f"{f.__module__}.{f.__qualname__}"] += 1

event.register("numba:compile", Count())
from planning.warm import warm_search, warm_setup
from telemetry.link import warm_up

warm_setup()
warm_search()
warm_up()
print(json.dumps(seen))
"""


#: a guard against a hang only: compiling every kernel from nothing takes about 2 minutes on
#: an idle 2-core machine and passed 10 at a load of 100, which no test may fail by
HANG_S = 3600

#: What is compiled, and for which signatures, is decided by numba's typing before LLVM sees
#: the code; LLVM's optimisation passes (a quarter of the CPU time of this compile) change
#: neither. The count on an empty cache skips them (``NUMBA_OPT=0``): the same 27 kernels,
#: each once, in 35 CPU seconds rather than 48. Its cache is its own and is thrown away.
UNOPTIMISED = {"NUMBA_OPT": "0"}


def _python(code: str, env: dict[str, str] | None = None) -> dict:
    r = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=HANG_S, env=env
    )
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.splitlines()[-1])


def test_a_plan_after_the_warm_ups_compiles_nothing() -> None:
    out = _python(PLAN_AFTER_WARM_UPS)
    assert out["feasible"]
    assert out["before"] == {k: 1 for k in out["before"]}
    assert out["after"] == out["before"]


def test_no_kernel_is_compiled_twice_on_an_empty_cache(tmp_path: Path) -> None:
    """The kernels of exact's plan and of the link measurement, compiled from nothing: each
    once (not ``heap_push`` for ``Literal[int](0)`` and again for ``int64``, nor telemetry's
    kernels once per caller)."""
    import os

    cache = tmp_path / "numba-cache"
    cache.mkdir()
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache), **UNOPTIMISED)
    seen = _python(COMPILES_ON_AN_EMPTY_CACHE, env)
    assert "planning._searches.shortest_path" in seen  # it did compile, from nothing
    assert "telemetry._kernels.sphere_cover" in seen
    assert any(cache.rglob("*.nbi"))
    assert {k: n for k, n in seen.items() if n > 1} == {}


@settings(max_examples=20, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.floats(-1e4, 1e4), st.floats(-1e4, 1e4), st.floats(0.0, 2e3, allow_subnormal=False)
        ),
        max_size=6,
    ),
    st.floats(1.0, 5e3),
)
def test_the_index_of_no_disks_has_the_numba_type_of_every_index(
    disks: list[tuple[float, float, float]], cell: float
) -> None:
    d = np.array(disks, dtype=np.float64).reshape(-1, 3)
    cx, cy, r = (np.ascontiguousarray(d[:, i]) for i in range(3))
    assert numba.typeof(index_of_no_disks(cell)) == numba.typeof(build_index(cx, cy, r, cell))


def test_only_exact_without_tau_min_runs_the_warmed_search() -> None:
    assert uses_search("exact", 0.0)
    assert not uses_search("exact", 30.0)
    assert not [m for m in ("flyable", "grid-exact", "paper-dp") if uses_search(m, 0.0)]


def test_no_kernel_is_called_with_a_literal_or_an_omitted_default() -> None:
    """No call in the packages, the tests or the benchmarks types a kernel's argument as a
    literal or an omitted default (:mod:`tests.kernel_calls`): each such call would compile
    the kernel once more beside the ``int64``/``bool`` the other callers pass."""
    assert offences(sources(CALLERS), sources(KERNEL_PACKAGES)) == []


KERNELS_SOURCE = """
import numpy as np
from numba import njit

LIMIT = 64
LIMIT64 = np.int64(64)

@njit(cache=True)
def g(x, n, flag=False):
    return x + n if flag else x

@njit(cache=True, inline="always")
def h(x, n):
    return x + n
"""

CALLS_SOURCE = """
import numpy as np
from numba import njit
from m.kernels import LIMIT, LIMIT64, g, h
from m import kernels as mk

@njit(cache=True)
def literal(x):
    return g(x, 0, False) + g(x, -1, True)

@njit(cache=True)
def constant(x):
    return mk.g(x, LIMIT, False)

@njit(cache=True)
def counted(x, m):
    k = 0
    s = 0.0
    for _ in range(m):
        s += g(x, k, False)
        k += 1
    return s

@njit(cache=True)
def typed(x, m, flag):
    k = np.int64(0)
    s = h(x, 0) + g(x, LIMIT64, bool(False)) + g(x, np.int64(-1), flag)
    for _ in range(m):
        s += g(x, k, flag)
        k += 1
    j = 0
    j = m + 1
    return s + g(x, j, flag)

def from_python(x):
    return g(x, 3), g(x, 3, False), h(x, 3)
"""


def test_the_literal_check_finds_each_kind_of_call() -> None:
    """On a made-up module: the literals, a literal constant, a counter first set to a
    literal and an omitted default are found; ``np.int64``/``bool`` values, a numpy-scalar
    constant, a variable set again from a non-literal and an inlined kernel are not."""
    got = offences({"m.calls": CALLS_SOURCE}, {"m.kernels": KERNELS_SOURCE})
    assert got == [
        "m.calls:9: g's argument 1 is a literal",
        "m.calls:9: g's argument 2 is a literal",
        "m.calls:9: g's argument 1 is a literal",
        "m.calls:9: g's argument 2 is a literal",
        "m.calls:13: g's argument 1 is a constant set to a literal",
        "m.calls:13: g's argument 2 is a literal",
        "m.calls:20: g's argument 1 is a variable first set to a literal",
        "m.calls:20: g's argument 2 is a literal",
        "m.calls:36: g's default left out",
    ]
