"""A sweep's figures as PNGs (matplotlib, the Agg backend; no display needed).

From the rows of a sweep (:class:`tether.sweep.Row`):

- ``length_vs_limit.png``: path length against ``tau_max`` per method, a panel per scenario
  (the paper's Fig. 4);
- ``gap_to_optimum.png``: each method's length over the continuous optimum (``exact``) at
  the same scenario and limit, in percent (the paper's Fig. 5; needs ``exact`` rows);
- ``flown_vs_planned.png``: flown against planned longest outage, one point per flight;
- ``pass_rate.png``: the share of flights that passed per limit and method, with its 95%
  Wilson interval.

Each figure is drawn only when the rows hold what it needs; :func:`write_all` returns the
files it wrote. Plans do not depend on the seed, so a plan's figures take one row per
``(scenario, limit, method)`` (the first).
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from tether.sweep import Row
from tether.verify import wilson_interval


def _plans(rows: Sequence[Row]) -> dict[tuple[str, float, str], Row]:
    out: dict[tuple[str, float, str], Row] = {}
    for r in rows:
        if r.ok and r.max_disconnect_s is not None:
            out.setdefault((r.scenario, r.max_disconnect_s, r.method), r)
    return out


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _panels(plt: Any, n: int) -> tuple[Any, list[Any]]:
    fig, axes = plt.subplots(1, n, figsize=(5.2 * n, 4.0), squeeze=False)
    return fig, list(axes[0])


def _label(ax: Any, title: str, xlabel: str, ylabel: str) -> None:
    ax.set_title(title)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)


def _save(fig: Any, path: Path) -> Path:
    fig.tight_layout()
    tmp = path.with_name(path.stem + ".tmp.png")
    fig.savefig(tmp, dpi=110)
    tmp.replace(path)
    return path


def length_vs_limit(rows: Sequence[Row], path: Path) -> Path | None:
    plans = _plans(rows)
    feasible = {k: r for k, r in plans.items() if r.feasible and r.planned_length_m}
    if not feasible:
        return None
    plt = _pyplot()
    scenarios = sorted({k[0] for k in feasible})
    methods = sorted({k[2] for k in feasible})
    fig, axes = _panels(plt, len(scenarios))
    for ax, sc in zip(axes, scenarios, strict=True):
        for m in methods:
            pts = sorted(
                (k[1], r.planned_length_m) for k, r in feasible.items() if k[::2] == (sc, m)
            )
            if pts:
                ax.plot(*zip(*pts, strict=True), marker="o", ms=3, label=m)
        _label(ax, sc, "tau_max (s)", "path length (m)")
    fig.suptitle("path length against the outage limit (the paper's Fig. 4)")
    out = _save(fig, path)
    plt.close(fig)
    return out


def gap_to_optimum(rows: Sequence[Row], path: Path) -> Path | None:
    plans = _plans(rows)
    best = {
        (k[0], k[1]): r.planned_length_m
        for k, r in plans.items()
        if k[2] == "exact" and r.feasible and r.planned_length_m
    }
    gaps: dict[tuple[str, str], list[tuple[float, float]]] = defaultdict(list)
    for (sc, tau, m), r in plans.items():
        opt = best.get((sc, tau))
        if m != "exact" and opt and r.feasible and r.planned_length_m:
            gaps[(sc, m)].append((tau, 100.0 * (r.planned_length_m / opt - 1)))
    if not gaps:
        return None
    plt = _pyplot()
    scenarios = sorted({k[0] for k in gaps})
    fig, axes = _panels(plt, len(scenarios))
    for ax, sc in zip(axes, scenarios, strict=True):
        for (s, m), pts in sorted(gaps.items()):
            if s == sc:
                ax.plot(*zip(*sorted(pts), strict=True), marker="o", ms=3, label=m)
        ax.axhline(0.0, color="k", lw=0.8)
        _label(ax, sc, "tau_max (s)", "length over exact (%)")
    fig.suptitle("gap to the continuous optimum (the paper's Fig. 5)")
    out = _save(fig, path)
    plt.close(fig)
    return out


def flown_vs_planned(rows: Sequence[Row], path: Path) -> Path | None:
    pts: dict[str, list[tuple[float, float]]] = defaultdict(list)
    for r in rows:
        if r.ok and r.flown and r.planned_longest_outage_s is not None:
            pts[r.method].append((r.planned_longest_outage_s, r.flown_longest_outage_s or 0.0))
    if not pts:
        return None
    plt = _pyplot()
    fig, (ax,) = _panels(plt, 1)
    top = max(max(max(a, b) for a, b in p) for p in pts.values())
    ax.plot([0, top], [0, top], color="k", lw=0.8, label="flown = planned")
    for m, p in sorted(pts.items()):
        ax.scatter(*zip(*p, strict=True), s=10, alpha=0.6, label=m)
    _label(
        ax,
        "flown against planned longest outage",
        "planned longest outage (s)",
        "flown longest outage (s)",
    )
    out = _save(fig, path)
    plt.close(fig)
    return out


def pass_rates(rows: Sequence[Row]) -> dict[tuple[str, str, float], tuple[int, int]]:
    """``(scenario, method, limit) -> (passed, flown)`` over the flown rows."""
    out: dict[tuple[str, str, float], list[int]] = defaultdict(lambda: [0, 0])
    for r in rows:
        if r.ok and r.flown and r.max_disconnect_s is not None:
            c = out[(r.scenario, r.method, r.max_disconnect_s)]
            c[0] += r.verdict == "pass"
            c[1] += 1
    return {k: (v[0], v[1]) for k, v in out.items()}


def pass_rate(rows: Sequence[Row], path: Path) -> Path | None:
    rates = pass_rates(rows)
    if not rates:
        return None
    plt = _pyplot()
    scenarios = sorted({k[0] for k in rates})
    methods = sorted({k[1] for k in rates})
    fig, axes = _panels(plt, len(scenarios))
    for ax, sc in zip(axes, scenarios, strict=True):
        for i, m in enumerate(methods):
            pts = sorted((k[2], v) for k, v in rates.items() if k[:2] == (sc, m))
            if not pts:
                continue
            shift = (i - (len(methods) - 1) / 2) * 0.12
            xs = [t + shift for t, _ in pts]
            ys = [k / n for _, (k, n) in pts]
            lo = [y - wilson_interval(k, n)[0] for y, (_, (k, n)) in zip(ys, pts, strict=True)]
            hi = [wilson_interval(k, n)[1] - y for y, (_, (k, n)) in zip(ys, pts, strict=True)]
            ax.errorbar(xs, ys, yerr=[lo, hi], marker="o", ms=3, capsize=2, label=m)
        ax.set_ylim(-0.05, 1.05)
        _label(ax, sc, "tau_max (s)", "flights that passed (95% Wilson interval)")
    fig.suptitle("pass rate per limit")
    out = _save(fig, path)
    plt.close(fig)
    return out


FIGURES = {
    "length_vs_limit.png": length_vs_limit,
    "gap_to_optimum.png": gap_to_optimum,
    "flown_vs_planned.png": flown_vs_planned,
    "pass_rate.png": pass_rate,
}


def write_all(
    rows: Sequence[Row], folder: Path, prefix: str = "", names: Sequence[str] = tuple(FIGURES)
) -> list[Path]:
    """Every figure of ``names`` the rows allow, as ``folder/<prefix><name>``."""
    written = []
    for name in names:
        draw = FIGURES[name]
        p = draw(rows, folder / f"{prefix}{name}")
        if p is not None:
            written.append(p)
    return written
