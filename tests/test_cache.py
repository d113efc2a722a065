"""The parsed-chart cache (shoreviz/sources/cache.py), `shoreviz cache`, --no-cache, and lazy imports."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import shapely
from conftest import MD, need

from shoreviz.sources import cache
from shoreviz.sources import chart as chart_mod
from shoreviz.sources.chart import read_land, read_shoreline

HEAVY = ("rerun", "pyogrio", "cv2")


def _geojson(path: Path, lines) -> Path:
    feats = [{"type": "Feature", "properties": {"OBJNAM": f"line{i}"},
              "geometry": {"type": "LineString", "coordinates": [list(p) for p in line]}}
             for i, line in enumerate(lines)]
    path.write_text(json.dumps({"type": "FeatureCollection", "features": feats}))
    return path


LINE_A = [(-76.48, 38.96), (-76.47, 38.97)]
LINE_B = [(-76.46, 38.96), (-76.45, 38.965), (-76.45, 38.97)]


@pytest.fixture
def cache_dir(tmp_path, monkeypatch):
    """A fresh cache folder and an empty in-process memo: every read goes through the disk cache."""
    d = tmp_path / "cache"
    monkeypatch.setenv(cache.ENV_DIR, str(d))
    monkeypatch.delenv(cache.ENV_OFF, raising=False)
    chart_mod._MEMO.clear()
    yield d
    chart_mod._MEMO.clear()


@pytest.fixture
def builds(monkeypatch):
    """Counts the shoreline builds (a parse of the chart file)."""
    calls = []
    real = chart_mod._build_shoreline

    def counting(path, features):
        calls.append(str(path))
        return real(path, features)

    monkeypatch.setattr(chart_mod, "_build_shoreline", counting)
    return calls


def _entries(d: Path) -> list[Path]:
    return sorted(d.glob(f"charts/*/*{cache.SUFFIX}"))


def _lines(s) -> list[str]:
    return [f.geometry.wkt for f in s.features]


# --------------------------------------------------------------------------- keys


def test_key_follows_the_content_of_the_cell_its_updates_and_the_selection(tmp_path):
    cell = tmp_path / "AB12345.000"
    cell.write_bytes(b"base cell v1")
    k0 = cache.content_key(cell, "shoreline", None)
    assert cache.content_key(cell, "shoreline", None) == k0
    assert cache.content_key(cell, "shoreline", ["LNDARE"]) != k0
    assert cache.content_key(cell, "land", None) != k0

    upd = tmp_path / "AB12345.001"
    upd.write_bytes(b"update 1")
    k1 = cache.content_key(cell, "shoreline", None)
    assert k1 != k0  # a new update file beside the cell
    upd.write_bytes(b"update 1, edited")
    assert cache.content_key(cell, "shoreline", None) not in (k0, k1)
    upd.unlink()
    assert cache.content_key(cell, "shoreline", None) == k0
    (tmp_path / "OTHER.001").write_bytes(b"another cell's update")
    assert cache.content_key(cell, "shoreline", None) == k0  # not this cell's

    cell.write_bytes(b"base cell v2")
    assert cache.content_key(cell, "shoreline", None) != k0

    copy = tmp_path / "elsewhere" / "COPY.000"
    copy.parent.mkdir()
    copy.write_bytes(b"base cell v2")
    assert cache.content_key(copy, "shoreline", None) == cache.content_key(cell, "shoreline", None)


# --------------------------------------------------------------------------- served, never stale


def test_second_read_is_served_from_the_disk_cache(tmp_path, cache_dir, builds):
    path = _geojson(tmp_path / "shore.geojson", [LINE_A, LINE_B])
    first = read_shoreline(path)
    assert len(builds) == 1 and _entries(cache_dir)
    chart_mod._MEMO.clear()  # as a new process
    again = read_shoreline(path)
    assert len(builds) == 1
    assert _lines(again) == _lines(first) and again.requested == first.requested
    assert [dict(f.attributes) for f in again.features] == [dict(f.attributes) for f in first.features]


def test_an_edited_chart_is_never_served_stale(tmp_path, cache_dir, builds):
    path = _geojson(tmp_path / "shore.geojson", [LINE_A])
    assert len(read_shoreline(path).features) == 1
    _geojson(path, [LINE_A, LINE_B])
    assert len(read_shoreline(path).features) == 2
    chart_mod._MEMO.clear()
    assert len(read_shoreline(path).features) == 2
    assert len(builds) == 2


def test_bbox_clips_the_cached_lines_as_a_direct_read_does(tmp_path, cache_dir):
    path = _geojson(tmp_path / "shore.geojson", [LINE_A, LINE_B])
    box = (-76.475, 38.955, -76.465, 38.975)
    s = read_shoreline(path, bbox=box)
    assert len(s.features) == 1 and s.features[0].attributes["OBJNAM"] == "line0"
    assert s.lines[0].equals(shapely.clip_by_rect(shapely.LineString(LINE_A), *box))
    assert read_shoreline(path, bbox=(10.0, 10.0, 10.1, 10.1)).features == ()


@pytest.mark.parametrize("damage", ["flip", "truncate", "garbage", "empty"])
def test_a_corrupt_entry_is_rebuilt_not_trusted(tmp_path, cache_dir, builds, damage):
    path = _geojson(tmp_path / "shore.geojson", [LINE_A, LINE_B])
    first = _lines(read_shoreline(path))
    for e in _entries(cache_dir):
        data = bytearray(e.read_bytes())
        if damage == "flip":
            data[-5] ^= 0xFF
        elif damage == "truncate":
            data = data[: len(data) // 2]
        elif damage == "garbage":
            data = bytearray(b"\x80\x04not an entry at all")
        else:
            data = bytearray()
        e.write_bytes(bytes(data))
    chart_mod._MEMO.clear()
    assert _lines(read_shoreline(path)) == first
    assert len(builds) == 2  # rebuilt
    chart_mod._MEMO.clear()
    assert _lines(read_shoreline(path)) == first
    assert len(builds) == 2  # and the rewritten entry is good


def test_an_entry_of_another_version_is_rebuilt(tmp_path, cache_dir, builds, monkeypatch):
    path = _geojson(tmp_path / "shore.geojson", [LINE_A])
    real = cache.__version__
    monkeypatch.setattr(cache, "__version__", "0.0.1-older")
    read_shoreline(path)
    monkeypatch.setattr(cache, "__version__", real)
    chart_mod._MEMO.clear()
    assert len(read_shoreline(path).features) == 1
    assert len(builds) == 2
    header = json.loads(_entries(cache_dir)[0].read_bytes().split(b"\n")[1])
    assert header["version"] == cache.__version__


def test_unwritable_cache_folder_is_a_warning_and_the_read_goes_on(tmp_path, monkeypatch, capfd):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    monkeypatch.setenv(cache.ENV_DIR, str(blocker / "cache"))  # cannot be created, even by root
    monkeypatch.setattr(cache, "_warned", set())
    chart_mod._MEMO.clear()
    path = _geojson(tmp_path / "shore.geojson", [LINE_A, LINE_B])
    assert len(read_shoreline(path).features) == 2
    assert len(read_land(path)) == 0
    err = capfd.readouterr().err
    assert err.count("shoreviz: warning: chart cache") == 1 and "going on without the cache" in err
    chart_mod._MEMO.clear()


def test_off_switch_writes_nothing(tmp_path, cache_dir, builds, monkeypatch):
    monkeypatch.setenv(cache.ENV_OFF, "1")
    path = _geojson(tmp_path / "shore.geojson", [LINE_A])
    read_shoreline(path)
    chart_mod._MEMO.clear()
    read_shoreline(path)
    assert len(builds) == 2 and not _entries(cache_dir)


def test_entries_hold_no_pickle(tmp_path, cache_dir):
    path = _geojson(tmp_path / "shore.geojson", [LINE_A])
    read_shoreline(path)
    for e in _entries(cache_dir):
        data = e.read_bytes()
        assert data.startswith(b"SHOREVIZ-CHART-CACHE\n") and b"\x80\x04" not in data[:64]


# --------------------------------------------------------------------------- processes share it; the CLI


def _run(code: str, env: dict) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)


def _env(d: Path, **more) -> dict:
    env = dict(os.environ, **{cache.ENV_DIR: str(d)}, **more)
    env.pop(cache.ENV_OFF, None)
    return env


def test_another_process_is_served_without_gdal(tmp_path):
    """What batch workers do: processes with the same cache folder share the parsed charts."""
    cell = need(MD)
    code = ("import sys; from shoreviz.sources.chart import read_shoreline, read_land, chart_bounds\n"
            f"b = chart_bounds({str(cell)!r}); s = read_shoreline({str(cell)!r}, bbox=(-76.49, 38.97, -76.48, 38.98))\n"
            f"n = len(read_land({str(cell)!r}))\n"
            "print(len(s.features), n, 'pyogrio' in sys.modules)")
    env = _env(tmp_path / "shared-cache")
    first = _run(code, env)
    second = _run(code, env)
    assert first.returncode == 0 and second.returncode == 0, first.stderr + second.stderr
    n1, land1, gdal1 = first.stdout.split()
    n2, land2, gdal2 = second.stdout.split()
    assert (n1, land1) == (n2, land2) and int(n1) > 0
    assert gdal1 == "True" and gdal2 == "False"


def test_cache_info_clear_and_no_cache(tmp_path):
    cell = need(MD)
    d = tmp_path / "cli-cache"
    env = _env(d)
    sv = [sys.executable, "-m", "shoreviz"]
    plan = ["check-shape", "--chart", str(cell), "--lat", "38.975", "--lon", "-76.485", "--alt", "100",
            "--yaw", "0", "--shore-height", "0"]
    p = subprocess.run(sv + ["--no-cache"] + plan, capture_output=True, text=True, env=env, timeout=300)
    assert p.returncode == 0, p.stderr
    assert not _entries(d)
    p = subprocess.run(sv + plan, capture_output=True, text=True, env=env, timeout=300)
    assert p.returncode == 0, p.stderr
    n = len(_entries(d))
    assert n >= 2  # bounds/coverage and the shoreline at least

    info = subprocess.run(sv + ["cache", "info", "--json", "-"], capture_output=True, text=True, env=env)
    data = json.loads(info.stdout)
    assert data["directory"] == str(d / "charts") and data["n_entries"] == n and data["enabled"]
    assert data["size_bytes"] == sum(e.stat().st_size for e in _entries(d))

    clear = subprocess.run(sv + ["cache", "clear"], capture_output=True, text=True, env=env)
    assert clear.returncode == 0 and f"removed {n} entries" in clear.stdout
    assert not _entries(d)
    info = subprocess.run(sv + ["cache", "info", "--json", "-"], capture_output=True, text=True, env=env)
    assert json.loads(info.stdout)["n_entries"] == 0


def test_cli_import_loads_no_heavy_library():
    p = _run(f"import sys, shoreviz.cli; print(' '.join(m for m in {HEAVY!r} if m in sys.modules))", dict(os.environ))
    assert p.returncode == 0, p.stderr
    assert p.stdout.split() == []


@pytest.mark.parametrize("argv", [["--help"], ["correct", "--help"], ["correct", "--bogus"], ["batch"],
                                  ["locate", "--help"]])
def test_help_and_option_errors_load_typer_and_rich_only(argv):
    code = ("import sys\nfrom shoreviz.cli import main\nsys.argv = ['shoreviz'] + {!r}\n"
            "try:\n    main()\nexcept SystemExit:\n    pass\n"
            "print('LOADED', ' '.join(m for m in {!r} if m in sys.modules))").format(argv, HEAVY + ("numpy", "shapely"))
    p = _run(code, dict(os.environ))
    loaded = [ln for ln in p.stdout.splitlines() if ln.startswith("LOADED")]
    assert loaded and loaded[-1].split()[1:] == [], p.stdout + p.stderr


@pytest.mark.parametrize("given", [None, "3"])
def test_the_command_line_runs_blas_on_one_thread_unless_told_otherwise(given):
    """The matcher's small products are slower on a BLAS thread pool: the CLI asks for one thread
    before numpy loads, and leaves a user's own setting alone."""
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")}
    if given is not None:
        env["OPENBLAS_NUM_THREADS"] = given
    code = ("import os, sys\nfrom shoreviz.cli import main\nsys.argv = ['shoreviz', '--help']\n"
            "try:\n    main()\nexcept SystemExit:\n    pass\n"
            "print('THREADS', os.environ.get('OPENBLAS_NUM_THREADS'), os.environ.get('MKL_NUM_THREADS'))")
    p = _run(code, env)
    line = [ln for ln in p.stdout.splitlines() if ln.startswith("THREADS")]
    assert line and line[-1].split()[1:] == [given or "1", "1"], p.stdout + p.stderr


