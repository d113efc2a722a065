"""Tests of shoreviz.sources.chart on the shared NOAA cells and on small generic files."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyogrio
import pytest
import shapely
from conftest import need
from pyogrio.raw import read as raw_read
from pyogrio.raw import write as raw_write

from shoreviz.errors import ChartError
from shoreviz.sources.chart import (
    DEFAULT_FEATURES,
    KNOWN_FEATURES,
    S57_OPEN_OPTIONS,
    Shoreline,
    ShorelineFeature,
    chart_bounds,
    is_s57,
    read_coverage,
    read_land,
    read_shoreline,
    read_structures,
)

ENC = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "enc"
MD = ENC / "US5MD1MC" / "US5MD1MC.000"
WA = ENC / "US5WA22M" / "US5WA22M.000"
CELLS = [pytest.param(MD, id="US5MD1MC"), pytest.param(WA, id="US5WA22M")]

# A small box inside each cell (harbour waterfront), used for bbox filtering.
INNER_BBOX = {
    MD: (-76.49, 38.97, -76.48, 38.98),  # Annapolis, Spa Creek
    WA: (-122.44, 47.26, -122.42, 47.28),  # Tacoma, Commencement Bay
}
NOWHERE = (10.0, 10.0, 10.01, 10.01)


def _need(path: Path) -> None:
    need(path)  # skips, or fails under CI, when the shared chart is missing


def _raw(path: Path, layer: str, columns, **overrides):
    """Read a layer straight through pyogrio: geometries and {field: values}."""
    options = {**S57_OPEN_OPTIONS, **overrides}
    meta, _, wkb, fields = raw_read(str(path), layer=layer, columns=columns, **options)
    return shapely.from_wkb(wkb), dict(zip(meta["fields"], fields, strict=True))


# --------------------------------------------------------------------------- S-57 cells


@pytest.mark.parametrize("path", CELLS)
def test_default_shoreline_lines_within_coverage(path):
    _need(path)
    s = read_shoreline(path)
    assert isinstance(s, Shoreline)
    assert s.is_s57 and is_s57(path)
    assert s.requested == DEFAULT_FEATURES
    assert len(s.features) > 100
    assert {f.feature for f in s.features} == {"COALNE", "SLCONS"}
    assert all(isinstance(f, ShorelineFeature) for f in s.features)
    assert all(shapely.get_type_id(g) == 1 and g.length > 0 for g in s.lines)
    assert s.coverage is not None and s.coverage.geom_type == "Polygon"
    xmin, ymin, xmax, ymax = chart_bounds(path)
    assert (xmin, ymin, xmax, ymax) == pytest.approx(s.coverage.bounds)
    box = shapely.box(xmin - 1e-9, ymin - 1e-9, xmax + 1e-9, ymax + 1e-9)
    assert all(box.covers(g) for g in s.lines)
    # Piers (CATSLC 4) are the bulk of the SLCONS.
    assert sum(f.attributes.get("CATSLC") == 4 for f in s.features) > 500


@pytest.mark.parametrize("path", CELLS)
def test_ruined_and_submerged_slcons_excluded(path):
    _need(path)
    geoms, values = _raw(path, "SLCONS", ["LNAM", "CONDTN", "WATLEV"])
    lines = shapely.get_type_id(geoms) != 0
    bad = lines & ((values["CONDTN"] == 2) | (values["WATLEV"] == 3))
    assert bad.sum() > 20  # 33 + 75 in US5MD1MC, 109 + 148 (overlapping) in US5WA22M
    bad_lnams = set(values["LNAM"][bad])

    s = read_shoreline(path, ["SLCONS"])
    got = [f for f in s.features if f.feature == "SLCONS"]
    assert got
    assert not any(f.attributes.get("CONDTN") == 2 for f in got)
    assert not any(f.attributes.get("WATLEV") == 3 for f in got)
    assert not bad_lnams & {f.attributes["LNAM"] for f in got}
    kept_lnams = set(values["LNAM"][lines & ~bad])
    assert {f.attributes["LNAM"] for f in got} == kept_lnams

    structures = read_structures(path)
    assert {f.attributes["LNAM"] for f in structures} == kept_lnams


def test_updates_applied_on_us5wa22m():
    """The .001-.004 update files beside US5WA22M.000 are applied.

    With UPDATES=IGNORE, DSID_UPDN is 0 and coastline 022601280ED10032 is at record
    version 1; applying the 4 updates gives update number 4 and modifies its geometry
    (RVER 2). The DEPARE layer also loses one feature (365 -> 364).
    """
    _need(WA)
    _, dsid = _raw(WA, "DSID", ["DSID_UPDN"])
    assert list(dsid["DSID_UPDN"]) == ["4"]
    _, dsid0 = _raw(WA, "DSID", ["DSID_UPDN"], UPDATES="IGNORE")
    assert list(dsid0["DSID_UPDN"]) == ["0"]

    lnam = "022601280ED10032"
    applied_g, applied = _raw(WA, "COALNE", ["LNAM", "RVER"])
    ignored_g, ignored = _raw(WA, "COALNE", ["LNAM", "RVER"], UPDATES="IGNORE")
    a = int(np.flatnonzero(applied["LNAM"] == lnam)[0])
    b = int(np.flatnonzero(ignored["LNAM"] == lnam)[0])
    assert applied["RVER"][a] > ignored["RVER"][b]
    assert not applied_g[a].equals(ignored_g[b])

    # read_shoreline returns the updated geometry, not the base-cell one.
    s = read_shoreline(WA, ["COALNE"])
    mine = [f.geometry for f in s.features if f.attributes.get("LNAM") == lnam]
    assert len(mine) == 1
    assert mine[0].equals(applied_g[a])
    assert not mine[0].equals(ignored_g[b])

    def count(**o):
        return pyogrio.read_info(str(WA), layer="DEPARE", **{**S57_OPEN_OPTIONS, **o})["features"]
    assert (count(), count(UPDATES="IGNORE")) == (364, 365)


def test_updates_removed_beside_an_unchanged_cell_are_not_served_from_memory(tmp_path, monkeypatch):
    """What a process keeps of a chart follows its update files, not the base cell's stamp alone:
    the same US5WA22M.000 read with its four updates, then (in the same process, the base cell
    untouched) with none of them, gives the base cell's coastline the second time."""
    _need(WA)
    monkeypatch.setenv("SHOREVIZ_NO_CACHE", "1")
    cell = tmp_path / WA.name
    for q in sorted(WA.parent.glob("US5WA22M.*")):
        (tmp_path / q.name).write_bytes(q.read_bytes())
    lnam = "022601280ED10032"
    applied_g, applied = _raw(WA, "COALNE", ["LNAM"])
    ignored_g, ignored = _raw(WA, "COALNE", ["LNAM"], UPDATES="IGNORE")
    updated = applied_g[int(np.flatnonzero(applied["LNAM"] == lnam)[0])]
    base = ignored_g[int(np.flatnonzero(ignored["LNAM"] == lnam)[0])]

    def coastline():
        mine = [f.geometry for f in read_shoreline(cell, ["COALNE"]).features if f.attributes.get("LNAM") == lnam]
        assert len(mine) == 1
        return mine[0]

    assert coastline().equals(updated)
    for q in tmp_path.glob("US5WA22M.00[1-9]"):
        q.unlink()
    assert coastline().equals(base) and not base.equals(updated)


