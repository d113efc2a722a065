"""Time each stage of `shoreviz correct` on simulated 5472 x 3648 photos and print a table.

    python benchmarks/bench_correct.py [--repeat 3] [--method robust|paper]

Photos: the demo harbour and one view over each shared chart (if ../shared is present),
rendered with clutter; each photo is corrected --repeat times and the median of each
stage is printed, with the peak resident memory of the process.
"""

from __future__ import annotations

import argparse
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from shoreviz.frames import wrap_deg
from shoreviz.pipeline import CorrectParams, correct
from shoreviz.search import SearchParams
from shoreviz.simulate import (DEMO_GEOID_HEIGHT_M, DEMO_ORIGIN, Pose, demo_scene, pick_views, scene_from_chart,
                               simulate_photo, write_geojson)

ROOT = Path(__file__).resolve().parents[1]
ENC = ROOT.parent / "shared" / "data" / "enc"
STAGES = ("metadata", "chart", "projection", "decode", "undistort", "edges", "distance_field", "search", "total")


def photos(folder: Path):
    scene, lines = demo_scene()
    chart = folder / "demo.geojson"
    write_geojson(chart, lines)
    truth = Pose(DEMO_ORIGIN[0], DEMO_ORIGIN[1], DEMO_GEOID_HEIGHT_M + 100.0, 35.0, 1.5, -2.0)
    yield simulate_photo(folder / "demo.jpg", scene, truth, (1.4, -0.8, 0.7), seed=1), chart
    for i, cell in enumerate(sorted(ENC.glob("*/*.000"))):
        pose = pick_views(cell, 1, seed=10 + i)[0]
        d = 0.01
        scene = scene_from_chart(cell, (pose.lon_deg - 2 * d, pose.lat_deg - d, pose.lon_deg + 2 * d,
                                        pose.lat_deg + d), 0.0, seed=i)
        yield simulate_photo(folder / f"{cell.stem}.jpg", scene, pose, (-1.6, 0.9, -0.6), seed=i), cell


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--method", default="robust")
    args = ap.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for sp, chart in photos(Path(tmp)):
            times = {k: [] for k in STAGES}
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                r = correct(sp.path, chart, CorrectParams(shore_height_m=sp.shore_height_m,
                                                          search=SearchParams(method=args.method)))
                wall = time.perf_counter() - t0
                for k in STAGES:
                    times[k].append(r.timings_s.get(k, 0.0) if k != "total" else wall)
            e = np.array(r.corrected_deg) - np.array(sp.truth.angles())
            e[0] = wrap_deg(e[0])
            rows.append((Path(sp.path).name, {k: statistics.median(v) for k, v in times.items()},
                         float(np.abs(e).max()), len(r.setup.points)))
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    head = f"{'photo':<14}" + "".join(f"{k:>15}" for k in STAGES) + f"{'points':>9}{'max err':>10}"
    print(f"method={args.method}  repeat={args.repeat}  (median seconds per stage)")
    print(head)
    for name, med, err, n in rows:
        print(f"{name:<14}" + "".join(f"{med[k]:>15.3f}" for k in STAGES) + f"{n:>9d}{err:>10.4f}")
    print(f"peak resident memory: {peak_mb:.0f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
