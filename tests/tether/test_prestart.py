"""``tether run --verify N --workers W`` and ``tether calibrate`` start their fork server from
a glance at the command line, before the command imports: only when their flights go to a
pool."""

from __future__ import annotations

import pytest

from tether.prestart import cpus, pool_wanted


@pytest.mark.parametrize(
    ("argv", "wanted"),
    [
        (["run", "paper/map2", "--verify", "20", "--workers", "2"], True),
        (["run", "--verify", "3", "--workers", "4", "--no-rrd"], True),
        (["run", "paper/map2", "--verify", "20", "--workers", "1"], False),
        (["run", "paper/map2", "--verify", "1", "--workers", "2"], False),
        (["run", "paper/map2", "--workers", "2"], False),  # no --verify
        (["run", "paper/map2", "--verify", "many"], False),  # the parser's to refuse
        (["plan", "paper/map2", "--verify", "20", "--workers", "2"], False),
        (["sweep", "--workers", "2"], False),
        (["calibrate", "--workers", "2", "--maps", "1"], True),
        (["calibrate", "--workers", "1"], False),
        (["run", "paper/map2", "--verify", "20", "--workers", "2", "--help"], False),
        ([], False),
    ],
)
def test_the_glance_reads_run_verify_workers(argv: list[str], wanted: bool) -> None:
    assert pool_wanted(argv) is wanted


def test_the_glance_prints_nothing(capsys: pytest.CaptureFixture[str]) -> None:
    assert not pool_wanted(["run", "x", "--verify", "2.5", "--workers", "2"])
    assert capsys.readouterr() == ("", "")  # the command's own parser says what is wrong


def test_the_default_worker_count_is_the_cpus() -> None:
    assert pool_wanted(["run", "x", "--verify", "5"]) is (cpus() > 1)
