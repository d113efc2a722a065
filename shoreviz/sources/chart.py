"""Read the charted shoreline from an S-57 ENC cell or a generic OGR vector file.

All geometry returned by this module is in WGS84 longitude/latitude degrees (shapely 2).

S-57 cells (``.000`` base cells) are read through GDAL's S57 driver, which applies the
``.001``, ``.002``, ... update files lying beside the base cell (``UPDATES=APPLY``). Each
S-57 object class is an OGR layer whose features may mix geometry types (point, line and
polygon LNDARE or SLCONS); points are dropped, multi-geometries are exploded and polygons
contribute their rings as lines.

The default shoreline is COALNE (coastline) plus SLCONS (shoreline constructions: piers,
quays, ...), without SLCONS that are ruined (CONDTN = 2) or always under water
(WATLEV = 3). ``"LNDARE"`` selects the land-area border instead, minus the parts that run
along the cell's coverage edge (M_COVR with CATCOV = 1) or along a neighbouring land
polygon: those are cell-cutting artefacts, not shoreline.

Generic OGR vector files (GeoPackage, GeoJSON, Shapefile, ...) contribute the lines and
polygon rings of every layer (or of the layers named in ``features``), reprojected to
WGS84 when the layer has another CRS; a layer without CRS is taken as lon/lat.

Every result is built once for the whole file (GDAL's parse of an S-57 cell costs as much
for a small bbox as for the whole cell) and kept, in this process and in the parsed-chart
cache on disk (:mod:`shoreviz.sources.cache`, keyed by the content of the file and of its
update files); a ``bbox`` then clips the kept lines and polygons. GDAL (pyogrio) is imported
only when a file is actually parsed: a cached chart never loads it.

Errors are raised as :class:`shoreviz.errors.ChartError` with a one-line message naming
the file and the problem.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from types import MappingProxyType

import numpy as np
import shapely

from shoreviz.errors import ChartError

from . import cache as _cache

__all__ = [
    "DEFAULT_FEATURES",
    "KNOWN_FEATURES",
    "Shoreline",
    "ShorelineFeature",
    "DatasetInfo",
    "chart_bounds",
    "is_s57",
    "read_dataset_info",
    "read_coverage",
    "read_land",
    "read_shoreline",
    "read_structures",
]

DEFAULT_FEATURES: tuple[str, ...] = ("COALNE", "SLCONS")
"""S-57 object classes read by default: coastline and shoreline constructions."""

KNOWN_FEATURES: tuple[str, ...] = ("COALNE", "SLCONS", "LNDARE")
"""S-57 object classes that :func:`read_shoreline` understands.

``LNDARE`` means the land-area border without the segments on the cell coverage edge.
"""

BBox = tuple[float, float, float, float]

#: Attributes copied into :attr:`ShorelineFeature.attributes` when a layer has them.
USEFUL_ATTRIBUTES: tuple[str, ...] = ("CATSLC", "CONDTN", "WATLEV", "HORWID", "OBJNAM", "RCID", "LNAM")

#: Tolerance (degrees, ~1 cm) for "this segment lies on the coverage edge".
EDGE_TOLERANCE = 1e-7

#: S57 driver open options, set explicitly so that a user's OGR_S57_OPTIONS cannot
#: change what we read. Passed to GDAL as dataset open options (they take precedence
#: over the OGR_S57_OPTIONS environment variable).
S57_OPEN_OPTIONS: Mapping[str, str] = MappingProxyType(
    {
        "UPDATES": "APPLY",  # apply .001+ update files lying beside the .000 base cell
        "RETURN_PRIMITIVES": "OFF",  # no vector-primitive layers (IsolatedNode, Edge, ...)
        "SPLIT_MULTIPOINT": "OFF",
        "ADD_SOUNDG_DEPTH": "OFF",
        "LIST_AS_STRING": "ON",  # list attributes (COLOUR, ...) as plain strings
    }
)

_SLCONS_RUINED = 2  # CONDTN: ruined
_WATLEV_ALWAYS_UNDER_WATER = 3  # WATLEV: always under water / submerged
_CATCOV_COVERAGE = 1  # M_COVR CATCOV: coverage available

_LINE_TYPES = (1, 5)  # LineString, MultiLineString (LinearRing = 2 is not produced by from_wkb)


@dataclass(frozen=True)
class ShorelineFeature:
    """One shoreline line of a chart."""

    geometry: shapely.LineString
    """A single line in lon/lat degrees."""
    feature: str
    """S-57 object class (``"COALNE"``, ``"SLCONS"``, ``"LNDARE"``) or OGR layer name."""
    attributes: Mapping[str, object] = field(default_factory=dict, compare=False, hash=False)
    """The non-null :data:`USEFUL_ATTRIBUTES` of the source feature (read-only)."""
    from_polygon: bool = False
    """True if the line is (part of) a polygon outline: polygon pier, land polygon."""


@dataclass(frozen=True)
class Shoreline:
    """The shoreline read from one chart file."""

    path: str
    features: tuple[ShorelineFeature, ...]
    requested: tuple[str, ...]
    """The feature selection used: S-57 object classes or the generic file's layer names."""
    coverage: shapely.Geometry | None
    """Union of the M_COVR CATCOV = 1 polygons (S-57), else None."""
    is_s57: bool

    @property
    def lines(self) -> tuple[shapely.LineString, ...]:
        """The geometries of :attr:`features`."""
        return tuple(f.geometry for f in self.features)


