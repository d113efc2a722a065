"""Real photos with ground-control truth (issue 23): every shared real frame, started from its
truth rotated by a gimbal-like error, plus the Narrabeen still from its own XMP.

    python benchmarks/real_photos.py [--seeds 1] [--sites narrabeen,duck,tower,still] [--jobs 1]
        [--frames N] [--json rows.json] [--args "edges=auto tolerance=0.3"] [-v]

Data: ``../shared/data/real/`` (see its README). Each frame is corrected as a user runs it:
``shoreviz correct FRAME --chart LINE --camera CAM --shore-height H --lat .. --lon .. --alt ..
--yaw .. --pitch .. --roll ..`` (in-process, no recording), with the camera and the shoreline
in one sea-level datum (AHD at Narrabeen, NAVD88 at Duck). The start is the truth turned by
a random rotation of azimuth +-2, tilt +-2 and swing +-1 deg (uniform, per seed). The still
(``snapshotNarrabeen.JPG``) starts from its own XMP with the sensor table's approximate
camera; its reference is the mean of the video frames' GCP solutions (the same hover, the
same second; a different camera).

``duck+pier`` adds a 3-D line along the pier deck through GCPs 1-3 (at their own heights) to the
survey line, which is not this storm day's waterline (``duck`` alone must never be ``ok``).

Printed per run: the status, the start's and the answer's total rotation from the truth
(one angle, deg), the answer's azimuth / tilt / swing errors and its honest std as azimuth /
tilt / swing (``std_ats_deg``). Then per site: ``ok``
count, ``ok`` within the site's tolerance (1.0 deg at Narrabeen, whose truth is loose; 0.3
deg at Duck), and wrong ``ok`` (beyond it): the worst output.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import math
import shlex
import sys
import tempfile
import time
import zlib
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from shoreviz.drone.pipeline import correct
from shoreviz.drone.resolve import Overrides
from shoreviz.errors import ShorevizError
from shoreviz.geo.frames import (
    angles_from_camera_rotation,
    ats_from_camera,
    camera_from_ats,
    camera_from_enu,
    rotation_angle_deg,
    wrap_deg,
)

ROOT = Path(__file__).resolve().parents[1]
REAL = ROOT.parent / "shared" / "data" / "real"
TOL_DEG = {"narrabeen": 1.0, "still": 1.0, "duck": 0.3, "duck+pier": 0.3, "tower": 0.3}


@dataclass(frozen=True)
class Frame:
    """One real frame: where it is, its camera, its line, its truth (paper angles)."""

    site: str
    photo: Path
    camera: Path | None
    chart: Path
    shore_height_m: float
    lat_deg: float
    lon_deg: float
    alt_m: float
    truth_deg: tuple[float, float, float]
    from_xmp: bool = False


def _rows(path: Path):
    return list(csv.DictReader(path.open()))


def duck_pier_chart(out: Path) -> Path:
    """The Duck survey line plus a 3-D line along the pier deck through GCPs 1-3 (NC State Plane,
    NAVD88; GCP 4 is a dune target, not on the deck), as one GeoJSON the tool reads as a chart."""
    from pyproj import Transformer

    to_ll = Transformer.from_crs("EPSG:32119", "EPSG:4326", always_xy=True)
    rows = [[float(x) for x in ln.split(",")] for ln in (REAL / "duck" / "gcps_ncsp_navd88.txt").read_text().split()]
    deck = [list(to_ll.transform(x, y)) + [z] for n, x, y, z in rows if int(n) in (1, 2, 3)]
    survey = json.loads((REAL / "duck" / "DUCK_reference_shoreline.geojson").read_text())
    survey["features"].append({"type": "Feature", "properties": {"name": "pier deck, GCPs 1-3"},
                               "geometry": {"type": "LineString", "coordinates": deck}})
    survey.pop("crs", None)
    out.write_text(json.dumps(survey))
    return out


def frames(sites: set[str], n_max: int | None, pier_chart: Path | None = None) -> list[Frame]:
    out: list[Frame] = []
    nb = REAL / "narrabeen"
    nb_line = nb / "NARRABEEN_reference_shoreline.geojson"
    nb_rows = _rows(nb / "truth.csv")
    if "narrabeen" in sites:
        out += [Frame("narrabeen", nb / r["frame"], nb / "camera_video.json", nb_line, 0.7, float(r["lat_deg"]),
                      float(r["lon_deg"]), float(r["height_ahd_m"]),
                      (float(r["yaw_deg"]), float(r["pitch_deg"]), float(r["roll_deg"])))
                for r in nb_rows[:n_max]]
    if "still" in sites:
        # reference: the mean orientation of the video frames' GCP solutions (chordal mean)
        m = sum(camera_from_enu(float(r["yaw_deg"]), float(r["pitch_deg"]), float(r["roll_deg"])) for r in nb_rows)
        u, _s, vt = np.linalg.svd(m)
        ref = angles_from_camera_rotation(u @ vt)
        out.append(Frame("still", nb / "snapshotNarrabeen.JPG", None, nb_line, 0.7, math.nan, math.nan, math.nan,
                         ref, from_xmp=True))
    dk = REAL / "duck"
    for site, chart in (("duck", dk / "DUCK_reference_shoreline.geojson"), ("duck+pier", pier_chart)):
        if site not in sites:
            continue
        rows = _rows(dk / "truth_2hz.csv")
        out += [Frame(site, dk / f"{1000 + int(r['tif_frame']):08d}.jpg", dk / "camera.json", chart, 0.4,
                      float(r["lat_deg"]), float(r["lon_deg"]), float(r["height_navd88_m"]),
                      (float(r["yaw_deg"]), float(r["pitch_deg"]), float(r["roll_deg"])))
                for r in rows[:n_max] if (dk / f"{1000 + int(r['tif_frame']):08d}.jpg").exists()]
    tw = REAL / "duck_tower"
    if "tower" in sites:
        out += [Frame("tower", tw / r["frame"], tw / r["camera"], tw / "DUCK_reference_shoreline.geojson", 0.4,
                      float(r["lat_deg"]), float(r["lon_deg"]), float(r["height_navd88_m"]),
                      (float(r["yaw_deg"]), float(r["pitch_deg"]), float(r["roll_deg"])))
                for r in _rows(tw / "truth.csv")[:n_max]]
    return out


def gimbal_error_start(truth_deg, rng) -> tuple[float, float, float]:
    """The truth turned by azimuth +-2, tilt +-2, swing +-1 deg (uniform): paper angles."""
    az, tilt, swing = ats_from_camera(camera_from_enu(*truth_deg))
    d = rng.uniform([-2.0, -2.0, -1.0], [2.0, 2.0, 1.0])
    return angles_from_camera_rotation(camera_from_ats(az + d[0], tilt + d[1], swing + d[2]))


def ats_error(answer_deg, truth_deg) -> tuple[float, float, float]:
    a = ats_from_camera(camera_from_enu(*answer_deg))
    t = ats_from_camera(camera_from_enu(*truth_deg))
    return float(wrap_deg(a[0] - t[0])), a[1] - t[1], float(wrap_deg(a[2] - t[2]))


def params_for(fr: Frame, extra: dict | None = None):
    """The correction parameters of ``correct`` with its defaults (the CLI's own options and their
    parsing, so ``--args`` means what it says) for this frame's shoreline height, plus ``extra``."""
    from shoreviz.cli.options import CorrectionOptions, correct_inputs

    opts = dataclasses.asdict(CorrectionOptions(shore_height=fr.shore_height_m)) | {"keep_image": False}
    opts.update(extra or {})
    return correct_inputs(**opts)


