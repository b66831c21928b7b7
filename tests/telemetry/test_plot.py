"""The review plot's figure, inspected: station colours (the palette, the recording's, the
same whatever served), the strongest station drawn even when it never served, and the map
zoomed to the route with station names, start and finish."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from matplotlib.colors import to_rgb
from rerun.chunk import RrdReader

from telemetry.palette import station_rgb, station_rgb8
from telemetry.plot import review_figure, route_bounds
from telemetry.review import Review, review_log


@pytest.fixture(scope="module")
def review(run_dir) -> Review:
    return review_log(run_dir[1] / "run.mcap")


def _line_of(fig, trace, i: int):
    (line,) = [
        ln
        for ln in fig.axes[0].get_lines()
        if len(ln.get_ydata()) == trace.n
        and np.array_equal(ln.get_ydata(), trace.snr_db[:, i], equal_nan=True)
    ]
    return line


def test_station_colours_are_the_palettes_and_the_recordings(run_dir, review: Review) -> None:
    fig = review_figure(review)
    trace = review.trace
    colours = [to_rgb(_line_of(fig, trace, i).get_color()) for i in range(len(trace.station_names))]
    assert colours == [station_rgb(i) for i in range(len(colours))]
    assert len(set(colours)) == len(colours)
    # the recording's SNR series: the same colours, packed 0xRRGGBBAA
    (rows,) = [
        c.to_record_batch().column("SeriesLines:colors").to_pylist()[0]
        for c in RrdReader(run_dir[1] / "run.rrd").store().stream()
        if c.entity_path == "/snr/stations" and c.is_static
    ]
    unpacked = [((v >> 24) & 255, (v >> 16) & 255, (v >> 8) & 255) for v in rows]
    assert unpacked == [station_rgb8(i) for i in range(len(colours))]
    assert [tuple(round(255 * c) for c in rgb) for rgb in colours] == unpacked


def _with_best(review: Review, k: int) -> Review:
    """``review`` with station ``k`` made the strongest over the first fifth of the flight,
    which it never serves."""
    tr = review.trace
    snr = tr.snr_db.copy()
    stretch = slice(0, tr.n // 5)
    snr[stretch, k] = np.nanmax(snr[stretch], axis=1) + 3.0
    best = np.argmax(snr, axis=1)
    serving = np.where(tr.serving_station == k, (k + 1) % len(tr.station_names), tr.serving_station)
    trace = dataclasses.replace(
        tr, snr_db=snr, best_station=best, best_snr_db=snr.max(axis=1), serving_station=serving
    )
    return dataclasses.replace(review, trace=trace)


def test_the_strongest_station_is_drawn_even_if_it_never_served(review: Review) -> None:
    k = 2
    r = _with_best(review, k)
    assert not np.any(r.trace.serving_station[r.trace.connected] == k)
    assert np.any(r.trace.best_station == k)
    line = _line_of(review_figure(r), r.trace, k)
    name = r.trace.station_names[k]
    assert line.get_label() == f"{name} (strongest, never served)"
    assert to_rgb(line.get_color()) == station_rgb(k)  # its own colour, whatever served
    assert line.get_linewidth() >= 1.0
    # a station neither serving nor strongest: faint, unnamed, still its colour
    quiet = dataclasses.replace(
        r.trace,
        serving_station=np.where(r.trace.serving_station == 0, 1, r.trace.serving_station),
        best_station=np.where(r.trace.best_station == 0, 1, r.trace.best_station),
    )
    faint = _line_of(review_figure(dataclasses.replace(r, trace=quiet)), quiet, 0)
    assert faint.get_label().startswith("_") and to_rgb(faint.get_color()) == station_rgb(0)


def test_the_map_is_zoomed_to_the_route(review: Review) -> None:
    fig = review_figure(review)
    ax = fig.axes[1]
    xy = review.track.pos_enu_m[:, :2]
    assert review.plan is not None
    wp = np.asarray(review.plan.waypoints_m)
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    (bx0, bx1), (by0, by1) = route_bounds(np.vstack([xy, wp]))
    assert (x0, x1, y0, y1) == pytest.approx((bx0, bx1, by0, by1))  # the route's, not the area's
    route = np.vstack([xy, wp])
    assert np.all((route[:, 0] > x0) & (route[:, 0] < x1) & (route[:, 1] > y0) & (route[:, 1] < y1))
    # tight: the route spans most of the view's width
    span = route[:, 0].max() - route[:, 0].min()
    assert span >= 0.8 * (x1 - x0)
    labels = {t.get_text() for t in ax.texts}
    assert labels == set(review.trace.station_names)  # every station named
    markers = {ln.get_label(): ln for ln in ax.get_lines()}
    np.testing.assert_allclose(np.ravel(markers["start"].get_xydata()), wp[0])
    np.testing.assert_allclose(np.ravel(markers["finish"].get_xydata()), wp[-1])


def test_route_bounds_are_a_padded_square() -> None:
    (x0, x1), (y0, y1) = route_bounds(np.array([[0.0, 0.0], [1000.0, 0.0]]))
    assert x1 - x0 == pytest.approx(y1 - y0) == pytest.approx(1000.0 + 2 * 150.0)
    (x0, x1), (y0, y1) = route_bounds(np.array([[0.0, 0.0], [10_000.0, 5_000.0]]))
    assert (x0, x1) == pytest.approx((-800.0, 10_800.0)) and (y0 + y1) / 2 == pytest.approx(2500.0)