@pytest.mark.parametrize(("path", "expected"), [(MD, 0.16), (WA, 0.31)], ids=["US5MD1MC", "US5WA22M"])
def test_lndare_border_excludes_coverage_edge(path, expected):
    _need(path)
    geoms, _ = _raw(path, "LNDARE", [])
    polygons = geoms[np.isin(shapely.get_type_id(geoms), [3, 6])]
    full = float(shapely.length(shapely.boundary(polygons)).sum())

    s = read_shoreline(path, ["lndare"])
    assert s.requested == ("LNDARE",)
    assert all(f.feature == "LNDARE" for f in s.features)
    from_poly = [f.geometry for f in s.features if f.from_polygon]
    kept = sum(g.length for g in from_poly)
    removed = 1 - kept / full
    assert 0.1 < removed < 0.45
    assert removed == pytest.approx(expected, abs=0.03)

    coverage_edge = read_coverage(path).boundary
    for g in from_poly:
        # No remaining piece lies along the coverage edge (touching it at an end is fine).
        on_edge = g.intersection(coverage_edge.buffer(1e-7)).length
        assert on_edge < 1e-6


@pytest.mark.parametrize("path", CELLS)
def test_bbox_filters_and_clips(path):
    _need(path)
    bbox = INNER_BBOX[path]
    everything = read_shoreline(path)
    inside = read_shoreline(path, bbox=bbox)
    assert 0 < len(inside.features) < len(everything.features)
    box = shapely.box(*bbox)
    assert all(g.intersects(box) for g in inside.lines)
    assert all(box.buffer(1e-9).covers(g) for g in inside.lines)

    land = read_shoreline(path, ["LNDARE"], bbox=bbox)
    assert all(box.buffer(1e-9).covers(g) for g in land.lines)
    assert all(box.buffer(1e-9).covers(p) for p in read_land(path, bbox=bbox))
    assert all(box.buffer(1e-9).covers(f.geometry) for f in read_structures(path, bbox=bbox))


