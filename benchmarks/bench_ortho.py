"""Benchmark of `shoreviz ortho` and of the orthority export's round trip on simulated photos.

    python benchmarks/bench_ortho.py [--repeats 3] [--poses 30]

Orthophoto: one simulated 5472 x 3648 photo (the paper's camera, distorted; the demo harbour,
100 m above the water, INS errors 1.5/0.8/0.6 deg). Prints the grid (size, resolution), and for
the corrected angles the median over --repeats of: the pixel maps (the camera model on a lattice +
cv2.resize), cv2.remap, and the orthophoto in all (the target: < 3 s); then the GeoTIFF write.

Round trip: --poses random poses within 0.05 deg of four sites, exported for orthority in the
site's UTM zone and in EPSG:2193 (New Zealand's TM grid, far outside it at three of the sites:
scale 1.04, convergence 11 deg); orthority's camera (read from the files) projects ground points
seen over the whole photo; prints the largest distance to shoreviz's pixels (the target: <= 0.1
px), with and without the height scaling. Two pose sets: the simulated benchmarks' (80-120 m above
the water, pitch/roll within 5 deg, as benchmarks/bench_correct.py) and oblique ones (80-200 m,
15 deg), where the earth's curvature, which orthority's flat grid ignores, adds its share.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
import warnings
from pathlib import Path

import cv2
import numpy as np

from shoreviz.cameras.frame import FC6310R
from shoreviz.export.formats import PhotoRecord, export
from shoreviz.export.grid import grid_crs, utm_crs
from shoreviz.export.ortho import choose_grid, pixel_maps, remap, write_geotiff
from shoreviz.geo.frames import LocalFrame, camera_from_enu
from shoreviz.synthetic.drone import DEMO_GEOID_HEIGHT_M, DEMO_ORIGIN, Pose, demo_scene, simulate_photo


def bench_ortho(repeats: int, folder: Path) -> None:
    scene, _ = demo_scene()
    truth = Pose(DEMO_ORIGIN[0], DEMO_ORIGIN[1], DEMO_GEOID_HEIGHT_M + 100.0, 40.0, 2.0, -1.5)
    t = time.perf_counter()
    sp = simulate_photo(folder / "photo.jpg", scene, truth, (1.5, -0.8, 0.6), seed=3)
    print(f"rendered a {FC6310R.width_px}x{FC6310R.height_px} photo in {time.perf_counter() - t:.1f} s")
    img = cv2.imread(sp.path)
    frame = LocalFrame(truth.lat_deg, truth.lon_deg, truth.alt_m)
    grid = grid_crs(utm_crs(*DEMO_ORIGIN))
    og = choose_grid(FC6310R, frame, [sp.reported.angles(), truth.angles()], scene.shore_height_m, grid)
    print(f"grid: {og.width_px}x{og.height_px} px ({og.width_px * og.height_px / 1e6:.1f} MP) at {og.gsd_m} m")
    maps_s, remap_s, total_s, cpu_s = [], [], [], []
    for _ in range(repeats):
        c0 = time.process_time()
        t0 = time.perf_counter()
        mu, mv = pixel_maps(FC6310R, frame, truth.angles(), scene.shore_height_m, og)
        t1 = time.perf_counter()
        out, ok = remap(img, mu, mv)
        t2 = time.perf_counter()
        maps_s.append(t1 - t0)
        remap_s.append(t2 - t1)
        total_s.append(t2 - t0)
        cpu_s.append(time.process_time() - c0)
    print(f"orthophoto (median of {repeats}): maps {statistics.median(maps_s):.2f} s + remap "
          f"{statistics.median(remap_s):.2f} s = {statistics.median(total_s):.2f} s wall (target < 3 s); "
          f"{statistics.median(cpu_s):.2f} s CPU (all threads; load average {os.getloadavg()[0]:.1f})")
    t = time.perf_counter()
    write_geotiff(folder / "corrected.tif", out, ok, og)
    print(f"GeoTIFF write: {time.perf_counter() - t:.2f} s ({(folder / 'corrected.tif').stat().st_size / 1e6:.1f} MB)")


def bench_round_trip(n: int, folder: Path) -> None:
    from orthority import param_io
    from orthority.camera import create_camera
    from pyproj import CRS, Transformer

    rng = np.random.default_rng(5)
    sites = [(54.53, 18.55), (-33.85, 151.2), (47.6, -122.3), (-41.3, 174.8)]
    plane = 25.0
    for poses, (h_lo, h_hi), tilt in (("benchmark", (80, 120), 5.0), ("oblique", (80, 200), 15.0)):
        for crs_of in ("utm", "EPSG:2193"):
            for scale in (True, False):
                worst = 0.0
                for i in range(n):
                    lat0, lon0 = sites[i % len(sites)]
                    lat, lon = lat0 + rng.uniform(-0.05, 0.05), lon0 + rng.uniform(-0.05, 0.05)
                    h = plane + rng.uniform(h_lo, h_hi)
                    ang = (rng.uniform(0, 360), rng.uniform(-tilt, tilt), rng.uniform(-tilt, tilt))
                    crs = utm_crs(lat, lon) if crs_of == "utm" else CRS(crs_of)
                    out = folder / f"rt_{poses}_{crs_of.replace(':', '_')}_{scale}_{i}"
                    export([PhotoRecord("p.jpg", "ok", lat, lon, h, ang, None, FC6310R, plane)], "orthority",
                           grid_crs(crs), out, scale_heights=scale)
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")
                        intr = param_io.read_oty_int_param(out / "int_param.yaml")
                        ext = param_io.OtyReader(out / "ext_param.geojson").read_ext_param()["p.jpg"]
                    ip = dict(intr[ext["camera"]])
                    cam = create_camera(ip.pop("cam_type"), **ip, xyz=ext["xyz"], opk=ext["opk"])
                    frame = LocalFrame(lat, lon, h)
                    uu, vv = np.meshgrid(np.linspace(20, 5452, 12), np.linspace(20, 3628, 9))
                    d = FC6310R.ray(uu.ravel(), vv.ravel()) @ camera_from_enu(*ang)
                    p = d * ((plane - h) / d[:, 2])[:, None]
                    la, lo, hh = frame.geodetic_from_enu(p)
                    x, y, z = Transformer.from_crs("EPSG:4979", CRS(crs).to_3d(), always_xy=True).transform(lo, la, hh)
                    ji = cam.world_to_pixel(np.vstack([x, y, z]))
                    u, v = FC6310R.project(p, camera_from_enu(*ang)[None])
                    okm = np.isfinite(u[0])
                    worst = max(worst, float(np.max(np.hypot(ji[0][okm] - u[0][okm], ji[1][okm] - v[0][okm]))))
                print(f"orthority round trip, {poses} poses, {crs_of:9s} {'scaled' if scale else 'true  '} heights: "
                      f"max {worst:.3f} px over {n} poses x 108 ground points")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--poses", type=int, default=30, help="poses per line of the round trip (0: none)")
    a = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as d:
        bench_ortho(a.repeats, Path(d))
        if a.poses:
            bench_round_trip(a.poses, Path(d))
    return 0


if __name__ == "__main__":
    sys.exit(main())