# --------------------------------------------------------------------------- opening


@dataclass(frozen=True)
class _Chart:
    """An opened chart: its driver and layers (name -> OGR geometry type)."""

    path: str
    driver: str
    layer_types: tuple[tuple[str, str | None], ...]
    stamp: tuple[int, int]
    """(mtime, size) of the file when opened: part of the cache keys."""

    @property
    def layers(self) -> dict[str, str | None]:
        return dict(self.layer_types)

    @property
    def is_s57(self) -> bool:
        return self.driver == "S57"

    @property
    def options(self) -> Mapping[str, str]:
        return S57_OPEN_OPTIONS if self.is_s57 else {}


def _pyogrio():
    """pyogrio (GDAL), imported on the first chart that is actually parsed."""
    import pyogrio
    import pyogrio.raw

    return pyogrio


def _stamp(path: str | os.PathLike) -> tuple:
    """(mtime, size) of a chart file and (name, mtime, size) of each file beside it that GDAL reads
    with it (an S-57 cell's updates, a shapefile's .dbf ...: :func:`cache.companions`), the key of
    what this process keeps of a chart: an update file added, removed or edited beside an
    unchanged base cell is a new stamp. ChartError when the file is missing or a directory."""
    from .cache import companions

    p = Path(path)
    name = str(path)
    if not p.exists():
        raise ChartError(f"{name}: not a vector chart (no such file)")
    if p.is_dir():
        raise ChartError(f"{name}: not a vector chart (it is a directory)")
    st = p.stat()
    if p.suffix.lower() == ".000":
        _check_updates(p)
    others = []
    for q in companions(p):
        if q != p:
            try:
                sq = q.stat()
            except OSError:  # gone since the listing: not read with it either
                continue
            others.append((q.name, sq.st_mtime_ns, sq.st_size))
    return (st.st_mtime_ns, st.st_size, *others)


def _update_files(base: Path) -> list[Path]:
    """The S-57 update files beside a base cell (``<stem>.001``, ``.002``, ...), by number."""
    from .cache import companions

    ups = [q for q in companions(base) if len(q.suffix) == 4 and q.suffix[1:].isdigit() and q.suffix != ".000"]
    return sorted(ups, key=lambda q: int(q.suffix[1:]))


def _check_updates(base: Path) -> None:
    """ChartError when the update files beside a base cell cannot all be applied. GDAL applies
    ``.001``, ``.002``, ... in turn and stops, without a word, at the first that is missing or is
    not an ISO 8211 file: the cell would be read with none of the updates after it (a zero-byte or
    garbled ``.001``: none at all)."""
    ups = _update_files(base)
    if ups and ups[0].suffix != ".001":  # a re-issued base cell already holds the updates before its first
        raise ChartError(f"{base}: its updates start at {ups[0].name}, not {base.stem}.001 (a re-issued cell, or "
                         f"missing files); GDAL applies updates from .001 on and would apply none of them "
                         f"(GDAL issue #13456)")
    for n, q in enumerate(ups, start=1):
        if int(q.suffix[1:]) != n:
            raise ChartError(f"{base}: update file {base.stem}.{n:03d} is missing (the updates up to "
                             f"{ups[-1].name} lie beside it; GDAL would apply only those before it)")
        try:
            with open(q, "rb") as f:
                leader = f.read(24)
        except OSError as e:
            raise ChartError(f"{q}: cannot read the S-57 update file ({e.strerror or e})") from None
        if len(leader) < 24 or not leader[:5].isdigit() or leader[6:7] != b"L":
            raise ChartError(f"{q}: not an S-57 update file (no ISO 8211 leader); GDAL would skip it and every "
                             f"later update of {base.name}")


def _open(path: str | os.PathLike) -> _Chart:
    """Check that ``path`` is a vector dataset GDAL can open; list its layers."""
    return _open_cached(str(path), _stamp(path))


