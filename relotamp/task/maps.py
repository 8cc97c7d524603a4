"""ROS `map_server` occupancy maps (a YAML file and a PGM or PNG image) as fixed geometry.

The map's occupied cells become axis-aligned rectangles that cover them exactly (merged
along rows, then rows with the same span are stacked), so occupied space is never
under-covered; the image's extent becomes the room's boundary.  Cells that are neither
free nor occupied ("unknown", and in `scale` mode the grey values between the thresholds)
count as occupied: the robot must not plan through space nobody has seen.

The YAML's fields are those of ROS `map_server`: `image` (relative to the YAML), `resolution`
(m per cell), `origin` [x, y, yaw] (the lower-left cell's corner; yaw must be 0),
`occupied_thresh`, `free_thresh`, `negate` and `mode` (`trinary`, the default, `scale` or
`raw`).  Every problem is a `MapError` naming the file, the line and the field.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from relotamp import limits
from relotamp.errors import InputError

MODES = ("trinary", "scale", "raw")
#: rectangles are grown by this much (m) on every side, so that rounding of the cell
#: corners can never leave a sliver of an occupied cell uncovered
COVER_SLACK = 1e-9
#: the most cells a map image may have (16 megapixels: a 400 x 400 m map at 0.1 m)
MAX_MAP_CELLS = 16_000_000


class MapError(InputError):
    """A map that cannot be read: the message names the file, the line and the field."""


@dataclass(frozen=True)
class OccupancyMap:
    """A read map: `occupied` (rows, cols) with row 0 at the origin's y (the image flipped),
    and the rectangles (n, 4) of xmin, ymin, xmax, ymax (m) that cover its occupied cells."""

    path: str
    image: str
    resolution: float
    origin: tuple[float, float]
    occupied: np.ndarray = field(repr=False)
    rectangles: np.ndarray = field(repr=False)
    mode: str = "trinary"
    digest: str = ""

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        rows, cols = self.occupied.shape
        x0, y0 = self.origin
        return (x0, y0, x0 + cols * self.resolution, y0 + rows * self.resolution)


def _fail(path: Path, line: int | None, where: str, message: str) -> MapError:
    place = f"{path}:{line}" if line is not None else str(path)
    return MapError(f"{place}: {where}: {message}" if where else f"{place}: {message}")


def _line(doc: Any, key: str) -> int | None:
    try:
        return int(doc.lc.key(key)[0]) + 1
    except (AttributeError, KeyError, TypeError):
        return None


def _number(doc: Any, path: Path, key: str, default: float | None = None) -> float:
    value = doc.get(key, default)
    if value is None:
        raise _fail(path, None, key, "required field is missing")
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise _fail(path, _line(doc, key), key, f"must be a finite number, got {value!r}")
    return float(value)


def _settings(doc: Any, path: Path) -> dict[str, Any]:
    """The YAML's fields, each checked (the names and ranges of ROS map_server)."""
    if not isinstance(doc, dict):
        raise _fail(path, None, "", "a map file must be a mapping (ROS map_server YAML)")
    known = {"image", "resolution", "origin", "occupied_thresh", "free_thresh", "negate", "mode"}
    for key in doc:
        if key not in known:
            raise _fail(path, _line(doc, key), str(key), f"unknown field; a map has {', '.join(sorted(known))}")
    image = doc.get("image")
    if not isinstance(image, str) or not image:
        raise _fail(path, _line(doc, "image"), "image", "required: the name of the PGM or PNG image")
    res = _number(doc, path, "resolution")
    if res <= 0:
        raise _fail(path, _line(doc, "resolution"), "resolution", f"must be positive, got {res:g}")
    origin = doc.get("origin")
    bad = not isinstance(origin, list) or len(origin) != 3
    if bad or any(isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) for v in origin):
        raise _fail(path, _line(doc, "origin"), "origin", f"must be [x, y, yaw] (three numbers), got {origin!r}")
    if float(origin[2]) != 0.0:
        raise _fail(
            path, _line(doc, "origin"), "origin", f"yaw must be 0 (rotated maps are not supported), got {origin[2]}"
        )
    occ = _number(doc, path, "occupied_thresh", 0.65)
    free = _number(doc, path, "free_thresh", 0.196)
    for key, v in (("occupied_thresh", occ), ("free_thresh", free)):
        if not 0.0 <= v <= 1.0:
            raise _fail(path, _line(doc, key), key, f"must be in [0, 1], got {v:g}")
    if free > occ:
        raise _fail(path, _line(doc, "free_thresh"), "free_thresh", f"{free:g} is above occupied_thresh {occ:g}")
    negate = doc.get("negate", 0)
    if negate not in (0, 1) or (isinstance(negate, float)):
        raise _fail(path, _line(doc, "negate"), "negate", f"must be 0 or 1, got {negate!r}")
    mode = doc.get("mode", "trinary")
    if mode not in MODES:
        raise _fail(path, _line(doc, "mode"), "mode", f"unknown mode {mode!r}; known: {', '.join(MODES)}")
    return dict(image=image, res=res, origin=(float(origin[0]), float(origin[1])), occ=occ, free=free,
                negate=bool(negate), mode=mode)  # fmt: skip


