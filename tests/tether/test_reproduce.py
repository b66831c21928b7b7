"""``tether reproduce --quick``: a report whose claims table has a row per claim of the paper."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from tests.helpers import tether

#: The paper's claims (docs/problem.md, "What the paper reports", and eq. 6), each by words
#: its row must hold, written here independently of tether/reproduce.py.
CLAIMS = [
    ("Table I", "500 m"),
    ("Map 1", "stations overlap"),
    ("Map 1", "continuous connectivity exists"),
    ("Map 1", "less than 1%"),
    ("Map 1", "1.1%"),
    ("Map 1", "in between"),
    ("Map 2", "no two coverage areas overlap"),
    ("Map 2", "0 and 1 units"),
    ("Map 2", "sum of the area's sides"),
    ("Map 2", "obtains the optimal path"),
    ("Map 2", "neighbour only briefly"),
    ("Both maps", "7 to 10 units"),
    ("n_r = 3", "2%"),
    ("n_r = 6", "1%"),
    ("Sec. I", "within 1%"),
    ("Sec. VI", "more granularity"),
    ("eq. (6)", "X ="),
]
#: the claims the bundled maps were built to honour (the scenario files say how)
BUILT = {"stations overlap", "continuous connectivity exists", "no two coverage areas overlap"}


@pytest.fixture(scope="module")
def quick(
    tmp_path_factory: pytest.TempPathFactory,
) -> tuple[Path, subprocess.CompletedProcess[str]]:
    out = tmp_path_factory.mktemp("reproduce")
    r = tether("reproduce", "--quick", "--out", str(out), timeout=900)
    return out, r


def claim_rows(report: str) -> list[list[str]]:
    section = report.split("## The paper's claims", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in section.splitlines() if line.startswith("| ")]
    return [[c.strip() for c in line.strip("|").split("|")] for line in rows[1:]]  # no header


def test_the_report_has_a_row_per_claim(
    quick: tuple[Path, subprocess.CompletedProcess[str]],
) -> None:
    out, r = quick
    assert r.returncode == 0, r.stderr
    report = (out / "report.md").read_text()
    rows = claim_rows(report)
    assert len(rows) == len(CLAIMS)
    for where, words in CLAIMS:
        hits = [row for row in rows if where in (row[1] + row[2]) and words in row[2]]
        assert len(hits) == 1, (where, words)
    for row in rows:
        assert re.fullmatch(r"(yes|\*\*no\*\*)( \(map built for it\))?", row[5]), row
        assert re.search(r"\d", row[4]), row  # numbers measured
    for where, words in CLAIMS:
        if words in BUILT:
            row = next(r for r in rows if where in (r[1] + r[2]) and words in r[2])
            assert row[5] == "yes (map built for it)", row
    # measured against the maps' own figures (scenarios/paper/*.toml): 494 m coverage;
    # Map 1's continuous path is 3% over exact on the n_r = 3 grid, not under 1%
    assert "494.0 m" in next(r for r in rows if "500 m" in r[2])[4]
    assert next(r for r in rows if "less than 1%" in r[2])[5] == "**no**"
    # eq. (6) is the one the paper gets wrong: X ~ 1.2-1.4 sweeps, the DP needs tens
    eq6 = next(row for row in rows if "X =" in row[2])
    assert eq6[5] == "**no**"
    # the table printed is the one written
    assert sum(line.startswith("| ") for line in r.stdout.splitlines()) == len(CLAIMS) + 1


def test_the_report_shows_what_the_paper_could_not(
    quick: tuple[Path, subprocess.CompletedProcess[str]],
) -> None:
    out, _ = quick
    report = (out / "report.md").read_text()
    assert "smallest feasible tau_max" in report and "Wilson" in report
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", report)
    assert len(images) >= 6
    for name in images:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    flown = pq.read_table(out / "quick-flown-moderate" / "rows.parquet")
    # every method, both maps, 2 limits, 3 seeds
    assert flown.num_rows == 5 * 2 * 2 * 3
    assert set(flown.column("method").to_pylist()) == {
        "exact",
        "grid-exact",
        "paper-dp",
        "paper-dp:6",
        "flyable",
    }
