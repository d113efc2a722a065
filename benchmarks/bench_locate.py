"""Benchmark of ``shoreviz locate`` on simulated panoramas over both shared NOAA charts.

Scenes: ships 150 m - 3 km off the nearest land, on the water inside the cell's coverage,
camera 10-25 m above the water, random heading; the reported heading is off by up to
+-5 deg; clutter (other ships, glint) and the camera mount on (its mask is passed).

1. ``--solve heading``: heading within 0.1 deg on the scenes not flagged (status ok),
   RMSE of the heading, share flagged, median time per image.
2. ``--solve heading,position`` with the reported position also off by up to 30 m: position
   within 5 m where observable (status ok), RMSE of heading and position.

Run:  python benchmarks/bench_locate.py --n 32        (about 15 minutes on 2 cores)
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from shoreviz.geo.frames import LocalFrame  # noqa: E402
from shoreviz.ship.locate import LocateParams, locate  # noqa: E402
from shoreviz.ship.scene import PanoramaParams  # noqa: E402
from shoreviz.synthetic.panorama import DEMO_CAMERA, pick_ship_views, simulate_panorama  # noqa: E402

CHARTS = (ROOT.parent / "shared/data/enc/US5MD1MC/US5MD1MC.000", ROOT.parent / "shared/data/enc/US5WA22M/US5WA22M.000")


def wrap(a: float) -> float:
    return (a + 180.0) % 360.0 - 180.0


def run(n: int, seed: int, folder: Path, solve: str, verbose: bool) -> list[dict]:
    rng = np.random.default_rng(seed)
    rows = []
    per_chart = [n // 2 + n % 2, n // 2]
    for chart, k in zip(CHARTS, per_chart, strict=True):
        views = pick_ship_views(chart, k, seed=seed + (0 if chart == CHARTS[0] else 1))
        for j, truth in enumerate(views):
            herr = float(rng.uniform(-5, 5))
            if solve == "heading":
                perr = (0.0, 0.0)
            else:
                a, m = rng.uniform(0, 2 * np.pi), rng.uniform(0, 30.0)
                perr = (float(m * math.sin(a)), float(m * math.cos(a)))
            img = folder / f"{chart.stem}_{j:02d}_{solve.replace(',', '_')}.jpg"
            sim = simulate_panorama(img, chart, truth, 0.0, DEMO_CAMERA, herr, perr, seed=int(rng.integers(1 << 30)))
            t0 = time.perf_counter()
            r = locate(img, chart, DEMO_CAMERA, sim.reported,
                       LocateParams(panorama=PanoramaParams(shore_height_m=0.0), solve=solve, mask=sim.mask))
            dt = time.perf_counter() - t0
            row = {"chart": chart.stem, "scene": j, "status": r.status, "time_s": dt, "herr_in": herr,
                   "perr_in_m": math.hypot(*perr), "height_m": truth.height_m}
            if r.corrected is not None:
                row["heading_err"] = wrap(r.corrected.heading_deg - truth.heading_deg)
                frame = LocalFrame(sim.reported.lat_deg, sim.reported.lon_deg, sim.reported.height_m)
                want = frame.enu_from_geodetic(truth.lat_deg, truth.lon_deg, truth.height_m).reshape(3)
                row["pos_err_m"] = math.hypot(r.offset_m[0] - want[0], r.offset_m[1] - want[1])
                row["spread_m"] = r.position_spread_m
            rows.append(row)
            if verbose:
                print(f"  {chart.stem} #{j}: {r.status:10s} heading err {row.get('heading_err', float('nan')):+.3f} deg"
                      + (f", position err {row['pos_err_m']:.2f} m (in {row['perr_in_m']:.1f} m, spread "
                         f"{row['spread_m']})" if solve != "heading" and "pos_err_m" in row else "")
                      + f", h {truth.height_m:.1f} m, {dt:.2f} s", flush=True)
    return rows


def report(rows: list[dict], solve: str) -> None:
    n = len(rows)
    ok = [r for r in rows if r["status"] == "ok"]
    flagged = n - len(ok)
    statuses = {s: sum(r["status"] == s for r in rows) for s in sorted({r["status"] for r in rows})}
    med = float(np.median([r["time_s"] for r in rows]))
    he = np.array([r["heading_err"] for r in ok])
    within = int(np.sum(np.abs(he) <= 0.1))
    print(f"[{solve}] {n} scenes ({', '.join(f'{k} {v}' for k, v in statuses.items())}); flagged "
          f"{flagged} ({100 * flagged / n:.0f}%); median time per image {med:.2f} s")
    if len(ok):
        print(f"[{solve}] heading within 0.1 deg on {within} of {len(ok)} unflagged scenes "
              f"({100 * within / len(ok):.1f}%); heading RMSE {math.sqrt(np.mean(he ** 2)):.4f} deg, "
              f"max |err| {np.abs(he).max():.4f} deg")
    all_he = np.array([r["heading_err"] for r in rows if "heading_err" in r])
    if len(all_he):
        print(f"[{solve}] all scenes with an answer: heading RMSE {math.sqrt(np.mean(all_he ** 2)):.4f} deg "
              f"({len(all_he)} scenes)")
    if solve != "heading" and len(ok):
        pe = np.array([r["pos_err_m"] for r in ok])
        print(f"[{solve}] position within 5 m on {int(np.sum(pe <= 5))} of {len(ok)} observable (ok) scenes "
              f"({100 * np.mean(pe <= 5):.1f}%); position RMSE {math.sqrt(np.mean(pe ** 2)):.2f} m, "
              f"median {np.median(pe):.2f} m, max {pe.max():.2f} m")
        bad = np.array([r["pos_err_m"] for r in rows if r["status"] != "ok" and "pos_err_m" in r])
        if len(bad):
            print(f"[{solve}] flagged scenes' position errors: median {np.median(bad):.2f} m, max {bad.max():.2f} m")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=32, help="scenes per solve mode (half on each chart)")
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--solve", default="both", choices=("both", "heading", "heading,position"))
    ap.add_argument("--out", type=Path, default=None, help="keep the images here (default: a temporary folder)")
    ap.add_argument("-v", "--verbose", action="store_true")
    a = ap.parse_args()
    for c in CHARTS:
        if not c.is_file():
            sys.exit(f"missing chart {c}")
    tmp = None
    if a.out is None:
        tmp = tempfile.TemporaryDirectory(prefix="bench-locate-")
        folder = Path(tmp.name)
    else:
        folder = a.out
        folder.mkdir(parents=True, exist_ok=True)
    modes = ("heading", "heading,position") if a.solve == "both" else (a.solve,)
    results = {}
    for m in modes:
        results[m] = run(a.n, a.seed, folder, m, a.verbose)
    for m in modes:
        report(results[m], m)
    if tmp is not None:
        tmp.cleanup()


if __name__ == "__main__":
    main()