def overrides_for(fr: Frame, start) -> Overrides:
    """The frame's position and camera, and the start's angles (paper convention)."""
    return Overrides(lat_deg=fr.lat_deg, lon_deg=fr.lon_deg, alt_m=fr.alt_m, yaw_deg=start[0], pitch_deg=start[1],
                     roll_deg=start[2], camera_file=str(fr.camera) if fr.camera else None)


def run_one(job) -> dict:
    fr, seed, extra = job
    params = params_for(fr, extra)
    if fr.from_xmp:
        start = None
        ov = Overrides()
    else:
        rng = np.random.default_rng(1000 * seed + zlib.crc32(fr.photo.name.encode()) % 1000)
        start = gimbal_error_start(fr.truth_deg, rng)
        ov = overrides_for(fr, start)
    t0 = time.perf_counter()
    row = {"site": fr.site, "photo": fr.photo.name, "seed": seed}
    try:
        r = correct(fr.photo, fr.chart, params, ov)
    except ShorevizError as e:
        return {**row, "status": "error", "error": str(e), "seconds": time.perf_counter() - t0}
    start = r.setup.initial_deg
    truth_r = camera_from_enu(*fr.truth_deg)
    row.update(status=str(r.status), seconds=time.perf_counter() - t0,
               start_error_deg=rotation_angle_deg(camera_from_enu(*start), truth_r),
               warnings=[w.code for w in r.warnings], edges=r.edge_map.source if r.edge_map is not None else None,
               std_ats_deg=r.std_ats_deg)
    if r.corrected_deg is not None:
        row.update(error_deg=rotation_angle_deg(camera_from_enu(*r.corrected_deg), truth_r),
                   ats_error_deg=ats_error(r.corrected_deg, fr.truth_deg), corrected_deg=list(r.corrected_deg))
    return row