@lru_cache(maxsize=32)
def _open_cached(name: str, stamp: tuple) -> _Chart:
    pyogrio = _pyogrio()
    try:
        layers = pyogrio.list_layers(name)
    except Exception as exc:  # pyogrio.errors.DataSourceError and friends
        ups = _update_files(Path(name)) if Path(name).suffix.lower() == ".000" else []
        if ups and _opens_without_updates(name):
            raise ChartError(f"{name}: its update files ({ups[0].name} .. {ups[-1].name}) cannot be applied "
                             f"(GDAL: {_one_line(exc)})") from exc
        raise ChartError(f"{name}: not a vector chart (GDAL could not open it)") from exc
    if len(layers) == 0:
        raise ChartError(f"{name}: no shoreline features (the file has no layers)")
    try:
        driver = pyogrio.read_info(name, layer=0)["driver"]
    except Exception as exc:
        raise ChartError(f"{name}: not a vector chart (GDAL could not read it: {_one_line(exc)})") from exc
    return _Chart(name, str(driver), tuple((str(n), t) for n, t in layers), stamp)


def _opens_without_updates(name: str) -> bool:
    """Whether GDAL opens an S-57 base cell when told to ignore its update files."""
    try:
        _pyogrio().read_info(name, layer=0, **{**S57_OPEN_OPTIONS, "UPDATES": "IGNORE"})
    except Exception:  # pyogrio.errors.DataSourceError and friends: the base cell itself is bad
        return False
    return True


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


def _read(chart: _Chart, layer: str, columns: Sequence[str] = (), bbox: BBox | None = None):
    """Read one layer: (geometries as a shapely array, {column name: values})."""
    try:
        meta, _fids, wkb, fields = _pyogrio().raw.read(
            chart.path,
            layer=layer,
            columns=list(columns),
            bbox=tuple(bbox) if bbox is not None else None,
            **chart.options,
        )
    except Exception as exc:
        raise ChartError(f"{chart.path}: cannot read layer {layer} ({_one_line(exc)})") from exc
    # pyogrio returns the fields in the layer's order, not in the order of ``columns``.
    values = dict(zip((str(n) for n in meta["fields"]), fields))
    if wkb is None:  # a table without geometry
        geoms = np.full(len(fields[0]) if fields else 0, None, dtype=object)
    else:
        geoms = shapely.from_wkb(wkb)
    return geoms, values


def _check_bbox(bbox) -> BBox | None:
    if bbox is None:
        return None
    try:
        xmin, ymin, xmax, ymax = (float(v) for v in bbox)
    except (TypeError, ValueError):
        raise ChartError(f"bbox must be (lon_min, lat_min, lon_max, lat_max), got {bbox!r}") from None
    if not (xmin <= xmax and ymin <= ymax) or not np.isfinite([xmin, ymin, xmax, ymax]).all():
        raise ChartError(f"bbox must be (lon_min, lat_min, lon_max, lat_max), got {bbox!r}")
    return (xmin, ymin, xmax, ymax)


# --------------------------------------------------------------------------- geometry helpers


def _attributes(values: Mapping[str, np.ndarray], i: int) -> Mapping[str, object]:
    """The non-null useful attributes of feature ``i`` as plain Python values."""
    out: dict[str, object] = {}
    for name in USEFUL_ATTRIBUTES:
        column = values.get(name)
        if column is None:
            continue
        v = column[i]
        if v is None or (isinstance(v, float | np.floating) and np.isnan(v)):
            continue
        if isinstance(v, np.generic):
            v = v.item()
        if isinstance(v, float) and v.is_integer() and name != "HORWID":
            v = int(v)  # integer columns with nulls come back as float64
        if isinstance(v, str) and not v:
            continue
        out[name] = v
    return MappingProxyType(out)


def _as_lines(geom: shapely.Geometry) -> tuple[list[shapely.LineString], bool]:
    """Split a geometry into LineStrings: lines as they are, polygon rings.

    Returns the lines and whether they came from polygons. Points give no lines. A line keeps its
    z only where some vertex has z != 0 (a 3-D line above the water, e.g. a pier deck); a file
    written with z = 0 everywhere is read as 2-D, at ``--shore-height``.
    """
    if not shapely.has_z(geom) or not np.any(shapely.get_coordinates(geom, include_z=True)[:, 2]):
        geom = shapely.force_2d(geom)
    lines: list[shapely.LineString] = []
    from_polygon = False
    for part in shapely.get_parts(geom):
        kind = shapely.get_type_id(part)
        if kind == 1:
            lines.append(part)
        elif kind == 2:
            lines.append(shapely.LineString(part.coords))
            from_polygon = True
        elif kind == 3:
            lines.extend(_rings(part))
            from_polygon = True
        elif kind == 7:  # nested collection
            sub, poly = _as_lines(part)
            lines.extend(sub)
            from_polygon |= poly
    return lines, from_polygon