def _pixels(image: Path, yaml_path: Path, line: int | None) -> tuple[np.ndarray, bytes]:
    """(rows, cols) grey values 0..255 of the image (Pillow reads PGM and PNG), and its bytes."""
    from PIL import Image, UnidentifiedImageError

    from relotamp.inputs import check_input_file

    try:
        check_input_file(image, "map image (PGM or PNG)")
    except InputError as exc:
        raise _fail(yaml_path, line, "image", str(exc)) from None
    raw = image.read_bytes()
    try:
        with Image.open(image) as img:
            if img.width * img.height > MAX_MAP_CELLS:
                raise _fail(yaml_path, line, "image", f"{img.width} x {img.height} cells; the most is {MAX_MAP_CELLS}")
            if img.mode not in ("1", "L", "LA", "P", "RGB", "RGBA", "I", "I;16"):
                raise _fail(yaml_path, line, "image", f"unsupported image mode {img.mode}")
            grey = np.asarray(img.convert("L"), dtype=np.float64)
    except (UnidentifiedImageError, OSError, SyntaxError, ValueError) as exc:
        raise _fail(yaml_path, line, "image", f"{image}: not a readable PGM/PNG image ({exc})") from None
    if grey.size == 0:
        raise _fail(yaml_path, line, "image", f"{image}: the image is empty")
    return grey, raw


def occupied_cells(grey: np.ndarray, s: dict[str, Any]) -> np.ndarray:
    """(rows, cols) bool in image order: occupied, or not known to be free (conservative).
    Occupancy p = (255 - value) / 255, or value / 255 with `negate` (map_server's rule);
    `raw` mode reads the value itself as a percentage (over 100: unknown)."""
    if s["mode"] == "raw":
        return ~(grey <= s["free"] * 100.0)
    p = grey / 255.0 if s["negate"] else (255.0 - grey) / 255.0
    return ~(p < s["free"])  # occupied (p > occupied_thresh) and every value in between


def merge_cells(occupied: np.ndarray) -> np.ndarray:
    """(n, 4) integer rectangles c0, r0, c1, r1 (half-open) covering exactly the True cells.

    Written here because no dependency does it: shapely's union of the cells gives one
    non-convex polygon with holes, while the collision checks want few convex pieces.  Runs
    of each row, then runs with the same span in consecutive rows are stacked."""
    open_runs: dict[tuple[int, int], int] = {}
    out: list[tuple[int, int, int, int]] = []
    rows = occupied.shape[0]
    for r in range(rows + 1):
        runs: set[tuple[int, int]] = set()
        if r < rows:
            row = np.concatenate([[False], occupied[r], [False]]).astype(np.int8)
            edges = np.flatnonzero(np.diff(row))
            runs = {(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True)}
        for span in [s for s in open_runs if s not in runs]:
            out.append((span[0], open_runs.pop(span), span[1], r))
        for span in runs:
            open_runs.setdefault(span, r)
    return np.array(sorted(out, key=lambda t: (t[1], t[0])), dtype=np.int64).reshape(-1, 4)