def test_resume_of_a_finished_batch_parses_no_chart_and_loads_no_pipeline(tmp_path):
    """Photos whose result is done are skipped without GDAL, the pipeline or rerun."""
    cell = need(MD)
    photos = tmp_path / "flight"
    photos.mkdir()
    out = tmp_path / "out"
    (out / "results").mkdir(parents=True)
    for stem in ("P1", "P2"):
        (photos / f"{stem}.jpg").write_bytes(b"\xff\xd8 not decoded: already done")
        (out / "results" / f"{stem}.json").write_text(json.dumps(
            {"photo": str(photos / f"{stem}.jpg"), "chart": str(cell), "status": "ok", "warnings": [],
             "timings_s": {"total": 1.0}}))
    env = _env(tmp_path / "batch-cache")
    code = ("import sys\nfrom shoreviz.cli import main\n"
            f"sys.argv = ['shoreviz', 'batch', {str(photos)!r}, '--charts', {str(cell)!r}, '--out', {str(out)!r}, "
            "'--shore-height', '0', '--no-recording']\n"
            "try:\n    main()\nexcept SystemExit as e:\n    print('EXIT', e.code)\n"
            "print('LOADED', ' '.join(m for m in ('pyogrio', 'rerun', 'shoreviz.drone.pipeline') if m in sys.modules))")
    first = _run(code, env)  # the first resume reads the cell into the cache
    second = _run(code, env)
    for p in (first, second):
        assert "EXIT 0" in p.stdout and "2 of 2 photos have results" in p.stdout, p.stdout + p.stderr
    assert second.stdout.splitlines()[-1].split()[1:] == []
