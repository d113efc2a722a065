"""Time each stage of `shoreviz correct` on simulated 5472 x 3648 photos and print a table.

    python benchmarks/bench_correct.py [--repeat 3] [--method robust|paper]

Photos: the demo harbour and one view over each shared chart (if ../shared is present),
rendered with clutter; each photo is corrected --repeat times and the median of each
stage is printed, with the peak resident memory of the process. Each photo is also
corrected --repeat times with a Rerun recording (the CLI's default): the table gives the
median time with recording, its overhead over the median without, and the file size.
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
from shoreviz.recording import Recorder
from shoreviz.search import SearchParams
from shoreviz.simulate import (DEMO_GEOID_HEIGHT_M, DEMO_ORIGIN, Pose, demo_scene, pick_views, scene_from_chart,
                               simulate_photo, write_geojson)

ROOT = Path(__file__).resolve().parents[1]
ENC = ROOT.parent / "shared" / "data" / "enc"
STAGES = ("metadata", "chart", "projection", "decode", "undistort", "edges", "distance_field", "search", "total")
REC_COLS = ("with_rec", "overhead", "rrd_MB")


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
    ap.add_argument("--all-candidates", action="store_true", help="record with --record-all-candidates")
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
            med = {k: statistics.median(v) for k, v in times.items()}
            rec_times = []
            rrd = Path(tmp) / "bench.rrd"
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                correct(sp.path, chart, CorrectParams(shore_height_m=sp.shore_height_m, keep_image=True,
                                                      search=SearchParams(method=args.method)),
                        observers=[Recorder(rrd, record_all_candidates=args.all_candidates)])
                rec_times.append(time.perf_counter() - t0)
            med["with_rec"] = statistics.median(rec_times)
            med["overhead"] = med["with_rec"] / med["total"] - 1.0
            med["rrd_MB"] = rrd.stat().st_size / 1e6
            rows.append((Path(sp.path).name, med, float(np.abs(e).max()), len(r.setup.points)))
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    cols = STAGES + REC_COLS
    head = f"{'photo':<14}" + "".join(f"{k:>11}" for k in cols) + f"{'points':>8}{'max err':>9}"
    print(f"method={args.method}  repeat={args.repeat}  (median seconds per stage; overhead = with_rec/total - 1)")
    print(head)
    for name, med, err, n in rows:
        cells = "".join(f"{med[k]:>11.3f}" if k != "overhead" else f"{100 * med[k]:>10.0f}%" for k in cols)
        print(f"{name:<14}" + cells + f"{n:>8d}{err:>9.4f}")
    print(f"peak resident memory: {peak_mb:.0f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
