"""Line-charted structures (piers, jetties, breakwaters): what a photo shows of them.

A harbour ENC charts most piers as one SLCONS *line*, but a photo shows a structure
metres wide: two parallel edges, neither on the charted line. Matching the centre line
pulls the solution onto one of the sides. The ``two-sided`` model (default) replaces
each line-charted structure that does not lie on the land border by its two sides at
+-w/2. Structures on the land border (quay faces) and polygon-charted structures stay
as they are; ``centre`` keeps the charted lines (the paper's behaviour).

The width w comes from the chart's HORWID where it is encoded. Otherwise it is
*estimated from the photo* during the search (:class:`WidthFit`): at the current best
angles, a 1-D search over widths within bounds for the structure's CATSLC scores both
sides against the edge distance field (a truncated quadratic, tolerance = the level's
radius). Until the radius is small enough for that to be meaningful, the nominal width
of the CATSLC is used, with an uncertainty that keeps those sides out of fine levels.

Both sides must agree: an edge found on one side only (a boat moored alongside, a
neighbouring pier) does not make a width; a width is accepted only when at least
``min_support`` of the side samples in view have an edge within the tolerance.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, replace

import numpy as np
from shapely.geometry import LineString
from shapely.ops import unary_union

from ..cameras.base import CameraModel
from ..cameras.pose import ATTITUDE, pixels_at
from ..geo.projection import ShorePoints, densify
from ..matcher.score import lookup_distance
from .params import STRUCTURE_MODELS, WidthParams

# S-57 CATSLC: 1 breakwater, 2 groyne, 3 mole, 4 pier, 5 promenade pier, 6 wharf, 7 training wall,
# 8 rip rap, 9 revetment, 10 sea wall, 11 landing steps, 12 ramp, 13 slipway, 14 fender,
# 15 solid face wharf, 16 open face wharf, 17 log ramp.
# Faces (wharves, sea walls, revetments, rip rap) are one land/water edge wherever they lie;
# the others stand out into the water with two sides.
SINGLE_EDGE_CATSLC = frozenset({6, 8, 9, 10, 15, 16})
# Nominal widths (m): the starting guess, and the width used where the photo cannot tell.
NOMINAL_WIDTH_M = {1: 6.0, 2: 3.0, 3: 8.0, 4: 3.0, 5: 4.0, 7: 3.0, 11: 2.0, 12: 5.0, 13: 6.0, 14: 1.5, 17: 5.0}
DEFAULT_WIDTH_M = 3.0
# Bounds of the width search (m), generous: they only keep the search off absurd answers.
WIDTH_BOUNDS_M = {1: (2.0, 30.0), 2: (1.0, 10.0), 3: (3.0, 30.0), 4: (1.0, 15.0), 5: (2.0, 15.0),
                  7: (1.0, 10.0), 11: (1.0, 8.0), 12: (2.0, 15.0), 13: (2.0, 20.0), 14: (0.5, 5.0), 17: (2.0, 15.0)}
DEFAULT_WIDTH_BOUNDS_M = (1.0, 15.0)
ON_BORDER_TOLERANCE_M = 1.0
# A nominal width is only a guess (real piers of one category differ by tens of percent):
# each modelled side is uncertain by this fraction of the width. The search uses such
# points only at levels whose radius is at least twice that (see search.py).
NOMINAL_SIDE_UNCERTAINTY = 0.15
CHART_SIDE_UNCERTAINTY = 0.05


def _int(v):
    try:
        return int(v)
    except (TypeError, ValueError):
        return None


def _float(v):
    try:
        return float(v)
    except (TypeError, ValueError):
        return None


@dataclass(frozen=True, eq=False)
class LineStructure:
    """One line-charted structure off the land border: its densified centre line."""

    index: int  # index of the feature in the shoreline
    catslc: int | None
    name: str | None  # LNAM (or OBJNAM) of the feature
    centre_enu: np.ndarray  # (M, 3) centre-line points, local metres
    normal_en: np.ndarray  # (M, 2) unit horizontal normals (to the left of the line)
    chart_width_m: float | None  # HORWID

    @property
    def nominal_width_m(self) -> float:
        """The nominal width of this CATSLC (m)."""
        return DEFAULT_WIDTH_M if self.catslc is None else NOMINAL_WIDTH_M.get(self.catslc, DEFAULT_WIDTH_M)

    @property
    def bounds_m(self) -> tuple[float, float]:
        """The widths (m) the photo estimate may take for this CATSLC."""
        if self.catslc is None:
            return DEFAULT_WIDTH_BOUNDS_M
        return WIDTH_BOUNDS_M.get(self.catslc, DEFAULT_WIDTH_BOUNDS_M)


@dataclass(frozen=True)
class StructureWidth:
    """The width used for one structure, and where it came from."""

    index: int
    catslc: int | None
    name: str | None
    width_m: float
    source: str  # "chart" (HORWID), "photo" (estimated) or "nominal" (CATSLC default)
    nominal_width_m: float
    side_uncertainty_m: float  # position uncertainty of each modelled side
    support: float | None = None  # photo estimate: fraction of side samples with an edge
    in_view: float | None = None  # fraction of the centre line inside the photo (last estimate)

    def as_dict(self) -> dict:
        """The JSON form (docs/contracts.md: ``structures``)."""
        return {"feature": self.index, "catslc": self.catslc, "name": self.name, "width_m": self.width_m,
                "source": self.source, "nominal_width_m": self.nominal_width_m,
                "side_uncertainty_m": self.side_uncertainty_m, "support": self.support, "in_view": self.in_view}


@dataclass(frozen=True, eq=False)
class StructureModel:
    """The shoreline split into fixed points and two-sided line structures."""

    fixed: ShorePoints  # coastline, quay faces, polygon outlines
    structures: tuple[LineStructure, ...]

    def initial_widths(self) -> tuple[StructureWidth, ...]:
        """HORWID where the chart has it, else the nominal width of the CATSLC."""
        out = []
        for s in self.structures:
            if s.chart_width_m is not None:
                w, src, f = s.chart_width_m, "chart", CHART_SIDE_UNCERTAINTY
            else:
                w, src, f = s.nominal_width_m, "nominal", NOMINAL_SIDE_UNCERTAINTY
            out.append(StructureWidth(s.index, s.catslc, s.name, w, src, s.nominal_width_m, f * w))
        return tuple(out)

    @functools.cached_property
    def _layout(self):
        """Stacked centre samples, normals and structure index of every side point, and the
        fixed part's arrays: points() then only scales the normals."""
        n_s = [len(s.centre_enu) for s in self.structures]
        sid = np.repeat(np.arange(len(self.structures)), n_s)
        if self.structures:
            c = np.vstack([s.centre_enu for s in self.structures])
            nrm = np.vstack([s.normal_en for s in self.structures])
        else:
            c, nrm = np.zeros((0, 3)), np.zeros((0, 2))
        first = int(self.fixed.line_id.max()) + 1 if len(self.fixed) else 0
        ids = np.concatenate([self.fixed.line_id, first + 2 * sid, first + 2 * sid + 1]).astype(np.int32)
        fixed_unc = self.fixed.uncertainty_m
        return c, np.column_stack([nrm, np.zeros(len(nrm))]), sid, ids, fixed_unc

    def points(self, widths: tuple[StructureWidth, ...] | None = None) -> ShorePoints:
        """Fixed points, then every structure's left side, then every right side, at its width.

        The order and number of points do not depend on the widths: only the side
        points move (so line ids and per-point arrays stay valid as widths change).
        """
        widths = self.initial_widths() if widths is None else widths
        c, n3, sid, ids, fixed_unc = self._layout
        half = np.array([w.width_m / 2.0 for w in widths])[sid, None] if len(sid) else np.zeros((0, 1))
        unc = np.array([w.side_uncertainty_m for w in widths])[sid] if len(sid) else np.zeros(0)
        enu = np.vstack([self.fixed.enu_m, c + half * n3, c - half * n3])
        return ShorePoints(enu, ids, self.fixed.spacing_m, np.concatenate([fixed_unc, unc, unc]))