def _line(row: dict) -> str:
    if row["status"] == "error":
        return f"{row['site']:9s} {row['photo']:28s} s{row['seed']} error: {row['error']}"
    e = row.get("error_deg")
    ats = row.get("ats_error_deg")
    tail = (f"answer {e:6.3f} deg  (az {ats[0]:+.3f} tilt {ats[1]:+.3f} swing {ats[2]:+.3f})" if e is not None
            else "no answer")
    sa = row.get("std_ats_deg")
    std = f"  std {sa[0]:.2f}/{sa[1]:.2f}/{sa[2]:.2f}" if sa else ""
    return (f"{row['site']:9s} {row['photo']:28s} s{row['seed']} {row['status']:12s} "
            f"start {row['start_error_deg']:5.2f}"
            f" -> {tail}{std}  {row.get('edges') or '-'} edges  {row['seconds']:.1f} s")


def summary(rows: list[dict]) -> list[str]:
    out = []
    for site in TOL_DEG:
        rs = [r for r in rows if r["site"] == site]
        if not rs:
            continue
        tol = TOL_DEG[site]
        ok = [r for r in rs if r["status"] == "ok"]
        good = [r for r in ok if r["error_deg"] <= tol]
        statuses = {s: sum(r["status"] == s for r in rs) for s in sorted({r["status"] for r in rs})}
        errs = [r["error_deg"] for r in rs if "error_deg" in r]
        med = f"{np.median(errs):.3f}" if errs else "-"
        out.append(f"{site}: {len(rs)} runs; ok {len(ok)} ({len(good)} within {tol} deg, "
                   f"{len(ok) - len(good)} wrong ok); statuses {statuses}; median total error of the answers {med} deg")
        hz = [r["ats_error_deg"] for r in rs if r["status"] == "horizon_only"]
        if hz:  # the horizon fixes tilt and swing only (the azimuth is the start's)
            out.append(f"  horizon_only {len(hz)}: |tilt| at most {max(abs(e[1]) for e in hz):.3f} deg, "
                       f"|swing| at most {max(abs(e[2]) for e in hz):.3f} deg")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--sites", default="narrabeen,still,duck,duck+pier,tower")
    ap.add_argument("--frames", type=int, default=None, help="at most this many frames per site")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--json", type=Path, default=None, help="write every run's row here")
    ap.add_argument("--args", default="", help="correction options as python keyword=value pairs, e.g. "
                    "\"sigma_max=2.5 tolerance=0.3\" (the names of cli.options.correct_inputs)")
    ap.add_argument("--verbose", "-v", action="store_true")
    a = ap.parse_args(argv)
    if not REAL.exists():
        sys.exit(f"no real frames under {REAL}")
    extra = {}
    for kv in shlex.split(a.args):
        k, v = kv.split("=", 1)
        if v.lower() in ("true", "false"):  # e.g. adapt_edges=false
            extra[k] = v.lower() == "true"
            continue
        try:
            extra[k] = float(v)
        except ValueError:
            extra[k] = v
    tmp = Path(tempfile.mkdtemp(prefix="shoreviz-real-"))
    fs = frames(set(a.sites.split(",")), a.frames, duck_pier_chart(tmp / "duck_survey_and_pier.geojson"))
    jobs = [(f, s, extra) for s in range(a.seeds) for f in fs if not (f.from_xmp and s > 0)]
    rows = []
    t0 = time.perf_counter()
    with ProcessPoolExecutor(a.jobs) if a.jobs > 1 else _Serial() as ex:
        for row in ex.map(run_one, jobs):
            rows.append(row)
            print(_line(row), flush=True)
    print(f"{len(rows)} runs in {time.perf_counter() - t0:.0f} s")
    for line in summary(rows):
        print(line)
    if a.json:
        a.json.write_text(json.dumps(rows, indent=1))
    return 0


class _Serial:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def map(self, fn, items):
        return map(fn, items)


if __name__ == "__main__":
    raise SystemExit(main())
