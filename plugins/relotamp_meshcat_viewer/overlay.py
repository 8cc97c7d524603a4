"""The page's overlay: a legend (the scene's colours, `relotamp.scene.legend`), a metre
scale bar, an executed run's summary (`relotamp view --run`), and a top view that frames the room in the middle of the window at any size
(Meshcat's own resize keeps the left edge and stretches to the right, so the room sat in
the left half of a wide window).  Plain HTML, CSS and a small script reading the page's
JSON manifest; it needs no network."""

from __future__ import annotations

import html as html_lib
from typing import Any

STYLE = """
<style>
#relotamp-legend, #relotamp-scale { position: fixed; z-index: 10; font: 12px/1.35 sans-serif; color: #1a1a1a;
  background: rgba(255,255,255,0.88); border: 1px solid #ccc; border-radius: 4px; padding: 6px 8px; }
#relotamp-legend { left: 10px; top: 10px; max-width: 260px; }
#relotamp-legend .row { display: flex; align-items: center; gap: 6px; white-space: nowrap; }
#relotamp-legend .swatch { width: 18px; height: 11px; flex: none; box-sizing: border-box; }
#relotamp-scale { left: 10px; bottom: 10px; }
#relotamp-run { position: fixed; z-index: 10; font: 12px/1.35 sans-serif; color: #1a1a1a; right: 10px; bottom: 10px;
  max-width: 360px; background: rgba(255,255,255,0.88); border: 1px solid #c2189b; border-radius: 4px; padding: 6px 8px; }
#relotamp-run b { color: #c2189b; }
#relotamp-scale .bar { height: 6px; border: 2px solid #1a1a1a; border-top: none; box-sizing: border-box; }
</style>
"""

SCRIPT = """
<script>
(function () {
  const scene = JSON.parse(document.getElementById("relotamp-scene").textContent);
  const box = document.getElementById("relotamp-scale");
  const bar = box.querySelector(".bar"), label = box.querySelector(".label");
  const nice = [0.1, 0.2, 0.25, 0.5, 1, 2, 5, 10, 20, 50];
  const v = window.viewer;
  // fit the room's bounds to the window, centred; run before every render, so no frame
  // (nor a screenshot) shows Meshcat's left-anchored framing
  function fit() {
    const cam = v.camera, b = scene.camera;
    if (!cam || cam.type !== "OrthographicCamera" || b.mode !== "top") {
      box.style.display = "none";
      return;
    }
    const el = v.dom_element, w = el.offsetWidth, h = el.offsetHeight;
    if (!(w > 0 && h > 0)) return;
    const s = Math.max((b.xmax - b.xmin) / w, (b.ymax - b.ymin) / h);  // metres per pixel
    const cx = 0.5 * (b.xmin + b.xmax), cy = 0.5 * (b.ymin + b.ymax);
    const want = [cx - 0.5 * s * w, cx + 0.5 * s * w, cy + 0.5 * s * h, cy - 0.5 * s * h];
    const have = [cam.left, cam.right, cam.top, cam.bottom];
    if (want.some((x, i) => Math.abs(x - have[i]) > 1e-9)) {
      [cam.left, cam.right, cam.top, cam.bottom] = want;
      cam.updateProjectionMatrix();
    }
    const perPixel = s / (cam.zoom || 1);
    const metres = nice.find((m) => m / perPixel >= 80) || nice[nice.length - 1];
    bar.style.width = (metres / perPixel).toFixed(1) + "px";
    label.textContent = metres + " m";
    box.style.display = "";
  }
  if (!v) return;
  const render = v.render.bind(v);
  v.render = function () {
    fit();
    render();
  };
  window.addEventListener("resize", () => v.set_dirty());
  v.set_dirty();
})();
</script>
"""


def _swatch(entry: dict[str, Any]) -> str:
    colour, edge = html_lib.escape(entry["colour"]), html_lib.escape(entry.get("edge") or entry["colour"])
    if entry["kind"] == "patch":
        style = f"background:{colour};border:1px solid {edge}"
    elif entry["kind"] == "dashed":
        style = f"border:1.5px dashed {colour}"
    elif entry["kind"] == "line":
        style = f"height:3px;background:{colour}"
    else:
        style = f"width:10px;height:10px;border-radius:50%;background:{colour};border:1px solid {edge}"
    return f'<span class="swatch" style="{style}"></span>'


def run_box(run: dict[str, Any] | None) -> str:
    """A box (bottom right) that says how an executed run ended: outcome, reason, message,
    cross-track maximum, its length (the manifest's `run`)."""
    if not run:
        return ""
    esc = html_lib.escape
    ct = run.get("cross_track_max")
    rows = [
        f"<b>executed run</b> ({esc(str(run['record']))})",
        f"outcome: {esc(run['outcome'])} ({esc(run['reason'])})",
        esc(run["message"]),
        "cross-track max: " + ("-" if ct is None else f"{100 * ct:.2f} cm"),
        f"{run['duration']:.1f} s, {run['car_poses']} car poses, {run['commands']} commands"
        + (f", {run['replans']} re-plan(s)" if run.get("replans") else ""),
    ]
    return '<div id="relotamp-run">' + "".join(f"<div>{r}</div>" for r in rows if r) + "</div>"


def overlay_html(legend: list[dict[str, Any]], run: dict[str, Any] | None = None) -> str:
    """The overlay's markup for these legend entries (`LegendEntry.as_dict()`) and, given
    the manifest's `run`, the executed run's summary."""
    rows = "".join(f'<div class="row">{_swatch(e)}<span>{html_lib.escape(e["label"])}</span></div>' for e in legend)
    return (
        STYLE
        + f'<div id="relotamp-legend">{rows}</div>'
        + run_box(run)
        + '<div id="relotamp-scale" style="display:none"><div class="bar"></div><div class="label"></div></div>'
        + SCRIPT
    )
