"""The review plot: the only module that imports ``matplotlib`` (Agg backend, no display).

Left: SNR against time (every station, the best, the ``S_min`` threshold) with outage spans
shaded. Right: the map with coverage disks, stations, the plan and the flown track coloured
by link state.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from planning.problem import coverage_disks
from scenarios.errors import InputError
from telemetry.review import Review


def save_review_plot(review: Review, path: str | Path) -> None:
    """Write the review figure to ``path`` (format from its suffix, e.g. ``.png``)."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle

    trace, track = review.trace, review.track
    fig, (ax_snr, ax_map) = plt.subplots(
        1, 2, figsize=(14, 6), gridspec_kw={"width_ratios": [3, 2]}, constrained_layout=True
    )
    t = trace.t_s
    for i, name in enumerate(trace.station_names):
        ax_snr.plot(t, trace.snr_db[:, i], lw=0.8, alpha=0.7, label=name)
    ax_snr.plot(t, trace.best_snr_db, color="k", lw=1.6, label="best")
    ax_snr.axhline(trace.min_snr_db, color="tab:red", ls="--", lw=1.2, label="S_min")
    limit = review.verdict.max_disconnect_s
    for j, o in enumerate(trace.outages):
        over = o.duration_s > limit
        ax_snr.axvspan(
            o.start_s,
            max(o.end_s, o.start_s + 1e-3),
            color="tab:red" if over else "tab:orange",
            alpha=0.25 if over else 0.15,
            lw=0,
            label=("outage over tau_max" if over else "outage") if j == 0 else None,
        )
    finite = trace.best_snr_db[np.isfinite(trace.best_snr_db)]
    if len(finite):
        lo = min(
            float(np.min(trace.snr_db)) if trace.snr_db.size else trace.min_snr_db, trace.min_snr_db
        )
        ax_snr.set_ylim(max(lo, trace.min_snr_db - 40.0) - 2.0, float(np.max(finite)) + 5.0)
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
        for (x, y, r), st in zip(coverage_disks(sc), sc.stations, strict=True):
            if r > 0:
                ax_map.add_patch(Circle((x, y), r, color="tab:cyan", alpha=0.15, lw=0))
                ax_map.add_patch(Circle((x, y), r, fill=False, color="tab:cyan", lw=0.8))
            ax_map.plot(st.x_m, st.y_m, "k^", ms=7)
        ax_map.plot(
            [0, sc.area.width_m, sc.area.width_m, 0, 0],
            [0, 0, sc.area.height_m, sc.area.height_m, 0],
            color="0.5",
            lw=0.8,
        )
    if review.plan is not None and review.plan.get("waypoints_m"):
        wp = np.asarray(review.plan["waypoints_m"], dtype=np.float64)
        ax_map.plot(wp[:, 0], wp[:, 1], color="tab:blue", lw=1.5, label="plan")
    xy = track.pos_enu_m[:, :2]
    conn = trace.connected
    ax_map.plot(xy[:, 0], xy[:, 1], color="0.6", lw=0.6)
    ax_map.scatter(xy[conn, 0], xy[conn, 1], s=2, color="tab:green", label="flown, connected")
    ax_map.scatter(xy[~conn, 0], xy[~conn, 1], s=3, color="tab:red", label="flown, outage")
    ax_map.set_aspect("equal")
    ax_map.set_xlabel("east (m)")
    ax_map.set_ylabel("north (m)")
    ax_map.set_title("plan and flown track")
    ax_map.legend(loc="upper left", fontsize=8)
    try:
        fig.savefig(path, dpi=110)
    except (OSError, ValueError) as exc:
        raise InputError(f"--plot: cannot write {path}: {exc}") from None
    finally:
        plt.close(fig)
