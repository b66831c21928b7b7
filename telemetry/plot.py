"""The review plot: the only module that imports ``matplotlib`` (no pyplot, no display).

Left: SNR against time (every station, the best, the ``S_min`` threshold) with outage spans
shaded. Right: the map with coverage disks, stations, the plan and the flown track coloured
by link state.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from scenarios.coverage import coverage_disks
from scenarios.errors import InputError
from telemetry.review import Review


def save_review_plot(review: Review, path: str | Path) -> None:
    """Write the review figure to ``path`` (format from its suffix, e.g. ``.png``)."""
    # a bare Figure (no pyplot): no global backend state is touched, nothing is displayed
    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

    trace, track = review.trace, review.track
    fig = Figure(figsize=(14, 6), layout="constrained")
    ax_snr, ax_map = fig.subplots(1, 2, gridspec_kw={"width_ratios": [3, 2]})
    t = trace.t_s
    # stations that served at some point get a coloured, labelled line; the rest stay grey
    served = set(np.unique(trace.serving_station[trace.connected]).tolist())
    for i, name in enumerate(trace.station_names):
        if i in served:
            ax_snr.plot(t, trace.snr_db[:, i], lw=0.9, alpha=0.85, label=name)
        else:
            ax_snr.plot(t, trace.snr_db[:, i], lw=0.5, color="0.75", alpha=0.6)
    ax_snr.plot(t, trace.best_snr_db, color="k", lw=1.6, label="best")
    ax_snr.axhline(trace.min_snr_db, color="tab:red", ls="--", lw=1.2, label="S_min")
    limit = review.verdict.max_disconnect_s
    labelled: set[bool] = set()
    for o in trace.outages:
        over = o.duration_s > limit
        ax_snr.axvspan(
            o.start_s,
            max(o.end_s, o.start_s + 1e-3),
            color="tab:red" if over else "tab:orange",
            alpha=0.25 if over else 0.15,
            lw=0,
            label=None if over in labelled else ("outage over tau_max" if over else "outage"),
        )
        labelled.add(over)
    finite = trace.best_snr_db[np.isfinite(trace.best_snr_db)]
    if len(finite):
        ax_snr.set_ylim(trace.min_snr_db - 25.0, max(float(np.max(finite)), trace.min_snr_db) + 5.0)
    ax_snr.set_xlabel("simulation time (s)")
    ax_snr.set_ylabel("SNR (dB)")
    ax_snr.set_title(
        f"{trace.model}: {len(trace.outages)} outage(s), longest {trace.longest_outage_s:.2f} s "
        f"(limit {limit:g} s) - {review.verdict.word}"
    )
    ax_snr.grid(alpha=0.3)
    ax_snr.legend(loc="lower left", fontsize=8, ncol=2)

    sc = review.scenario
    if sc is not None:
        drawn: set[tuple[float, float, float]] = set()
        for (x, y, r), st in zip(coverage_disks(sc), sc.stations, strict=True):
            if r > 0 and (x, y, r) not in drawn:  # co-sited sectors share one disk
                drawn.add((x, y, r))
                ax_map.add_patch(Circle((x, y), r, color="tab:cyan", alpha=0.15, lw=0))
                ax_map.add_patch(Circle((x, y), r, fill=False, color="tab:cyan", lw=0.8))
            ax_map.plot(st.x_m, st.y_m, "k^", ms=7)
        ax_map.plot(
            [0, sc.area.width_m, sc.area.width_m, 0, 0],
            [0, 0, sc.area.height_m, sc.area.height_m, 0],
            color="0.5",
            lw=0.8,
        )
    xy = track.pos_enu_m[:, :2]
    conn = trace.connected
    segs = np.stack([xy[:-1], xy[1:]], axis=1)
    seg_conn = conn[:-1] & conn[1:]
    ax_map.add_collection(
        LineCollection(
            list(segs),
            colors=np.where(seg_conn[:, None], [[0.1, 0.6, 0.2, 1]], [[0.85, 0.1, 0.1, 1]]),
            linewidths=2.5,
            zorder=3,
        )
    )
    ax_map.plot([], [], color="tab:green", lw=2.5, label="flown, connected")
    ax_map.plot([], [], color="tab:red", lw=2.5, label="flown, outage")
    if review.plan is not None and len(review.plan.waypoints_m):
        wp = review.plan.waypoints_m
        ax_map.plot(wp[:, 0], wp[:, 1], color="tab:blue", lw=1.0, ls="--", zorder=4, label="plan")
    ax_map.set_aspect("equal")
    ax_map.set_xlabel("east (m)")
    ax_map.set_ylabel("north (m)")
    ax_map.set_title("plan and flown track")
    ax_map.legend(loc="upper left", fontsize=8)
    try:
        fig.savefig(path, dpi=110)
    except (OSError, ValueError) as exc:
        raise InputError(f"--plot: cannot write {path}: {exc}") from None