def _rings(polygon: shapely.Polygon) -> list[shapely.LineString]:
    rings = [polygon.exterior, *polygon.interiors]
    return [shapely.LineString(r.coords) for r in rings if not r.is_empty]


def _polygons(geom: shapely.Geometry) -> list[shapely.Polygon]:
    return [p for p in shapely.get_parts(geom) if shapely.get_type_id(p) == 3 and not p.is_empty]


def _line_parts(geom: shapely.Geometry) -> list[shapely.LineString]:
    """Merged LineString parts of a (multi)line result, dropping points and empties."""
    if geom is None or geom.is_empty:
        return []
    lines = [g for g in shapely.get_parts(geom) if shapely.get_type_id(g) in _LINE_TYPES]
    if not lines:
        return []
    if len(lines) > 1:
        lines = list(shapely.get_parts(shapely.line_merge(shapely.MultiLineString(lines))))
    return [g for g in lines if shapely.get_type_id(g) == 1 and g.length > 0]


def _clip_lines(lines: list[shapely.LineString], bbox: BBox | None) -> list[shapely.LineString]:
    """Clip lines to ``bbox`` (keeping lines on its edge); no-op without bbox."""
    if bbox is None:
        return [g for g in lines if g.length > 0]
    box = shapely.box(*bbox)
    out: list[shapely.LineString] = []
    for g in lines:
        if shapely.within(g, box):
            out.append(g)
        else:
            out.extend(_line_parts(shapely.intersection(g, box)))
    return [g for g in out if g.length > 0]


# --------------------------------------------------------------------------- public: metadata


def is_s57(path: str | os.PathLike) -> bool:
    """True if GDAL opens ``path`` with its S57 driver (checked by driver, not extension).

    Raises :class:`ChartError` if the file is not a vector dataset GDAL can open.
    """
    return bool(_info(path)["is_s57"])


def read_coverage(path: str | os.PathLike) -> shapely.Geometry | None:
    """Union of the S-57 M_COVR polygons with CATCOV = 1 (data coverage), in lon/lat.

    Returns None for non-S-57 files and for cells without such M_COVR features.
    """
    return _info(path)["coverage"]


@lru_cache(maxsize=16)
def _coverage(chart: _Chart) -> shapely.Geometry | None:
    """Cached per opened file (shapely geometries are immutable)."""
    if not chart.is_s57 or "M_COVR" not in chart.layers:
        return None
    geoms, values = _read(chart, "M_COVR", ["CATCOV"])
    catcov = values.get("CATCOV")
    if catcov is None:
        return None
    keep = np.asarray(catcov, dtype=float) == _CATCOV_COVERAGE
    polygons = [p for g in geoms[keep] if g is not None for p in _polygons(g)]
    if not polygons:
        return None
    return shapely.union_all(polygons)


@dataclass(frozen=True)
class DatasetInfo:
    """What an S-57 cell's DSID record says about its scale (None when absent or not S-57)."""

    usage_band: int | None
    """DSID INTU, the intended usage (navigational purpose): 1 overview ... 6 berthing."""
    scale: int | None
    """DSPM CSCL, the compilation scale denominator (12000 for 1:12,000)."""


def read_dataset_info(path: str | os.PathLike) -> DatasetInfo:
    """Usage band and compilation scale of an S-57 cell; both None for generic files."""
    info = _info(path)
    return DatasetInfo(info["usage_band"], info["scale"])


@lru_cache(maxsize=16)
def _dataset_info(chart: _Chart) -> DatasetInfo:
    if not chart.is_s57 or "DSID" not in chart.layers:
        return DatasetInfo(None, None)
    _, values = _read(chart, "DSID", ["DSID_INTU", "DSPM_CSCL"])

    def first(name: str) -> int | None:
        column = values.get(name)
        if column is None or len(column) == 0 or column[0] is None or not np.isfinite(float(column[0])):
            return None
        return int(column[0]) or None  # 0 = unset

    return DatasetInfo(first("DSID_INTU"), first("DSPM_CSCL"))


def chart_bounds(path: str | os.PathLike) -> BBox:
    """Lon/lat bounding box of the chart's data.

    S-57: the bounds of the coverage (M_COVR CATCOV = 1) when present; otherwise (and for
    generic files) the total extent of all spatial layers, reprojected to WGS84.
    """
    bounds = _info(path)["bounds"]
    if bounds is None:
        raise ChartError(f"{path}: no spatial data (cannot compute the chart bounds)")
    return tuple(float(v) for v in bounds)  # type: ignore[return-value]


