"""Chart selection over cells, folders and exchange sets."""

import cv2
import numpy as np
import pytest
import shapely
from conftest import ENC, MD, WA, need
from pyproj import Geod

from shoreviz.drone.catalog import Cell, list_cells, open_catalog, photo_footprint, read_cell, select_cell
from shoreviz.drone.pipeline import CorrectParams
from shoreviz.errors import ChartError
from shoreviz.synthetic import insert_xmp, write_geojson


def test_folder_of_cells_lists_base_cells_only():
    need(MD), need(WA)
    assert list_cells(ENC) == (MD, WA)  # not the US5WA22M updates .001-.004 beside its base cell


def test_exchange_set_by_catalog_or_enc_root(tmp_path):
    root = tmp_path / "ENC_ROOT"
    for cell in (need(MD), need(WA)):
        (root / cell.stem).mkdir(parents=True)
        for f in cell.parent.iterdir():
            (root / cell.stem / f.name).symlink_to(f)
    (root / "CATALOG.031").write_bytes(b"")  # its folder is the exchange set
    expected = (root / "US5MD1MC" / "US5MD1MC.000", root / "US5WA22M" / "US5WA22M.000")
    assert list_cells(root / "CATALOG.031") == expected
    assert list_cells(root) == expected


def test_one_file_is_the_only_cell(tmp_path):
    assert list_cells(need(MD)) == (MD,)
    chart = tmp_path / "lines.geojson"
    write_geojson(chart, [(shapely.LineString([(18.50, 54.50), (18.51, 54.52)]), {})])
    cell = read_cell(chart)
    assert cell.usage_band is None and cell.scale is None
    assert cell.coverage.equals(shapely.box(18.50, 54.50, 18.51, 54.52))  # the data's extent


def test_no_cells_or_no_path_is_a_chart_error(tmp_path):
    (tmp_path / "notes.txt").write_text("no cells")
    with pytest.raises(ChartError, match="no S-57 cells"):
        list_cells(tmp_path)
    with pytest.raises(ChartError, match="no such chart"):
        list_cells(tmp_path / "missing")


def test_shared_cells_band_scale_and_coverage():
    md, wa = open_catalog(need(ENC))
    assert (md.usage_band, md.scale) == (5, 12000) and (wa.usage_band, wa.scale) == (5, 15000)
    assert md.coverage.contains(shapely.Point(-76.48, 38.97))  # Annapolis
    assert wa.coverage.contains(shapely.Point(-122.42, 47.27))  # Tacoma
    assert not md.coverage.intersects(wa.coverage)
    assert md.describe() == "US5MD1MC.000 (band 5, 1:12,000)"


def _cell(name, box, band, scale):
    return Cell(name, shapely.box(*box), band, scale)


def test_select_prefers_coverage_then_band_then_scale():
    fp = shapely.box(0.4, 0.4, 0.6, 0.6)
    approach = _cell("approach.000", (0, 0, 1, 1), 4, 22000)
    harbour = _cell("harbour.000", (0.3, 0.3, 0.7, 0.7), 5, 12000)
    harbour_small_scale = _cell("harbour2.000", (0.3, 0.3, 0.7, 0.7), 5, 20000)
    berth = _cell("berth.000", (0.5, 0.3, 0.7, 0.7), 6, 5000)  # covers only half the footprint
    sel = select_cell((approach, harbour_small_scale, harbour, berth), fp)
    assert sel.cell is harbour and sel.covered_fraction == 1.0 and sel.warning() is None
    assert select_cell((approach, berth), fp).cell is approach
    part = select_cell((berth,), fp)
    assert part.cell is berth and part.covered_fraction == pytest.approx(0.5)
    code, message = part.warning()
    assert code == "partial_chart_coverage" and "50%" in message
    assert select_cell((approach,), shapely.box(2, 2, 3, 3)) is None


def test_footprint_of_a_nadir_photo(tmp_path):
    # 400 x 300 px, f = 300 px, 100 m above the shoreline: 133.3 m x 100 m on the ground
    lat, lon = 38.97, -76.48
    ok, buf = cv2.imencode(".jpg", np.full((300, 400, 3), 90, np.uint8))
    photo = tmp_path / "nadir.jpg"
    photo.write_bytes(insert_xmp(buf.tobytes(), {
        "GpsLatitude": f"{lat}", "GpsLongtitude": f"{lon}", "AbsoluteAltitude": "102.0",
        "GimbalYawDegree": "0", "GimbalPitchDegree": "-90", "GimbalRollDegree": "0",
        "DewarpData": "2020-01-01;300,300,0,0,0,0,0,0,0", "DewarpFlag": "0"}))
    fp = photo_footprint(photo, CorrectParams(shore_height_m=2.0))
    x0, y0, x1, y1 = fp.bounds
    geod = Geod(ellps="WGS84")
    assert geod.inv(x0, lat, x1, lat)[2] == pytest.approx(400 / 300 * 100, rel=1e-3)
    assert geod.inv(lon, y0, lon, y1)[2] == pytest.approx(300 / 300 * 100, rel=1e-3)
    assert fp.centroid.x == pytest.approx(lon, abs=1e-6) and fp.centroid.y == pytest.approx(lat, abs=1e-6)
    md, wa = open_catalog(need(ENC))
    assert select_cell((wa, md), fp).cell is md
