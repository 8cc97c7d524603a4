"""The paper's comparison figure from benchmark summaries: four panels against m.

(a) success rate with its Wilson 95 % interval, (b) planning time (median, IQR bars),
(c) total pushing length and (d) total path length (mean ± sd), one line per method.
matplotlib is imported only here, and through `Figure` rather than pyplot so that no
global backend is switched (the PNG is rendered by Agg).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

from relotamp.bench.summary import MethodSummary, Quality, ScenarioSummary, method_order

PNG_SIGNATURE = "relotamp report"
"""Written into the PNG's Software field, to recognise our own files when overwriting."""

MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*", "h", "<", ">")

# panel title, y label, value -> (y, low error, high error) or None when there is no point
Panel = tuple[str, str, Callable[[MethodSummary, Quality], tuple[float, float, float] | None]]


def _rate(g: MethodSummary, _q: Quality) -> tuple[float, float, float] | None:
    if g.runs == 0:
        return None
    lo, hi = g.success_ci
    r = g.success_rate
    return 100 * r, 100 * (r - lo), 100 * (hi - r)


def _time(_g: MethodSummary, q: Quality) -> tuple[float, float, float] | None:
    t = q.planning_time
    if t.n == 0:
        return None
    return t.median, t.median - t.q1, t.q3 - t.median


def _mean(attr: str) -> Callable[[MethodSummary, Quality], tuple[float, float, float] | None]:
    def get(_g: MethodSummary, q: Quality) -> tuple[float, float, float] | None:
        ms = getattr(q, attr)
        if ms.n == 0:
            return None
        sd = 0.0 if math.isnan(ms.sd) else ms.sd  # one success: a point without a bar
        return ms.mean, sd, sd

    return get


PANELS: tuple[Panel, ...] = (
    ("(a) success rate", "success rate (%)", _rate),
    ("(b) planning time", "planning time (s)", _time),
    ("(c) total pushing length", "pushing length (m)", _mean("pushing_length")),
    ("(d) total path length", "path length (m)", _mean("path_length")),
)


def _x_positions(scenarios: list[ScenarioSummary]) -> tuple[list[float], list[str] | None, str]:
    """x = m when every scenario has its own m; otherwise one slot per scenario, labelled."""
    ms = [s.n_objects for s in scenarios]
    if all(m is not None for m in ms) and len(set(ms)) == len(ms):
        return [float(m) for m in ms], None, "number of objects m"
    labels = [s.name if s.n_objects is None else f"{s.name}\n(m = {s.n_objects})" for s in scenarios]
    return [float(i) for i in range(len(scenarios))], labels, "scenario"


def comparison_figure(scenarios: list[ScenarioSummary], path: Path, common: bool = False) -> Path:
    """Write the four-panel comparison as PNG; `common` uses only the common successes."""
    from matplotlib.figure import Figure

    methods = method_order(g.method for s in scenarios for g in s.methods)
    xs, labels, xlabel = _x_positions(scenarios)
    gaps = [b - a for a, b in zip(sorted(xs), sorted(xs)[1:], strict=False) if b > a]
    step = 0.08 * (min(gaps) if gaps else 1.0)  # small sideways offset so bars do not overlap
    fig = Figure(figsize=(11, 8), layout="constrained")
    axes = fig.subplots(2, 2, squeeze=False).ravel()
    colours = [f"C{i % 10}" for i in range(len(methods))]
    handles = {}
    for ax, (title, ylabel, value) in zip(axes, PANELS, strict=True):
        ax.set_title(title, loc="left")
        ax.set_ylabel(ylabel)
        ax.set_xlabel(xlabel)
        ax.grid(True, alpha=0.3)
        for i, method in enumerate(methods):
            offset = (i - (len(methods) - 1) / 2) * step
            pts = []
            for x, s in zip(xs, scenarios, strict=True):
                g = next((g for g in s.methods if g.method == method), None)
                v = None if g is None else value(g, g.common if common else g.quality)
                if v is not None and all(math.isfinite(c) for c in v):
                    pts.append((x + offset, *v))
            if not pts:
                continue
            px, py, lo, hi = zip(*pts, strict=True)
            h = ax.errorbar(
                px,
                py,
                yerr=[lo, hi],
                color=colours[i],
                marker=MARKERS[i % len(MARKERS)],
                capsize=3,
                linewidth=1.5,
                linestyle="-" if labels is None else "none",  # lines only along m
                label=method,
            )
            handles.setdefault(method, h)
        if labels is not None:
            ax.set_xticks(xs, labels, fontsize=8)
        else:
            ax.set_xticks(sorted(set(xs)))
    axes[0].set_ylim(-5, 105)
    times = [v for s in scenarios for g in s.methods if (v := _time(g, g.common if common else g.quality))]
    positive = [t[0] for t in times if t[0] > 0]
    if positive and max(positive) / min(positive) > 100:
        axes[1].set_yscale("log")
    if handles:
        fig.legend(
            [handles[m] for m in methods if m in handles],
            [m for m in methods if m in handles],
            loc="outside lower center",
            ncol=min(len(handles), 6),
        )
    what = "common successes (instances every method solved)" if common else "successes"
    fig.suptitle(f"Times and lengths over {what}; success rate with Wilson 95 % interval", fontsize=11)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120, metadata={"Software": PNG_SIGNATURE})
    return path