@pytest.mark.parametrize("path", CELLS)
def test_bbox_in_the_middle_of_nowhere_is_empty_not_an_error(path):
    _need(path)
    s = read_shoreline(path, bbox=NOWHERE)
    assert s.features == () and s.lines == ()
    assert s.is_s57 and s.coverage is not None
    assert read_shoreline(path, ["LNDARE"], bbox=NOWHERE).features == ()
    assert read_land(path, bbox=NOWHERE) == []
    assert read_structures(path, bbox=NOWHERE) == []


@pytest.mark.parametrize("path", CELLS)
def test_land_and_structures(path):
    _need(path)
    land = read_land(path)
    assert land and all(p.geom_type == "Polygon" and p.area > 0 for p in land)
    structures = read_structures(path)
    assert structures and all(f.feature == "SLCONS" for f in structures)
    rings = [f for f in structures if f.from_polygon]
    assert all(f.geometry.is_closed for f in rings)


def test_wa_coverage_uses_catcov_1_only():
    _need(WA)
    geoms, values = _raw(WA, "M_COVR", ["CATCOV"])
    assert sorted(values["CATCOV"]) == [1, 2]
    cov = read_coverage(WA)
    assert cov.equals(geoms[values["CATCOV"] == 1][0])


def test_unknown_s57_feature_name():
    _need(MD)
    with pytest.raises(ChartError, match=r"US5MD1MC\.000: unknown shoreline feature 'DEPARE'.*COALNE, SLCONS, LNDARE"):
        read_shoreline(MD, ["COALNE", "DEPARE"])
    assert KNOWN_FEATURES == ("COALNE", "SLCONS", "LNDARE")


# --------------------------------------------------------------------------- generic files


PIER = shapely.LineString([(-76.48, 38.97), (-76.47, 38.975)])
ISLAND = shapely.Polygon(
    [(-76.46, 38.96), (-76.45, 38.96), (-76.45, 38.97), (-76.46, 38.97)],
    holes=[[(-76.457, 38.963), (-76.453, 38.963), (-76.453, 38.967), (-76.457, 38.967)]],
)


def _write(path: Path, layer: str, geoms, geometry_type: str, crs="EPSG:4326", driver=None, **kw):
    wkb = np.array([shapely.to_wkb(g) for g in geoms], dtype=object)
    names = ["OBJNAM"]
    values = [np.array([f"{layer}{i}" for i in range(len(geoms))], dtype=object)]
    raw_write(str(path), wkb, values, names, layer=layer, geometry_type=geometry_type, crs=crs, driver=driver, **kw)


def test_geopackage_line_and_polygon_layers(tmp_path):
    path = tmp_path / "harbour.gpkg"
    _write(path, "piers", [PIER], "LineString", driver="GPKG")
    _write(path, "land", [ISLAND], "Polygon", driver="GPKG", append=True)
    assert not is_s57(path)
    assert read_coverage(path) is None

    s = read_shoreline(path)
    assert not s.is_s57 and s.coverage is None
    assert set(s.requested) == {"piers", "land"}
    piers = [f for f in s.features if f.feature == "piers"]
    rings = [f for f in s.features if f.feature == "land"]
    assert len(piers) == 1 and piers[0].geometry.equals(PIER) and not piers[0].from_polygon
    assert piers[0].attributes["OBJNAM"] == "piers0"
    assert len(rings) == 2 and all(f.from_polygon and f.geometry.is_closed for f in rings)
    assert chart_bounds(path) == pytest.approx((-76.48, 38.96, -76.45, 38.975))

    only = read_shoreline(path, ["PIERS"])
    assert only.requested == ("piers",) and len(only.features) == 1
    with pytest.raises(ChartError, match=r"harbour\.gpkg: no layer 'SLCONS'.*piers"):
        read_shoreline(path, ["SLCONS"])

    land = read_land(path)
    assert len(land) == 1 and land[0].equals(ISLAND)
    assert read_structures(path) == []

    # bbox around the pier only: the island is not read; pier clipped to the box.
    s = read_shoreline(path, bbox=(-76.48, 38.965, -76.475, 38.98))
    assert [f.feature for f in s.features] == ["piers"]
    assert s.lines[0].length < PIER.length
    assert read_shoreline(path, bbox=NOWHERE).features == ()