def _build_info(path: str | os.PathLike) -> dict:
    chart = _open(path)
    coverage = _coverage(chart)
    bounds = coverage.bounds if coverage is not None else _total_extent(chart)
    ds = _dataset_info(chart)
    return {"is_s57": chart.is_s57, "coverage": coverage,
            "bounds": None if bounds is None else [float(v) for v in bounds],
            "usage_band": ds.usage_band, "scale": ds.scale}


def _info(path: str | os.PathLike) -> dict:
    """Driver, coverage, bounds, usage band and scale of a chart file (kept)."""
    return _kept(path, "info", None, lambda: _build_info(path), lambda raw: raw)


def _total_extent(chart: _Chart) -> BBox | None:
    boxes = []
    for name, gtype in chart.layers.items():
        if gtype is None and not chart.is_s57:
            continue  # attribute table
        try:
            info = _pyogrio().read_info(chart.path, layer=name, force_total_bounds=True, **chart.options)
        except Exception:
            continue
        b = info.get("total_bounds")
        if b is None or not np.isfinite(b).all() or info.get("features", 0) == 0:
            continue
        if not chart.is_s57:
            to_wgs84 = _to_wgs84(info.get("crs"))
            if to_wgs84 is not None:
                b = to_wgs84.transform_bounds(*b, densify_pts=21)
        boxes.append(b)
    if not boxes:
        return None
    arr = np.asarray(boxes, dtype=float)
    return (float(arr[:, 0].min()), float(arr[:, 1].min()), float(arr[:, 2].max()), float(arr[:, 3].max()))


# --------------------------------------------------------------------------- CRS handling


@lru_cache(maxsize=16)
def _to_wgs84(crs: str | None):
    """A pyproj Transformer from ``crs`` to WGS84 lon/lat, or None if none is needed."""
    if not crs:
        return None  # no CRS: assume lon/lat
    from pyproj import CRS, Transformer

    src = CRS.from_user_input(crs)
    wgs84 = CRS.from_epsg(4326)
    if src.equals(wgs84, ignore_axis_order=True):
        return None  # GDAL hands out lon/lat order (traditional GIS order)
    return Transformer.from_crs(src, wgs84, always_xy=True)


def _reproject(geoms: np.ndarray, transformer) -> np.ndarray:
    if transformer is None:
        return geoms

    def fn(xy: np.ndarray) -> np.ndarray:  # horizontal only: a z stays in the user's height datum
        x, y = transformer.transform(xy[:, 0], xy[:, 1])
        return np.column_stack([x, y, *xy.T[2:]])

    geoms = np.asarray(geoms, dtype=object)
    out = geoms.copy()
    has_z = np.array([g is not None and shapely.has_z(g) for g in geoms], dtype=bool)
    if (~has_z).any():
        out[~has_z] = shapely.transform(geoms[~has_z], fn)
    if has_z.any():
        out[has_z] = shapely.transform(geoms[has_z], fn, include_z=True)
    return out


def _layer_bbox(bbox: BBox | None, transformer) -> BBox | None:
    """``bbox`` (lon/lat) in the layer's CRS, for the spatial filter."""
    if bbox is None or transformer is None:
        return bbox
    from pyproj.enums import TransformDirection

    return tuple(  # type: ignore[return-value]
        transformer.transform_bounds(*bbox, densify_pts=21, direction=TransformDirection.INVERSE)
    )


# --------------------------------------------------------------------------- S-57 layers


def _s57_lines(chart: _Chart, layer: str, bbox: BBox | None) -> list[ShorelineFeature]:
    """COALNE or filtered SLCONS of an S-57 cell as lines (polygons -> rings), clipped."""
    if layer not in chart.layers:
        return []
    geoms, values = _read(chart, layer, _present_columns(chart, layer), bbox)
    keep = _structure_mask(values, len(geoms)) if layer == "SLCONS" else np.ones(len(geoms), bool)
    out: list[ShorelineFeature] = []
    for i in np.flatnonzero(keep):
        g = geoms[i]
        if g is None:
            continue
        lines, from_polygon = _as_lines(g)
        attrs = _attributes(values, int(i))
        for line in _clip_lines(lines, bbox):
            out.append(ShorelineFeature(line, layer, attrs, from_polygon))
    return out


@lru_cache(maxsize=64)
def _layer_fields(path: str, layer: str, options: tuple) -> frozenset[str]:
    return frozenset(str(f) for f in _pyogrio().read_info(path, layer=layer, **dict(options))["fields"])


def _present_columns(chart: _Chart, layer: str) -> list[str]:
    fields = _layer_fields(chart.path, layer, tuple(sorted(chart.options.items())))
    return [c for c in USEFUL_ATTRIBUTES if c in fields]