def _normals(p: np.ndarray) -> np.ndarray:
    """Unit horizontal normals (left of the direction of travel) of a densified polyline."""
    d = np.gradient(p[:, :2], axis=0) if len(p) > 1 else np.array([[1.0, 0.0]])
    n = np.column_stack([-d[:, 1], d[:, 0]])
    norm = np.linalg.norm(n, axis=1, keepdims=True)
    return n / np.where(norm > 0, norm, 1.0)


def is_two_sided(feature) -> bool:
    """A line-charted structure that stands out into the water (not a face, not a polygon)."""
    cat = _int(feature.attributes.get("CATSLC"))
    if feature.from_polygon or cat in SINGLE_EDGE_CATSLC:
        return False
    return cat is not None or feature.feature == "SLCONS"


def model_structures(features, lines_enu: list[np.ndarray], land_borders_enu: list, step_m: float,
                     model: str = "two-sided", keep=None) -> StructureModel:
    """Split the shoreline into fixed lines and line structures off the land border.

    ``features``: the shoreline's features (for attributes), parallel to ``lines_enu``;
    ``land_borders_enu``: extra border lines (e.g. LNDARE outlines) in local metres;
    ``step_m``: densification step; ``keep``: optional predicate on (N, 3) points that
    selects the points to keep (the search region).
    """
    if model not in STRUCTURE_MODELS:
        raise ValueError(f"structure model must be one of {STRUCTURE_MODELS}, not {model!r}")
    features = list(features) if features is not None else []
    if model == "centre" or not features:
        is_struct = [False] * len(lines_enu)
    else:
        is_struct = [is_two_sided(f) for f in features]
    zone = None
    if any(is_struct):
        border_parts = [LineString(ln[:, :2]) for ln, s in zip(lines_enu, is_struct) if not s and len(ln) >= 2]
        border_parts += [b for b in land_borders_enu if not b.is_empty]
        if border_parts:
            zone = unary_union(border_parts).buffer(ON_BORDER_TOLERANCE_M)
    fixed, structures = [], []
    for i, (ln, s) in enumerate(zip(lines_enu, is_struct)):
        if s and len(ln) >= 2 and zone is not None:
            g = LineString(ln[:, :2])
            if g.length > 0 and g.intersection(zone).length / g.length > 0.5:
                s = False  # a quay face on the land border: one edge
        if not s or len(ln) < 2:
            fixed.append(ln)
            continue
        c = densify([ln], step_m)
        pts = c.enu_m
        normals = _normals(pts)
        if keep is not None:
            m = keep(pts)
            pts, normals = pts[m], normals[m]
        if len(pts) < 2:
            continue
        f = features[i]
        hw = _float(f.attributes.get("HORWID"))
        name = f.attributes.get("LNAM") or f.attributes.get("OBJNAM")
        structures.append(LineStructure(i, _int(f.attributes.get("CATSLC")), None if name is None else str(name),
                                        pts, normals, hw if hw is not None and hw > 0 else None))
    fixed_pts = densify(fixed, step_m)
    if keep is not None and len(fixed_pts):
        fixed_pts = fixed_pts.subset(keep(fixed_pts.enu_m))
    return StructureModel(fixed_pts, tuple(structures))