def test_geojson_line_and_polygon(tmp_path):
    path = tmp_path / "shore.geojson"
    collection = {
        "type": "FeatureCollection",
        "features": [
            {"type": "Feature", "properties": {"OBJNAM": "pier"}, "geometry": shapely.geometry.mapping(PIER)},
            {"type": "Feature", "properties": {}, "geometry": shapely.geometry.mapping(ISLAND)},
            {"type": "Feature", "properties": {}, "geometry": {"type": "Point", "coordinates": [-76.4, 38.9]}},
            {
                "type": "Feature",
                "properties": {},
                "geometry": {
                    "type": "MultiLineString",
                    "coordinates": [[[-76.44, 38.95], [-76.43, 38.95]], [[-76.44, 38.96], [-76.43, 38.96]]],
                },
            },
        ],
    }
    path.write_text(json.dumps(collection))
    s = read_shoreline(path)
    assert len(s.features) == 1 + 2 + 2  # pier, two rings, exploded multiline; point dropped
    assert all(shapely.get_type_id(g) == 1 for g in s.lines)
    assert sum(f.from_polygon for f in s.features) == 2


def test_projected_geojson_is_reprojected(tmp_path):
    from pyproj import Transformer

    to_utm = Transformer.from_crs("EPSG:4326", "EPSG:32618", always_xy=True)
    utm_pier = shapely.transform(PIER, lambda xy: np.column_stack(to_utm.transform(xy[:, 0], xy[:, 1])))
    path = tmp_path / "utm.geojson"
    _write(path, "utm", [utm_pier], "LineString", crs="EPSG:32618", driver="GeoJSON")
    assert "32618" in path.read_text()

    s = read_shoreline(path)
    (line,) = s.lines
    assert np.allclose(np.asarray(line.coords), np.asarray(PIER.coords), atol=1e-7)
    # The UTM extent, reprojected, is a slightly larger (conservative) lon/lat box.
    bounds = chart_bounds(path)
    assert shapely.box(*bounds).buffer(1e-9).covers(PIER)
    assert bounds == pytest.approx(PIER.bounds, abs=1e-3)
    clipped = read_shoreline(path, bbox=(-76.48, 38.96, -76.475, 38.98))
    assert len(clipped.features) == 1 and clipped.lines[0].length < PIER.length


def test_geojson_without_crs_is_lonlat(tmp_path):
    path = tmp_path / "plain.json"
    path.write_text(json.dumps({"type": "Feature", "properties": {}, "geometry": shapely.geometry.mapping(PIER)}))
    assert read_shoreline(path).lines[0].equals(PIER)


# --------------------------------------------------------------------------- errors


def test_error_text_file(tmp_path):
    path = tmp_path / "foo.txt"
    path.write_text("just some words\n")
    with pytest.raises(ChartError, match=r"foo\.txt: not a vector chart"):
        read_shoreline(path)


def test_error_jpeg_bytes(tmp_path):
    path = tmp_path / "photo.jpg"
    path.write_bytes(b"\xff\xd8\xff\xe0\x00\x10JFIF\x00\x01\x01" + bytes(200) + b"\xff\xd9")
    with pytest.raises(ChartError, match=r"photo\.jpg: not a vector chart"):
        read_shoreline(path)
    with pytest.raises(ChartError, match="not a vector chart"):
        is_s57(path)


def test_error_missing_file_and_directory(tmp_path):
    with pytest.raises(ChartError, match=r"nope\.000: not a vector chart \(no such file\)"):
        read_shoreline(tmp_path / "nope.000")
    with pytest.raises(ChartError, match="not a vector chart .it is a directory"):
        read_shoreline(tmp_path)


def test_error_empty_feature_collection(tmp_path):
    path = tmp_path / "empty.geojson"
    path.write_text('{"type": "FeatureCollection", "features": []}')
    with pytest.raises(ChartError, match=r"empty\.geojson: no shoreline features"):
        read_shoreline(path)
    with pytest.raises(ChartError, match="no shoreline features"):
        read_shoreline(path, bbox=(0, 0, 1, 1))


def test_error_only_points(tmp_path):
    path = tmp_path / "points.geojson"
    point = {"type": "Feature", "properties": {}, "geometry": {"type": "Point", "coordinates": [1.0, 2.0]}}
    path.write_text(json.dumps({"type": "FeatureCollection", "features": [point]}))
    with pytest.raises(ChartError, match=r"points\.geojson: no shoreline features"):
        read_shoreline(path)


def test_error_messages_are_one_line(tmp_path):
    path = tmp_path / "foo.txt"
    path.write_text("x")
    with pytest.raises(ChartError) as info:
        read_shoreline(path)
    assert "\n" not in str(info.value)
    assert isinstance(info.value, ValueError)