def _structure_mask(values: Mapping[str, np.ndarray], n: int) -> np.ndarray:
    """SLCONS to keep: not ruined (CONDTN 2), not always under water (WATLEV 3)."""
    keep = np.ones(n, dtype=bool)
    condtn = values.get("CONDTN")
    if condtn is not None:
        keep &= np.asarray(condtn, dtype=float) != _SLCONS_RUINED
    watlev = values.get("WATLEV")
    if watlev is not None:
        keep &= np.asarray(watlev, dtype=float) != _WATLEV_ALWAYS_UNDER_WATER
    return keep


def _s57_land_border(chart: _Chart, bbox: BBox | None) -> list[ShorelineFeature]:
    """LNDARE polygon borders minus the coverage edge and edges shared with other land.

    The cell's land polygons are cut along the coverage edge (M_COVR CATCOV = 1; without
    it, the rectangle of the cell's data extent) and sometimes along each other: those
    segments are not shoreline. LNDARE line geometries are kept as they are.
    """
    if "LNDARE" not in chart.layers:
        return []
    geoms, values = _read(chart, "LNDARE", _present_columns(chart, "LNDARE"), bbox)
    coverage = _coverage(chart)
    if coverage is not None:
        edge = coverage.boundary
    else:
        extent = _total_extent(chart)
        edge = shapely.box(*extent).boundary if extent is not None else None
    if edge is not None and bbox is not None:
        edge = shapely.clip_by_rect(edge, *_grow(bbox, 10 * EDGE_TOLERANCE))
    edge_zone = edge.buffer(EDGE_TOLERANCE) if edge is not None and not edge.is_empty else None

    polygons = [(i, p) for i, g in enumerate(geoms) if g is not None for p in _polygons(g)]
    # Edges shared by two land polygons lie on both borders: find neighbours by tree.
    tree = shapely.STRtree([p for _, p in polygons]) if polygons else None

    out: list[ShorelineFeature] = []
    for k, (i, polygon) in enumerate(polygons):
        attrs = _attributes(values, i)
        border = shapely.MultiLineString(_rings(polygon))
        if bbox is not None:
            border = shapely.intersection(border, shapely.box(*_grow(bbox, 10 * EDGE_TOLERANCE)))
        if edge_zone is not None:
            border = shapely.difference(border, edge_zone)
        assert tree is not None  # polygons is not empty here
        neighbours = [j for j in tree.query(polygon, predicate="intersects") if j != k]
        if neighbours:
            shared = shapely.union_all([polygons[j][1].boundary for j in neighbours])
            border = shapely.difference(border, shared.buffer(EDGE_TOLERANCE))
        for line in _clip_lines(_line_parts(border), bbox):
            out.append(ShorelineFeature(line, "LNDARE", attrs, True))
    for i, g in enumerate(geoms):
        if g is not None and shapely.get_type_id(g) in _LINE_TYPES:
            attrs = _attributes(values, i)
            for line in _clip_lines(_as_lines(g)[0], bbox):
                out.append(ShorelineFeature(line, "LNDARE", attrs, False))
    return out


def _grow(bbox: BBox, d: float) -> BBox:
    return (bbox[0] - d, bbox[1] - d, bbox[2] + d, bbox[3] + d)


def _s57_selection(chart: _Chart, features: Sequence[str] | None) -> tuple[str, ...]:
    if features is None:
        return DEFAULT_FEATURES
    if isinstance(features, str):
        features = [features]
    selected: list[str] = []
    for name in features:
        upper = str(name).strip().upper()
        if upper not in KNOWN_FEATURES:
            raise ChartError(
                f"{chart.path}: unknown shoreline feature {name!r} (known: {', '.join(KNOWN_FEATURES)})"
            )
        if upper not in selected:
            selected.append(upper)
    if not selected:
        raise ChartError(f"{chart.path}: empty feature selection (known: {', '.join(KNOWN_FEATURES)})")
    return tuple(selected)


def _read_s57(chart: _Chart, selection: tuple[str, ...], bbox: BBox | None) -> list[ShorelineFeature]:
    out: list[ShorelineFeature] = []
    for name in selection:
        if name == "LNDARE":
            out.extend(_s57_land_border(chart, bbox))
        else:
            out.extend(_s57_lines(chart, name, bbox))
    return out


# --------------------------------------------------------------------------- generic OGR layers


