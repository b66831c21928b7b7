"""The flight loop's tracks, byte for byte: this tree's against another revision's, or a file.

Usage::

    .venv/bin/python benchmarks/flight_tracks.py --against main
    .venv/bin/python benchmarks/flight_tracks.py --save digests.json
    .venv/bin/python benchmarks/flight_tracks.py --check digests.json

A change to the flight loop made for speed must not change a flight. This flies a set of
cases, each with several seeds (the disturbances, the GNSS model, the output rates, the
planted faults, the three airframes, the long zigzag of Map 2 at tau_max = 2 s, a time
limit), and keeps a SHA-256 digest of every array of each :class:`~flightsim.track.FlownTrack`
(its bytes, dtype and shape) with its status, reason and scalars. ``--against REV`` exports
``REV`` (``git archive``) to a temporary folder, runs this script from there (so the
flight code is ``REV``'s, the interpreter and JSBSim this one's) and compares its digests
with this tree's; ``--save`` and ``--check`` do the same through a file (digests depend on
the JSBSim build and the processor's floating point: compare on one machine). The script
exits 1 and names every case, seed and field that differs.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
import sys
import tempfile
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import flightsim  # noqa: E402
from flightsim.simulate import Fault, FlyOptions, fly  # noqa: E402
from flightsim.track import FlownTrack  # noqa: E402
from planning import plan  # noqa: E402
from scenarios import library  # noqa: E402
from scenarios.model import Scenario  # noqa: E402

SEEDS = (0, 1, 2)


@dataclass(frozen=True)
class Case:
    label: str
    scenario: Scenario
    options: FlyOptions = FlyOptions()


def cases() -> list[Case]:
    """The flights compared (each flown with every seed of :data:`SEEDS`)."""
    m2 = library.load("paper/map2")
    windy = m2.with_changes(
        "flight", wind_mps=(6.0, -4.0), turbulence="moderate", gust_mps=5.0, gust_interval_s=8.0
    )
    quad = m2.with_changes("uav", airframe="quad", speed_mps=20.0).with_mission(
        max_disconnect_s=30.0
    )
    return [
        Case("c172x", m2),
        Case("c172x wind+turbulence+gusts", windy),
        Case(
            "c172x gnss dropouts 10 Hz biased",
            m2.with_changes(
                "gnss",
                rate_hz=10.0,
                bias_m=(1.0, -0.5, 2.0),
                dropout_rate_per_min=3.0,
                dropout_duration_s=4.0,
            ),
        ),
        Case("c172x output 7 Hz", m2.with_changes("flight", output_hz=7.0)),
        Case("c172x output 1 Hz", m2.with_changes("flight", output_hz=1.0)),
        Case("c172x output 50 Hz", windy.with_changes("flight", output_hz=50.0)),
        Case("c172x sim 100 Hz", m2, FlyOptions(sim_hz=100.0)),
        Case("c172x tau=2s", m2.with_mission(max_disconnect_s=2.0)),
        Case("c172x time limit 15 s", m2, FlyOptions(time_limit_s=15.0)),
        Case("c172x dive", m2, FlyOptions(fault=Fault("dive", at_s=20.0))),
        Case("c172x engine-out", m2, FlyOptions(fault=Fault("engine-out", at_s=20.0))),
        Case("c172x nan", m2, FlyOptions(fault=Fault("nan", at_s=20.0))),
        Case(
            "c310 65 m/s wind+turbulence",
            windy.with_changes("uav", airframe="c310", speed_mps=65.0),
        ),
        Case("quad 20 m/s", quad),
        Case(
            "quad wind+gusts, output 7 Hz",
            quad.with_changes("flight", wind_mps=(4.0, 3.0), gust_mps=4.0, output_hz=7.0),
        ),
        Case("quad dive", quad, FlyOptions(fault=Fault("dive", at_s=15.0))),
    ]


def _digest(a: np.ndarray) -> str:
    a = np.ascontiguousarray(a)
    h = hashlib.sha256(f"{a.dtype.str}{a.shape}".encode())
    h.update(a.tobytes())
    return h.hexdigest()[:24]


def track_digest(track: FlownTrack) -> dict[str, str]:
    """Every field of ``track``: arrays as digests, the rest as their ``repr``."""
    out = {}
    for f in fields(track):
        v = getattr(track, f.name)
        out[f.name] = _digest(v) if isinstance(v, np.ndarray) else repr(v)
    return out


def digests(only: str | None = None) -> dict[str, dict[str, str]]:
    """``{"case / seed": {field: digest}}`` of every case and seed."""
    out: dict[str, dict[str, str]] = {}
    plans: dict[int, object] = {}
    for case in cases():
        if only is not None and only not in case.label:
            continue
        sc = case.scenario
        key = id(sc)
        p = plans.get(key)
        if p is None:
            p = plans[key] = plan(sc)
        for seed in SEEDS:
            track = fly(p, sc, case.options, np.random.default_rng(seed))  # type: ignore[arg-type]
            out[f"{case.label} / seed {seed}"] = track_digest(track)
            print(f"  {case.label} / seed {seed}: {track.status}, {track.n} samples", flush=True)
    return out


def compare(ref: dict[str, dict[str, str]], new: dict[str, dict[str, str]]) -> list[str]:
    """Lines naming every flight and field that differs (none: the same tracks)."""
    diffs = []
    for key in sorted(set(ref) | set(new)):
        if key not in ref or key not in new:
            diffs.append(f"{key}: flown in one run only")
            continue
        bad = [
            f for f in sorted(set(ref[key]) | set(new[key])) if ref[key].get(f) != new[key].get(f)
        ]
        if bad:
            diffs.append(f"{key}: differs in {', '.join(bad)}")
    return diffs


def _against(rev: str, only: str | None) -> dict[str, dict[str, str]]:
    """The digests of ``rev``'s flight code (run from an export of it)."""
    with tempfile.TemporaryDirectory(prefix="tether-tracks-") as tmp:
        archive = subprocess.run(
            ["git", "-C", str(ROOT), "archive", rev], check=True, capture_output=True
        ).stdout
        subprocess.run(["tar", "-x", "-C", tmp], input=archive, check=True)
        out = Path(tmp) / "digests.json"
        script = Path(tmp) / "benchmarks" / "flight_tracks.py"
        if not script.exists():  # an older revision: this script, run over its code
            script.write_text(Path(__file__).read_text(encoding="utf-8"), encoding="utf-8")
        cmd = [sys.executable, str(script), "--save", str(out)]
        if only:
            cmd += ["--only", only]
        print(f"{rev}:", flush=True)
        subprocess.run(cmd, check=True, cwd=tmp)
        return dict(json.loads(out.read_text(encoding="utf-8")))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--against", metavar="REV", help="compare with this git revision's tracks")
    g.add_argument("--save", type=Path, metavar="FILE", help="write this tree's digests")
    g.add_argument("--check", type=Path, metavar="FILE", help="compare with saved digests")
    ap.add_argument("--only", help="only the cases whose label contains this")
    args = ap.parse_args(argv)
    here = Path(flightsim.__file__).resolve().parent.parent
    if here != ROOT:
        print(f"error: flightsim imported from {here}, not {ROOT}", file=sys.stderr)
        return 2
    ref = None
    if args.against:
        ref = _against(args.against, args.only)
    elif args.check:
        ref = json.loads(args.check.read_text(encoding="utf-8"))
    print(f"{ROOT}:", flush=True)
    new = digests(args.only)
    if args.save:
        args.save.write_text(json.dumps(new, indent=1, sort_keys=True), encoding="utf-8")
        return 0
    assert ref is not None
    if args.only:  # the flights of the cases asked for
        ref = {k: v for k, v in ref.items() if args.only in k.rsplit(" / ", 1)[0]}
    diffs = compare(ref, new)
    for line in diffs:
        print(f"DIFFERENT: {line}")
    n = len(new)
    print(f"{n - len(diffs)} of {n} flights byte-identical" if not diffs else "tracks differ")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