def read_map(path: str | Path) -> OccupancyMap:
    """Read a ROS map (see the module docstring); every problem is a `MapError`."""
    from relotamp.inputs import read_text_input
    from relotamp.task.loader import parse_document

    path = Path(path)
    try:
        doc = parse_document(read_text_input(path, "map file (ROS map_server YAML)"), str(path))
    except InputError as exc:
        raise MapError(str(exc)) from None
    s = _settings(doc, path)
    grey, raw = _pixels(path.parent / s["image"], path, _line(doc, "image"))
    occupied = occupied_cells(grey, s)[::-1]  # image row 0 is the top (largest y)
    cells = merge_cells(occupied)
    lim = limits.current()
    if len(cells) > lim.max_objects:
        raise _fail(path, _line(doc, "image"), "image", limits.limit_error(
            "the number of merged occupied rectangles", len(cells), "max_objects", lim.max_objects))  # fmt: skip
    res, (x0, y0) = s["res"], s["origin"]
    rect = np.column_stack(
        [x0 + cells[:, 0] * res, y0 + cells[:, 1] * res, x0 + cells[:, 2] * res, y0 + cells[:, 3] * res]
    )
    rect += np.array([-COVER_SLACK, -COVER_SLACK, COVER_SLACK, COVER_SLACK])
    settings = repr(sorted((k, v) for k, v in s.items() if k != "image")).encode()
    digest = hashlib.sha256(raw + settings).hexdigest()
    image = str(path.parent / s["image"])
    return OccupancyMap(str(path), image, res, (x0, y0), occupied, rect.reshape(-1, 4), s["mode"], digest)


def map_document(occ: OccupancyMap, prefix: str = "map") -> dict[str, Any]:
    """The map's geometry written out as task-file fields: `workspace.boundary` (its extent)
    and one `obstacles` entry per merged rectangle (pose at its centre, its vertices around
    it), so a map can be turned into an editable task (`relotamp import-map -o`)."""
    x0, y0, x1, y1 = occ.bounds
    obstacles = []
    # clipped to the extent: the slack beyond it is wall anyway, and obstacles must lie inside
    rects = np.clip(occ.rectangles, [x0, y0, x0, y0], [x1, y1, x1, y1])
    for i, (a, b, c, d) in enumerate(rects.tolist()):
        cx, cy, hx, hy = 0.5 * (a + c), 0.5 * (b + d), 0.5 * (c - a), 0.5 * (d - b)
        verts = [
            [round(hx, 9), round(-hy, 9)],
            [round(hx, 9), round(hy, 9)],
            [round(-hx, 9), round(hy, 9)],
            [round(-hx, 9), round(-hy, 9)],
        ]
        obstacles.append(
            {"name": f"{prefix}{i}", "pose": [round(cx, 9), round(cy, 9), 0], "shape": {"vertices": verts}}
        )
    boundary = [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
    return {"workspace": {"boundary": boundary}, "obstacles": obstacles}


_CACHE: dict[tuple[str, int, int], tuple[tuple[int, int], OccupancyMap]] = {}


def _stamp(path: Path) -> tuple[int, int]:
    st = path.stat()
    return st.st_mtime_ns, st.st_size


def read_map_cached(path: str | Path) -> OccupancyMap:
    """`read_map`, remembered per file (path, size and modification time of the YAML and of
    its image): loading a task checks it and then builds it, and the planner, verifier and
    views all ask again."""
    path = Path(path)
    try:
        key = (str(path.resolve()), *_stamp(path))
        found = _CACHE.get(key)
        if found is not None and _stamp(Path(found[1].image)) == found[0]:
            return found[1]
    except OSError:
        return read_map(path)  # read_map says what is wrong
    occ = read_map(path)
    if len(_CACHE) > 32:
        _CACHE.clear()
    _CACHE[key] = (_stamp(Path(occ.image)), occ)
    return occ