def _generic_selection(chart: _Chart, features: Sequence[str] | None) -> tuple[str, ...]:
    spatial = [n for n, t in chart.layers.items() if t is not None]
    if features is None:
        return tuple(spatial)
    if isinstance(features, str):
        features = [features]
    by_lower = {n.lower(): n for n in chart.layers}
    selected: list[str] = []
    for name in features:
        layer = str(name) if str(name) in chart.layers else by_lower.get(str(name).lower())
        if layer is None:
            raise ChartError(
                f"{chart.path}: no layer {name!r} in the file (layers: {', '.join(chart.layers)})"
            )
        if layer not in selected:
            selected.append(layer)
    return tuple(selected)


def _generic_layer(
    chart: _Chart, layer: str, bbox: BBox | None
) -> list[tuple[shapely.Geometry, Mapping[str, object]]]:
    """Geometries (lon/lat) and useful attributes of one generic layer, bbox-filtered."""
    gtype = chart.layers.get(layer)
    if gtype is None or (gtype and "point" in gtype.lower()):
        return []  # attribute table or a point layer: nothing to draw
    info = _pyogrio().read_info(chart.path, layer=layer)
    transformer = _to_wgs84(info.get("crs"))
    fields = {str(f) for f in info["fields"]}
    columns = [c for c in USEFUL_ATTRIBUTES if c in fields]
    geoms, values = _read(chart, layer, columns, _layer_bbox(bbox, transformer))
    geoms = _reproject(geoms, transformer)
    return [(g, _attributes(values, i)) for i, g in enumerate(geoms) if g is not None and not g.is_empty]


def _read_generic(chart: _Chart, selection: tuple[str, ...], bbox: BBox | None) -> list[ShorelineFeature]:
    out: list[ShorelineFeature] = []
    for layer in selection:
        for geom, attrs in _generic_layer(chart, layer, bbox):
            lines, from_polygon = _as_lines(geom)
            for line in _clip_lines(lines, bbox):
                out.append(ShorelineFeature(line, layer, attrs, from_polygon))
    return out


# --------------------------------------------------------------------------- whole-file results, kept

_MEMO: dict[tuple, object] = {}
_MEMO_SIZE = 32


def _kept(path: str | os.PathLike, kind: str, selection, build, decode):
    """``decode(build())`` for the whole file, kept in this process and in the disk cache.

    ``build`` returns plain data (lists, dicts, numbers, strings, shapely geometries): what
    the disk cache stores. ``selection`` (JSON-able) tells results of one kind apart.
    """
    memo_key = (os.path.abspath(path), _stamp(path), kind, json.dumps(selection))
    hit = _MEMO.get(memo_key)
    if hit is None:
        hit = decode(_cache.cached(path, kind, selection, build))
        while len(_MEMO) >= _MEMO_SIZE:
            _MEMO.pop(next(iter(_MEMO)))
        _MEMO[memo_key] = hit
    return hit


def _encode_features(features: Sequence[ShorelineFeature]) -> list:
    return [[f.geometry, f.feature, dict(f.attributes), f.from_polygon] for f in features]


def _decode_features(raw: Sequence) -> tuple[ShorelineFeature, ...]:
    return tuple(ShorelineFeature(g, str(name), MappingProxyType(dict(attrs)), bool(poly))
                 for g, name, attrs, poly in raw)


def _clip_features(features: tuple[ShorelineFeature, ...], geoms: np.ndarray,
                   bbox: BBox | None) -> list[ShorelineFeature]:
    """The features' lines clipped to ``bbox`` (as :func:`_clip_lines`), in their order."""
    if bbox is None:
        return list(features)
    if not features:
        return []
    box = shapely.box(*bbox)
    hit = shapely.intersects(geoms, box)
    inside = shapely.within(geoms, box)
    out: list[ShorelineFeature] = []
    for i in np.flatnonzero(hit):
        f = features[i]
        if inside[i]:
            out.append(f)
            continue
        for g in _line_parts(shapely.intersection(f.geometry, box)):
            if g.length > 0:
                out.append(ShorelineFeature(g, f.feature, f.attributes, f.from_polygon))
    return out


# --------------------------------------------------------------------------- public: reading


def read_shoreline(
    path: str | os.PathLike,
    features: Sequence[str] | None = None,
    bbox: BBox | None = None,
) -> Shoreline:
    """Read the charted shoreline of ``path`` as lon/lat lines.

    ``features``: for S-57 cells a subset of :data:`KNOWN_FEATURES` (case-insensitive;
    default :data:`DEFAULT_FEATURES`); for generic OGR files layer names (default: every
    layer). ``bbox`` = (lon_min, lat_min, lon_max, lat_max): only features intersecting it
    are returned, clipped to it (the lines are extracted from the whole file once, and kept).

    Raises :class:`ChartError` if the file is not a vector chart, a feature name is
    unknown, or the selection holds no shoreline in the whole file. A selection that is
    empty only inside ``bbox`` gives a :class:`Shoreline` with ``features == ()``.
    """
    _stamp(path)
    bbox = _check_bbox(bbox)
    if isinstance(features, str):
        features = [features]
    selection = None if features is None else [str(f) for f in features]
    requested, s57, coverage, found, geoms = _kept(path, "shoreline", selection,
                                                   lambda: _build_shoreline(path, selection), _decode_shoreline)
    return Shoreline(
        path=str(path),
        features=tuple(_clip_features(found, geoms, bbox)),
        requested=requested,
        coverage=coverage,
        is_s57=s57,
    )


