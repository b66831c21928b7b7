"""The stations' colours, one palette for every view of a run.

A station's colour follows from its index in the scenario (``[[stations]]`` order) alone, so
the same station has the same colour in every run of a scenario, in the review plot
(:mod:`telemetry.plot`) and in the rerun recording (:mod:`telemetry.rerun_log`) alike. The
colours are matplotlib's ``tab10`` with its grey swapped for an indigo (written out here, so
the recording needs no matplotlib); after ten stations they repeat.
"""

from __future__ import annotations

#: ``tab10`` (grey swapped) as 0..255 RGB
STATION_RGB8: tuple[tuple[int, int, int], ...] = (
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (57, 59, 121),  # tab10's grey would read as "no colour": tab20b's indigo instead
    (188, 189, 34),
    (23, 190, 207),
)


def station_rgb8(index: int) -> tuple[int, int, int]:
    """Station ``index``'s colour as 0..255 RGB."""
    return STATION_RGB8[index % len(STATION_RGB8)]


def station_rgb(index: int) -> tuple[float, float, float]:
    """Station ``index``'s colour as 0..1 RGB (matplotlib's form)."""
    r, g, b = station_rgb8(index)
    return (r / 255.0, g / 255.0, b / 255.0)
