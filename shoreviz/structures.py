"""Line-charted structures (piers, jetties, breakwaters): what a photo shows of them.

A harbour ENC charts most piers as one SLCONS *line*, but a photo shows a structure
metres wide: two parallel edges, neither on the charted line. Matching the centre line
pulls the solution onto one of the sides. The ``two-sided`` model (default) replaces
each line-charted structure that does not lie on the land border by its two sides at
+-w/2, with w from the chart's HORWID where encoded, else a nominal width for its
CATSLC. Structures on the land border (quay faces) and polygon-charted structures stay
as they are. ``centre`` keeps the charted lines (the paper's behaviour).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from shapely.geometry import LineString
from shapely.ops import unary_union

STRUCTURE_MODELS = ("two-sided", "centre")

# Nominal widths (m) of line-charted structures by S-57 CATSLC (1 breakwater, 2 groyne,
# 3 mole, 4 pier, 5 promenade pier, 6 wharf, 7 training wall); others DEFAULT.
NOMINAL_WIDTH_M = {1: 6.0, 2: 3.0, 3: 8.0, 4: 3.0, 5: 4.0, 6: 5.0, 7: 3.0}
DEFAULT_WIDTH_M = 2.5
ON_BORDER_TOLERANCE_M = 1.0
# A nominal width is only a guess (real piers of one category differ by tens of percent):
# each modelled side is uncertain by this fraction of the width. The search uses such
# points only at levels whose radius exceeds that uncertainty (see search.py).
NOMINAL_SIDE_UNCERTAINTY = 0.15
CHART_SIDE_UNCERTAINTY = 0.05


@dataclass(frozen=True)
class StructureWidth:
    index: int  # index of the feature in the shoreline
    catslc: int | None
    width_m: float
    source: str  # "chart" (HORWID) or "nominal"

    def as_dict(self) -> dict:
        return {"feature": self.index, "catslc": self.catslc, "width_m": self.width_m, "source": self.source}


def _int(v):
    try:
        return int(v)
    except (TypeError, ValueError):
        return None


def model_structures(features, lines_enu: list[np.ndarray], land_borders_enu: list, model: str = "two-sided"
                     ) -> tuple[list[np.ndarray], list[float], list[StructureWidth]]:
    """Shoreline polylines (local metres) with line-charted structures replaced by their sides.

    ``features``: the shoreline's features (for attributes), parallel to ``lines_enu``;
    ``land_borders_enu``: extra border lines (e.g. LNDARE outlines) in local metres.
    Returns the polylines, each one's position uncertainty (m; 0 for charted lines) and
    the widths used.
    """
    if model not in STRUCTURE_MODELS:
        raise ValueError(f"structure model must be one of {STRUCTURE_MODELS}, not {model!r}")
    if model == "centre":
        return list(lines_enu), [0.0] * len(lines_enu), []
    is_struct = [(_int(f.attributes.get("CATSLC")) is not None or f.feature == "SLCONS") and not f.from_polygon
                 for f in features]
    border_parts = [LineString(ln[:, :2]) for ln, s in zip(lines_enu, is_struct) if not s and len(ln) >= 2]
    border_parts += [b for b in land_borders_enu if not b.is_empty]
    border = unary_union(border_parts) if border_parts else None
    zone = border.buffer(ON_BORDER_TOLERANCE_M) if border is not None else None
    out, unc, widths = [], [], []
    for i, (f, ln, s) in enumerate(zip(features, lines_enu, is_struct)):
        if not s or len(ln) < 2:
            out.append(ln)
            unc.append(0.0)
            continue
        g = LineString(ln[:, :2])
        if zone is not None and g.length > 0 and g.intersection(zone).length / g.length > 0.5:
            out.append(ln)  # a quay face on the land border: one edge
            unc.append(0.0)
            continue
        cat = _int(f.attributes.get("CATSLC"))
        hw = f.attributes.get("HORWID")
        try:
            hw = float(hw)
        except (TypeError, ValueError):
            hw = None
        if hw is not None and hw > 0:
            w, src = hw, "chart"
        else:
            w, src = NOMINAL_WIDTH_M.get(cat, DEFAULT_WIDTH_M), "nominal"
        widths.append(StructureWidth(i, cat, float(w), src))
        side_unc = w * (CHART_SIDE_UNCERTAINTY if src == "chart" else NOMINAL_SIDE_UNCERTAINTY)
        z = float(ln[0, 2])
        for side in (w / 2.0, -w / 2.0):
            off = g.offset_curve(side, join_style="mitre", mitre_limit=3.0)
            for part in getattr(off, "geoms", [off]):
                xy = np.asarray(part.coords)
                if len(xy) >= 2:
                    out.append(np.column_stack([xy, np.full(len(xy), z)]))
                    unc.append(side_unc)
    return out, unc, widths
