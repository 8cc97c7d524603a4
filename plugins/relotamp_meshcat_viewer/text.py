"""Text labels as flat triangle meshes (Meshcat has no text object).

The glyph outlines come from matplotlib's `TextPath` (its bundled DejaVu Sans font), are
filled with the even-odd rule (so the holes of "b", "g", "0" stay open) and triangulated
with shapely's constrained Delaunay triangulation.  The result is real text in the 3-D
scene, readable from above at any zoom, and it survives the self-contained HTML export.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np


@lru_cache(maxsize=256)
def text_triangles(text: str, height: float = 0.08) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (N, 2), faces (M, 3)) of `text` with cap height about `height` m, centred
    horizontally on x = 0 with its baseline at y = 0.  Empty arrays for blank text."""
    import shapely
    from matplotlib.font_manager import FontProperties
    from matplotlib.textpath import TextPath
    from shapely.geometry import Polygon

    empty = (np.zeros((0, 2)), np.zeros((0, 3), dtype=np.int32))
    if not text.strip():
        return empty
    path = TextPath((0.0, 0.0), text, size=1.0, prop=FontProperties(family="DejaVu Sans"))
    shape = None
    for ring in path.to_polygons(closed_only=True):
        if len(ring) < 4:
            continue
        poly = Polygon(ring).buffer(0)
        if poly.is_empty:
            continue
        shape = poly if shape is None else shape.symmetric_difference(poly)  # even-odd fill
    if shape is None or shape.is_empty:
        return empty
    scale = height / 0.73  # DejaVu's cap height is ~0.73 em
    xmin, _, xmax, _ = shape.bounds
    verts: list[tuple[float, float]] = []
    index: dict[tuple[float, float], int] = {}
    faces: list[tuple[int, int, int]] = []
    for tri in shapely.get_parts(shapely.constrained_delaunay_triangles(shape)):
        corners = list(tri.exterior.coords)[:3]
        ids = []
        for x, y in corners:
            key = (round((x - 0.5 * (xmin + xmax)) * scale, 9), round(y * scale, 9))
            if key not in index:
                index[key] = len(verts)
                verts.append(key)
            ids.append(index[key])
        faces.append(tuple(ids))
    return np.array(verts, dtype=float), np.array(faces, dtype=np.int32)