def _build_shoreline(path: str | os.PathLike, features: Sequence[str] | None) -> dict:
    chart = _open(path)
    if chart.is_s57:
        requested = _s57_selection(chart, features)
        found = _read_s57(chart, requested, None)
    else:
        requested = _generic_selection(chart, features)
        found = _read_generic(chart, requested, None)
    if not found:
        what = ", ".join(requested) if requested else "no spatial layers"
        raise ChartError(f"{chart.path}: no shoreline features ({what}) in the chart")
    return {"requested": list(requested), "is_s57": chart.is_s57, "coverage": _coverage(chart),
            "features": _encode_features(found)}


def _decode_shoreline(raw: dict):
    found = _decode_features(raw["features"])
    geoms = np.array([f.geometry for f in found], dtype=object)
    return tuple(str(r) for r in raw["requested"]), bool(raw["is_s57"]), raw["coverage"], found, geoms


def read_land(path: str | os.PathLike, bbox: BBox | None = None) -> list[shapely.Polygon]:
    """Land polygons in lon/lat, clipped to ``bbox``, for a simulator that renders land.

    S-57: the LNDARE polygons. Generic files: the polygons of all polygon layers.
    Returns an empty list if there are none.
    """
    _stamp(path)
    bbox = _check_bbox(bbox)
    candidates = _kept(path, "land", None, lambda: _build_land(path), list)
    if bbox is None:
        return list(candidates)
    box = shapely.box(*bbox)
    return [p for c in candidates if shapely.intersects(c, box) for p in _polygons(shapely.intersection(c, box))]


def _build_land(path: str | os.PathLike) -> list:
    chart = _open(path)
    if chart.is_s57:
        if "LNDARE" not in chart.layers:
            return []
        geoms, _ = _read(chart, "LNDARE", (), None)
        return [p for g in geoms if g is not None for p in _polygons(g)]
    return [
        p
        for layer in _generic_selection(chart, None)
        for geom, _ in _generic_layer(chart, layer, None)
        for p in _polygons(shapely.force_2d(geom))
    ]


def read_structures(path: str | os.PathLike, bbox: BBox | None = None) -> list[ShorelineFeature]:
    """S-57 shoreline constructions (SLCONS lines and polygon outlines) with attributes.

    Ruined (CONDTN = 2) and always-submerged (WATLEV = 3) constructions are left out, as
    in :func:`read_shoreline`. Unlike there, polygon structures are clipped to ``bbox``
    as polygons, so their rings stay closed (``shapely.Polygon(f.geometry)`` restores the
    area, to fill a polygon pier). Generic files have no S-57 structures: ``[]``.
    """
    _stamp(path)
    bbox = _check_bbox(bbox)
    kept = _kept(path, "structures", None, lambda: _build_structures(path),
                 lambda raw: [(MappingProxyType(dict(a)), list(ps), list(ls)) for a, ps, ls in raw])
    box = shapely.box(*bbox) if bbox is not None else None
    out: list[ShorelineFeature] = []
    for attrs, polygons, lines in kept:
        if box is not None:
            polygons = [q for p in polygons for q in _polygons(shapely.intersection(p, box))]
        for p in polygons:
            for ring in _rings(p):
                out.append(ShorelineFeature(ring, "SLCONS", attrs, True))
        for line in _clip_lines(lines, bbox):
            out.append(ShorelineFeature(line, "SLCONS", attrs, False))
    return out


def _build_structures(path: str | os.PathLike) -> list:
    """Per kept SLCONS feature: [attributes, its polygons, its lines] (unclipped)."""
    chart = _open(path)
    if not chart.is_s57 or "SLCONS" not in chart.layers:
        return []
    geoms, values = _read(chart, "SLCONS", _present_columns(chart, "SLCONS"), None)
    out = []
    for i in np.flatnonzero(_structure_mask(values, len(geoms))):
        g = geoms[i]
        if g is None:
            continue
        lines = [part for part in shapely.get_parts(g) if shapely.get_type_id(part) == 1]
        out.append([dict(_attributes(values, int(i))), _polygons(g), lines])
    return out