# --------------------------------------------------------------------------- width estimation
@dataclass(frozen=True)
class WidthEstimate:
    """A width estimated from the photo, its edge support, share in view and samples."""

    width_m: float
    support: float
    in_view: float
    n_samples: int


def estimate_width(structure: LineStructure, angles_deg, camera: CameraModel, distance_px: np.ndarray,
                   gsd_m: float, tolerance_px: float, params: WidthParams = WidthParams()) -> WidthEstimate | None:
    """The width whose two sides best match the photo's edges at ``angles_deg``.

    Half-widths h are scored by the mean truncated quadratic ``min(d, tol)^2`` of the
    distance-field values at both sides c +- h n of the centre samples in view: first over
    the CATSLC bounds at a tolerance of at least ``coarse_tolerance_px``, taking the
    narrowest minimum that scores within ``near_best`` x tol^2 of the best (wider
    matches come from neighbours or boats on both sides: a row of piers spaced S apart
    also fits at S - w/2), then around it at ``tolerance_px``. None when too little of
    the structure is in view; ``support`` is the fraction of side samples with an edge
    within the tolerance at the answer, on the weaker side (the caller decides).
    """
    return estimate_widths([structure], angles_deg, camera, distance_px, gsd_m, tolerance_px, params)[0]


def _scan(structures, samples, grids, angles_deg, camera, distance_px, tol, min_samples):
    """Score each structure's half-width grid: [(score (H,), support (H,), n (H,))] or None."""

    pts = []
    for st, idx, half in zip(structures, samples, grids):
        off = np.concatenate([half, -half])  # (2H,) signed offsets: left side, then right side
        n3 = np.column_stack([st.normal_en[idx], np.zeros(len(idx))])
        pts.append((st.centre_enu[idx][None, :, :] + off[:, None, None] * n3[None]).reshape(-1, 3))
    u, v = pixels_at(camera, ATTITUDE, np.vstack(pts), angles_deg)
    d_all = lookup_distance(distance_px, u, v)
    out, at = [], 0
    for idx, half in zip(samples, grids):
        h, n = len(half), len(idx)
        d = d_all[at:at + 2 * h * n].reshape(2 * h, n).astype(np.float64)
        at += 2 * h * n
        valid = np.isfinite(d)
        cost = np.where(valid, np.minimum(np.nan_to_num(d, nan=tol), tol) ** 2, 0.0)
        hit = valid & (np.nan_to_num(d, nan=np.inf) < tol)
        n_left, n_right = valid[:h].sum(axis=1), valid[h:].sum(axis=1)
        ok = (n_left >= min_samples) & (n_right >= min_samples)
        if not ok.any():
            out.append(None)
            continue
        with np.errstate(invalid="ignore", divide="ignore"):
            score = np.where(ok, (cost[:h].sum(axis=1) + cost[h:].sum(axis=1)) / (n_left + n_right), np.inf)
            # both sides must carry the match: the support is the weaker side's
            support = np.where(ok, np.minimum(hit[:h].sum(axis=1) / n_left, hit[h:].sum(axis=1) / n_right), 0.0)
        out.append((score, support, np.minimum(n_left, n_right)))
    return out


