"""``--verify N`` flies its seeds as the sweeps' pool's tasks: the same result whatever the
worker count, only per-seed results kept, the result so far on Ctrl-C, a word on an
infeasible plan and a refusal when the flights would not fit in memory."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from planning import plan
from scenarios.errors import InputError
from scenarios.model import load_text
from tests.helpers import MINIMAL_TOML
from tether import exits
from tether import verify as verify_mod
from tether.cli import main
from tether.verify import SeedResult, check_verify_memory, verify, wilson_interval

#: The minimal scenario flown by the c172x in turbulence, with an outage limit some seeds'
#: flights break and others keep (the GNSS noise and turbulence move the flown track).
C172X_TOML = (
    MINIMAL_TOML.replace("speed_mps = 50\n", 'speed_mps = 50\nairframe = "c172x"\n')
    + '\n[flight]\nturbulence = "severe"\n'
)


def _scenario(limit_s: float = 3.0):
    return load_text(C172X_TOML, "test:verify").with_mission(max_disconnect_s=limit_s)


def test_the_result_is_the_same_whatever_the_worker_count() -> None:
    sc = _scenario()
    p = plan(sc)
    assert p.feasible
    seen: list[tuple[int, int]] = []
    one = verify(p, sc, 4, "c172x", workers=1, progress=lambda d, k: seen.append((d, k)))
    two = verify(p, sc, 4, "c172x", workers=2)
    assert one == two  # pass count, interval, verdicts, every flown outage, in seed order
    assert one.seeds == tuple(sc.seed + i for i in range(4))
    assert one.interval == wilson_interval(one.passed, 4)
    assert len(one.outages_s) == 4 and any(one.outages_s)
    assert one.worst_outage_s == max(max(o, default=0.0) for o in one.outages_s)
    # progress after every flight, with the running counts
    assert [d for d, _ in seen] == [1, 2, 3, 4] and seen[-1][1] == one.passed


def test_only_per_seed_results_are_kept(monkeypatch: pytest.MonkeyPatch) -> None:
    """What verify keeps of a flight is a few numbers, never its track."""
    kept: list[object] = []
    real = verify_mod.fly_seed

    def spy(task: verify_mod.SeedTask) -> SeedResult:
        r = real(task)
        kept.append(r)
        return r

    monkeypatch.setattr(verify_mod, "fly_seed", spy)
    sc = _scenario()
    v = verify(plan(sc), sc, 2, "c172x")
    assert v.flights == 2 and len(kept) == 2
    for r in kept:
        assert isinstance(r, SeedResult)
        assert all(isinstance(x, int | float | str | tuple) for x in vars(r).values())


def test_memory_bounds_n_up_front() -> None:
    assert check_verify_memory(100, 1000, 2, None) > 0  # unknown memory: not refused
    need = check_verify_memory(100, 1000, 2, 10**12)
    with pytest.raises(InputError, match="--verify: 100 flights on 2 worker"):
        check_verify_memory(100, 1000, 2, need - 1)


def _write(tmp_path: Path, text: str) -> str:
    path = tmp_path / "s.toml"
    path.write_text(text)
    return str(path)


def test_ctrl_c_prints_the_result_so_far_and_exits_130(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    calls = 0
    real = verify_mod.fly_seed

    def flaky(task: verify_mod.SeedTask) -> SeedResult:
        nonlocal calls
        calls += 1
        if calls == 2:
            raise KeyboardInterrupt
        return real(task)

    monkeypatch.setattr(verify_mod, "fly_seed", flaky)
    argv = ["run", _write(tmp_path, C172X_TOML), "--out", str(tmp_path / "o"), "--no-rrd"]
    code = main([*argv, "--verify", "5", "--workers", "1"])
    err = capsys.readouterr().err
    assert code == exits.INTERRUPTED, err
    # the run's own flight and the next seed's were done when it was stopped
    assert "verify (interrupted after 2 of 5 flights)" in err, err
    assert "seeded flights passed" in err and "95% Wilson interval" in err


def test_verify_on_an_infeasible_plan_says_so(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = C172X_TOML.replace("max_disconnect_s = 3", "max_disconnect_s = 0")
    argv = ["run", _write(tmp_path, text), "--out", str(tmp_path / "o"), "--no-rrd"]
    code = main([*argv, "--verify", "5"])
    err = capsys.readouterr().err
    assert code == exits.INFEASIBLE
    assert "--verify 5: nothing verified: the plan is infeasible" in err


def test_verify_refused_when_the_flights_do_not_fit_in_memory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(verify_mod, "available_memory_bytes", lambda: 1_000_000)
    argv = ["run", _write(tmp_path, C172X_TOML), "--out", str(tmp_path / "o"), "--no-rrd"]
    code = main([*argv, "--verify", "50", "--workers", "1"])
    err = capsys.readouterr().err
    assert code == exits.BAD_INPUT
    assert len(err.strip().splitlines()) == 1 and "--verify: 50 flights" in err


#: Run in a fresh interpreter, as a pool worker starts: the fork server's warm-up imported,
#: then the pickled tasks flown by the pool's worker loop; prints each kernel the flights
#: still had to load, and each module the loop and the flights imported.
_WORKER = """
import pickle, sys
import tether.sweep.warm_flight as warm
from numba.core.dispatcher import Dispatcher
modules = set(sys.modules)

