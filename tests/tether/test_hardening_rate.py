"""The output rate never flips a verdict (issue 16): the link is measured on the track's
samples, so ``[flight] output_hz`` is bounded (1-200 Hz; at 0.1 Hz a failing flight passed)
and the same flight judged at 1 and 50 Hz gets the same verdict and longest outage."""

from __future__ import annotations

import pytest

from scenarios import library
from scenarios.errors import ScenarioError
from tether.cli import main
from tether.run import RunOptions, run


@pytest.mark.parametrize(
    ("method", "limit_s", "passes"),
    [("exact", 12.0, False), ("flyable", 12.0, True), ("exact", 9.0, False)],
)
def test_the_verdict_does_not_depend_on_the_output_rate(
    method: str, limit_s: float, passes: bool
) -> None:
    base = library.load("paper/map2").with_mission(max_disconnect_s=limit_s)
    verdicts = {}
    for hz in (1.0, 50.0):
        sc = base.with_changes("flight", output_hz=hz)
        s = run(sc, RunOptions(method=method, telemetry="inline")).summary
        verdicts[hz] = (s.passed, s.flown_longest_outage_s)
        assert s.passed is passes, (hz, s.reason)
    (p10, o10), (p50, o50) = verdicts[1.0], verdicts[50.0]
    assert p10 == p50
    assert abs(o10 - o50) < 0.01  # the same flight, measured 5 times as densely


@pytest.mark.parametrize("hz", ["0.1", "0.99", "200.5", "1e6", "1e8"])
def test_an_output_rate_outside_1_to_200_hz_is_one_line(
    hz: str, tmp_path, capsys: pytest.CaptureFixture
) -> None:
    text = library.load("paper/map1").text.replace("[flight]", "[flight]\noutput_hz = " + hz, 1)
    if "[flight]" not in text:
        text += f"\n[flight]\noutput_hz = {hz}\n"
    f = tmp_path / "s.toml"
    f.write_text(text)
    with pytest.raises(ScenarioError, match=r"flight.output_hz: must be >= 1 and <= 200 Hz"):
        library.load(str(f))
    assert main(["run", str(f), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "flight.output_hz" in err