def estimate_widths(structures, angles_deg, camera: CameraModel, distance_px: np.ndarray, gsd_m: float,
                    tolerance_px: float, params: WidthParams = WidthParams()) -> list[WidthEstimate | None]:
    """:func:`estimate_width` of several structures, with one projection per stage for all."""

    out: list[WidthEstimate | None] = [None] * len(structures)
    if not len(structures):
        return out
    # the centre samples first (thinned to a few times max_samples): only the parts in view
    # are worth a width grid
    thin = [np.arange(0, len(st.centre_enu), max(1, len(st.centre_enu) // (4 * params.max_samples)))
            for st in structures]
    u, v = pixels_at(camera, ATTITUDE, np.vstack([st.centre_enu[i] for st, i in zip(structures, thin)]), angles_deg)
    seen = np.isfinite(lookup_distance(distance_px, u, v))
    todo, samples, views, at = [], [], [], 0
    for k, idx in enumerate(thin):
        m = seen[at:at + len(idx)]
        at += len(idx)
        if m.sum() >= params.min_samples:
            todo.append(k)
            samples.append(idx[m][::max(1, int(np.ceil(m.sum() / params.max_samples)))])
            views.append(float(m.mean()))
    if not todo:
        return out
    sts = [structures[k] for k in todo]
    tol = float(tolerance_px)
    tol_c = max(tol, params.coarse_tolerance_px)
    step_c = tol_c / params.steps_per_tolerance * gsd_m
    grids = [np.arange(st.bounds_m[0] / 2.0, st.bounds_m[1] / 2.0 + step_c / 2, step_c) for st in sts]
    coarse = _scan(sts, samples, grids, angles_deg, camera, distance_px, tol_c, params.min_samples)
    picks: list[int | None] = []
    for res in coarse:
        if res is None:
            picks.append(None)
            continue
        score = res[0]
        j = int(np.flatnonzero(score <= np.min(score) + params.near_best * tol_c ** 2)[0])
        while j + 1 < len(score) and score[j + 1] < score[j]:  # down to that valley's minimum
            j += 1
        picks.append(j)
    if tol < tol_c:  # refine around each pick at the fine tolerance
        step = tol / params.steps_per_tolerance * gsd_m
        grids = [half[j] + np.arange(-1.5 * step_c, 1.5 * step_c + step / 2, step) if j is not None else half[:1]
                 for half, j in zip(grids, picks)]
        grids = [g[g > 0] if len(g[g > 0]) else g[-1:] for g in grids]
        fine = _scan(sts, samples, grids, angles_deg, camera, distance_px, tol, params.min_samples)
        picks = [None if (j is None or res is None) else int(np.argmin(res[0])) for j, res in zip(picks, fine)]
        coarse = fine
    for k, half, res, pick, view in zip(todo, grids, coarse, picks, views):
        if pick is not None and res is not None:
            out[k] = WidthEstimate(float(2.0 * half[pick]), float(res[1][pick]), view, int(res[2][pick]))
    return out


class WidthFit:
    """Structure widths estimated during the search: pass as ``refit`` to :func:`search`.

    Holds the current widths; each call (after a level, at that level's best angles and
    radius) re-estimates the widths that the next level needs and returns the moved
    points and their uncertainties, or None when nothing changed. ``history`` keeps the
    widths after each call, for the recording.
    """

    def __init__(self, model: StructureModel, camera: CameraModel, distance_px: np.ndarray, gsd_m: float,
                 params: WidthParams = WidthParams()):
        self.model, self.camera, self.distance_px = model, camera, distance_px
        self.gsd_m, self.params = gsd_m, params
        self.widths = model.initial_widths()
        self.history: list[tuple[StructureWidth, ...]] = []

    def points(self) -> ShorePoints:
        """The chart points with every structure's sides at its current width."""
        return self.model.points(self.widths)

    def update(self, angles_deg, tolerance_px: float, next_radius_px: float | None = None) -> bool:
        """Re-estimate the widths at ``angles_deg``; True if any moved.

        With ``next_radius_px``, a width is (re-)estimated only when the next level would no
        longer use its sides (radius < twice their uncertainty); until then they serve as
        they are. Without it, every width but the chart's is estimated.
        """
        if not self.params.estimate or not self.model.structures:
            return False
        tol = max(float(tolerance_px), self.params.min_tolerance_px)
        todo = []
        for k, w in enumerate(self.widths):
            if w.source == "chart":
                continue
            if next_radius_px is not None and 2.0 * w.side_uncertainty_m / self.gsd_m <= next_radius_px:
                continue  # the next level can use these sides as they are
            todo.append(k)
        estimates = estimate_widths([self.model.structures[k] for k in todo], angles_deg, self.camera,
                                    self.distance_px, self.gsd_m, tol, self.params)
        changed = False
        new = list(self.widths)
        for k, est in zip(todo, estimates):
            w = self.widths[k]
            if est is not None and est.support >= self.params.min_support:
                # the half-width grid step is tol / steps_per_tolerance: each side is known to half of it
                unc_px = tol / (2.0 * self.params.steps_per_tolerance)
                nw = replace(w, width_m=est.width_m, source="photo", support=est.support, in_view=est.in_view,
                             side_uncertainty_m=unc_px * self.gsd_m)
            else:
                # the two sides do not agree (or too little is in view): the nominal width
                nw = replace(w, width_m=w.nominal_width_m, source="nominal",
                             side_uncertainty_m=NOMINAL_SIDE_UNCERTAINTY * w.nominal_width_m,
                             support=None if est is None else est.support,
                             in_view=None if est is None else est.in_view)
            changed |= (nw.width_m, nw.side_uncertainty_m) != (w.width_m, w.side_uncertainty_m)
            new[k] = nw
        self.widths = tuple(new)
        self.history.append(self.widths)
        return changed

    def __call__(self, angles_deg, radius_px: float, next_radius_px: float | None):
        """The search's refit hook: new (points, uncertainty px) after a level, or None."""
        if not self.update(angles_deg, radius_px, next_radius_px):
            return None
        p = self.points()
        return p.enu_m, p.uncertainty_m / self.gsd_m