def loaded():
    return {
        (name, k): len(v.overloads)
        for name, mod in list(sys.modules.items())
        if name.split(".")[0] in {"scenarios", "planning", "flightsim", "telemetry", "tether"}
        for k, v in list(vars(mod).items())
        if isinstance(v, Dispatcher)
    }

from tether.sweep.pool import _worker_main
from tether.verify import attempt_seed
before = loaded()
tasks = pickle.load(sys.stdin.buffer)
results = [attempt_seed(t) for t in tasks]
after = loaded()
print(warm.WARM_S > 0, [r.error for r in results])
print(sorted(f"{n}.{k}" for (n, k), c in after.items() if before.get((n, k)) != c))
print(sorted(set(sys.modules) - modules))
"""


def test_the_warmed_fork_server_leaves_a_worker_no_kernel_to_load() -> None:
    """A worker forked from the warmed server flies a fixed-wing in turbulence and a quad,
    each measured along its track, without loading or compiling a single numba kernel (the
    first load in a process also pays numba's own start-up) or importing a single module
    (the pool's worker loop among them)."""
    import pickle
    import subprocess
    import sys

    sc = _scenario()
    quad = sc.with_changes("uav", airframe="quad", speed_mps=15.0)
    tasks = [
        verify_mod.SeedTask(plan(sc), sc, 3, "c172x"),
        verify_mod.SeedTask(plan(quad), quad, 4, "quad"),
    ]
    out = subprocess.run(
        [sys.executable, "-c", _WORKER],
        input=pickle.dumps(tasks),
        capture_output=True,
        check=True,
        cwd=Path(__file__).resolve().parents[2],
    ).stdout.decode()
    assert out.splitlines() == ["True ['', '']", "[]", "[]"], out


def test_pool_results_are_the_ones_flown_here_with_their_cost() -> None:
    """Each seed through the pool is the seed flown here (every field compared but the
    cost), flown in a worker that accounts for its CPU: the flight's, within what the worker
    had spent by its end."""
    sc = _scenario()
    p = plan(sc)
    seeds = range(sc.seed, sc.seed + 4)
    here = list(verify_mod.seed_results(p, sc, seeds, "c172x"))
    pool = sorted(verify_mod.seed_results(p, sc, seeds, "c172x", workers=2), key=lambda r: r.seed)
    assert pool == here
    assert {r.pid for r in here} == {os.getpid()}
    assert os.getpid() not in {r.pid for r in pool}
    for r in here + pool:
        assert 0.0 < r.cpu_s <= r.process_cpu_s


def test_the_run_on_two_workers_is_the_run_on_one(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """``tether run --verify`` on 2 workers flies the run's own flight in the pool beside
    the other seeds: the same verification (pass count, interval, every flown outage), the
    same summary and the same logs, message for message, as on 1 worker."""
    import json

    from telemetry.mcap_log import read_log
    from tests.helpers import log_messages, recording_rows

    taken: list[int] = []
    real = verify_mod.SeedPool.own_track

    def spy(self: verify_mod.SeedPool) -> object:
        track = real(self)
        taken.append(self.seed)
        return track

    monkeypatch.setattr(verify_mod.SeedPool, "own_track", spy)
    runs = {}
    for w in (1, 2):
        out = tmp_path / f"w{w}"
        argv = ["run", _write(tmp_path, C172X_TOML), "--out", str(out), "--json", "--no-progress"]
        code = main([*argv, "--verify", "4", "--workers", str(w)])
        printed = json.loads(capsys.readouterr().out)
        runs[w] = (code, printed, out)
    assert taken == [load_text(C172X_TOML, "x").seed]  # the 2-worker run's own flight: pooled
    (c1, j1, o1), (c2, j2, o2) = runs[1], runs[2]
    assert c1 == c2 and c1 in (0, exits.FAILED)
    assert j1["verify"] == j2["verify"] and j1["verify"]["flights"] == 4
    assert any(j1["verify"]["flown_outages_s"])  # outages to compare
    assert j1 == j2  # the run's own summary, and the verification
    assert json.loads((o1 / "summary.json").read_text()) == json.loads(
        (o2 / "summary.json").read_text()
    )
    assert log_messages(o1 / "run.mcap") == log_messages(o2 / "run.mcap")
    assert read_log(o1 / "run.mcap").metadata == read_log(o2 / "run.mcap").metadata
    assert recording_rows(o1 / "run.rrd") == recording_rows(o2 / "run.rrd")


def test_a_pool_closed_while_it_flies_stops_its_workers() -> None:
    """Leaving the pool early (Ctrl-C, SIGTERM or an error in the run) kills the workers
    still flying and ends its thread, without waiting for the seeds left."""
    sc = _scenario()
    p = plan(sc)
    with verify_mod.SeedPool(200, 2) as pool:
        pool.start(p, sc, "c172x")
        track = pool.own_track()
        assert track.n > 0
        first = next(pool.results())
        assert first.seed > sc.seed
        pids = {first.pid}
    assert pool._thread is not None and not pool._thread.is_alive()
    for pid in pids:
        with pytest.raises(ProcessLookupError):  # killed and reaped
            os.kill(pid, 0)
