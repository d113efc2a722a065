"""Benchmark of `shoreviz correct`: speed per stage, accuracy against truth, the paper method side by side.

    python benchmarks/bench_correct.py [--photos 40] [--no-paper] [--record 8] [--memory 3]
    python benchmarks/bench_correct.py --recording-only [--record 8] [--repeats 2] [--method robust|paper]

Photos: simulated 5472 x 3648 photos (the paper's camera, distorted) over the two shared
charts, half each, 80-120 m above the water, INS errors up to 2 deg yaw and 1 deg
pitch/roll, clutter on. Each photo is corrected with the default method and, in the same
run, with the literal paper method (`--method paper`, no refinement). Prints per stage the
median time, the end-to-end median (JPEG file to JSON, recording off) and the ratio to the
paper method, the recording overhead on the first --record photos, the peak resident memory of
one `shoreviz correct` process, and the success rate (every angle within 0.05 deg) with
RMSE and max error of each angle over the curved scenes (those the shape check does not
flag as straight).

Recording overhead: for each photo, runs with and without the recording alternate
(without, with, with, without, ... --repeats times each, after one discarded warm-up run),
the photo's ratio is median(with) / median(without) - 1, and the figure is the median of
these per-photo ratios (the machine is shared and noisy; a ratio per photo cancels the
photo's own cost). The same ratio of CPU time (time.process_time: every thread of the
process, the recorder's and rerun's writer threads included) is printed beside it: it
counts the work the recording adds even where that runs in parallel with the search. The
largest recording file is printed too, and with `--recording-only` the size of the
recording of a 20 MP photo whose JPEG is as large as a real one (10.7 MB).
`--recording-only` measures only these; `--record 0` only the size.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from shoreviz.drone.pipeline import CorrectParams, correct
from shoreviz.geo.frames import wrap_deg
from shoreviz.matcher.refine import RefineParams
from shoreviz.matcher.search import SearchParams
from shoreviz.recording import Recorder
from shoreviz.synthetic import RenderParams, pick_views, scene_from_chart, simulate_photo

ROOT = Path(__file__).resolve().parents[1]
ENC = ROOT.parent / "shared" / "data" / "enc"
STAGES = ("decode", "undistort", "edges", "distance_field", "search", "refine")
TOL = 0.05


def photos(folder: Path, n: int, seed: int, render: RenderParams | None = None):
    cells = sorted(ENC.glob("*/*.000"))
    if not cells:
        sys.exit(f"no shared charts under {ENC}")
    rng = np.random.default_rng(seed)
    per = [n // len(cells) + (1 if i < n % len(cells) else 0) for i in range(len(cells))]
    k = 0
    for j, (cell, m) in enumerate(zip(cells, per)):
        for pose in pick_views(cell, m, seed=seed + 31 * j):
            d = 0.01
            scene = scene_from_chart(cell, (pose.lon_deg - 2 * d, pose.lat_deg - d, pose.lon_deg + 2 * d,
                                            pose.lat_deg + d), 0.0, seed=seed + k)
            err = (rng.uniform(-2, 2), rng.uniform(-1, 1), rng.uniform(-1, 1))
            yield simulate_photo(folder / f"{cell.stem}_{k}.jpg", scene, pose, err, params=render or RenderParams(),
                                 seed=seed + k), cell
            k += 1


def run(sp, chart, params, observers=()):
    t0 = time.perf_counter()
    r = correct(sp.path, chart, params, observers=observers)
    json.dumps(r.as_dict(), allow_nan=False)
    wall = time.perf_counter() - t0
    e = np.full(3, np.nan)
    if r.corrected_deg is not None:
        e = np.array(r.corrected_deg) - np.array(sp.truth.angles())
        e[0] = float(wrap_deg(e[0]))
    return r, wall, e


_PEAK = ("import atexit, sys\n"
         "def _hwm():\n"
         "    kb = [ln.split()[1] for ln in open('/proc/self/status') if ln.startswith('VmHWM')][0]\n"
         "    print('VmHWM_kB', kb, file=sys.stderr)\n"
         "atexit.register(_hwm)\n"
         "sys.argv = ['shoreviz'] + sys.argv[1:]\n"
         "from shoreviz.cli import main\n"
         "main()\n")


def peak_rss_mb(sp, chart) -> float:
    """Peak resident memory (VmHWM of the process itself) of one `shoreviz correct` run on one photo.

    Read from /proc/self/status inside the child: getrusage(RUSAGE_CHILDREN) would also count
    the pages the child shared with this (large) benchmark process before exec.
    """
    p = subprocess.run([sys.executable, "-c", _PEAK, "correct", sp.path, "--chart", str(chart), "--shore-height",
                        str(sp.shore_height_m), "--no-recording", "-q"], check=False, capture_output=True, text=True)
    kb = [ln.split()[1] for ln in p.stderr.splitlines() if ln.startswith("VmHWM_kB")]
    return float(kb[-1]) / 1024.0 if kb else float("nan")


def summary(name, rows, errs, curved):
    e = np.array(errs)
    c = np.array(curved)
    ok = np.all(np.abs(e) < TOL, axis=1)
    sel = c & ok
    rmse = np.sqrt(np.nanmean(e[sel] ** 2, axis=0)) if sel.any() else np.full(3, np.nan)
    mx = np.nanmax(np.abs(e[c]), axis=0) if c.any() else np.full(3, np.nan)
    print(f"{name}: success {ok[c].sum()}/{c.sum()} curved scenes ({100 * ok[c].mean():.1f}%); "
          f"RMSE over the successful ones yaw {rmse[0]:.4f}, pitch {rmse[1]:.4f}, roll {rmse[2]:.4f} deg; "
          f"max error over all curved yaw {mx[0]:.4f}, pitch {mx[1]:.4f}, roll {mx[2]:.4f} deg")


def recording_ratio(sp, chart, params, rrd: Path, repeats: int = 2) -> tuple[float, float]:
    """(median time with the recording / median without - 1, recording size in MB) of one photo.

    One warm-up run (discarded), then ``repeats`` pairs in alternating order (without, with;
    with, without; ...) so that a slow spell of the shared machine hits both sides.
    """
    run(sp, chart, params)
    with_s, without_s, with_cpu, without_cpu = [], [], [], []
    for k in range(repeats):
        for recorded in ((False, True) if k % 2 == 0 else (True, False)):
            c0 = time.process_time()  # CPU of every thread of this process, rerun's writer included
            if recorded:
                with_s.append(run(sp, chart, params, [Recorder(rrd)])[1])
                with_cpu.append(time.process_time() - c0)
            else:
                without_s.append(run(sp, chart, params)[1])
                without_cpu.append(time.process_time() - c0)
    _CPU.append(statistics.median(with_cpu) / statistics.median(without_cpu) - 1.0)
    return statistics.median(with_s) / statistics.median(without_s) - 1.0, rrd.stat().st_size / 1e6


_CPU: list[float] = []  # per-photo CPU-time ratios of recording_ratio, in call order


def overhead_line(label: str, ratios, sizes_mb, repeats: int) -> str:
    r = np.asarray(ratios)
    c = np.asarray(_CPU[-len(r):])
    return (f"recording overhead, {label}: median of per-photo ratios {100 * np.median(r):+.1f}% wall time "
            f"(n={len(r)} photos, {repeats} runs each way; per photo min {100 * r.min():+.1f}%, "
            f"max {100 * r.max():+.1f}%), {100 * np.median(c):+.1f}% CPU time (min {100 * c.min():+.1f}%, "
            f"max {100 * c.max():+.1f}%); recording size max {max(sizes_mb):.1f} MB")


def recording_only(args) -> int:
    """Only the recording overhead and size, on --record photos."""
    params = CorrectParams(shore_height_m=0.0)
    if args.method == "paper":
        params = CorrectParams(shore_height_m=0.0, search=SearchParams(method="paper"),
                               refine=RefineParams(enabled=False))
    ratios, sizes = [], []
    print(f"{'photo':<16}{'MB_jpeg':>8}{'wall':>8}{'cpu':>8}{'MB_rrd':>8}", flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        for sp, chart in photos(Path(tmp), args.record, args.seed):
            ratio, mb = recording_ratio(sp, chart, params, Path(tmp) / "bench.rrd", args.repeats)
            ratios.append(ratio)
            sizes.append(mb)
            print(f"{Path(sp.path).name:<16}{Path(sp.path).stat().st_size / 1e6:>8.2f}{100 * ratio:>+7.1f}%"
                  f"{100 * _CPU[-1]:>+7.1f}%{mb:>8.2f}", flush=True)
        if ratios:
            print(overhead_line(args.method, ratios, sizes, args.repeats))
        # a 20 MP photo whose JPEG is as large as a real one (noise, quality 100): the recording's size
        sp, chart = next(photos(Path(tmp), 1, args.seed + 1, RenderParams(jpeg_quality=100, noise_sigma=8.0)))
        rrd = Path(tmp) / "large.rrd"
        run(sp, chart, params, [Recorder(rrd)])
        print(f"a 20 MP photo of {Path(sp.path).stat().st_size / 1e6:.1f} MB (JPEG quality 100, noise 8): "
              f"recording {rrd.stat().st_size / 1e6:.1f} MB")
    return 0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--photos", type=int, default=40)
    ap.add_argument("--seed", type=int, default=500)
    ap.add_argument("--no-paper", action="store_true", help="skip the literal paper method")
    ap.add_argument("--record", type=int, default=8, help="photos also corrected with a recording (overhead)")
    ap.add_argument("--repeats", type=int, default=2, help="runs each way per photo for the recording overhead")
    ap.add_argument("--recording-only", action="store_true", help="measure only the recording overhead and size")
    ap.add_argument("--method", default="robust", choices=("robust", "paper"), help="with --recording-only")
    ap.add_argument("--memory", type=int, default=3, help="photos whose peak memory is measured in a subprocess")
    args = ap.parse_args(argv)
    if args.recording_only:
        return recording_only(args)
    robust = CorrectParams(shore_height_m=0.0)
    paper = CorrectParams(shore_height_m=0.0, search=SearchParams(method="paper"), refine=RefineParams(enabled=False))
    res = {"robust": ([], [], [], []), "paper": ([], [], [], [])}  # timings, walls, errors, curved
    zs = []  # error / reported std of each angle (default method, curved scenes)
    rec_cost, rrd_mb, peaks = [], [], []
    print(f"{'photo':<16}{'curved':>7}{'status':>12}{'e2e_s':>7}{'search_s':>9}{'paper_s':>8}"
          f"{'paper_srch':>11}{'err_yaw':>9}{'err_pitch':>10}{'err_roll':>9}{'paper_max':>10}", flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        for i, (sp, chart) in enumerate(photos(Path(tmp), args.photos, args.seed)):
            r, wall, e = run(sp, chart, robust)
            curved = not r.setup.shape.straight
            if curved and r.observability is not None and np.all(np.isfinite(e)):
                zs.append(e / np.asarray(r.observability.std_deg))
            for store, val in zip(res["robust"], (r.timings_s, wall, e, curved)):
                store.append(val)
            line = (f"{Path(sp.path).name:<16}{str(curved):>7}{r.status:>12}{wall:>7.2f}"
                    f"{r.timings_s.get('search', 0):>9.3f}")
            if not args.no_paper:
                rp, wp, ep = run(sp, chart, paper)
                for store, val in zip(res["paper"], (rp.timings_s, wp, ep, curved)):
                    store.append(val)
                line += f"{wp:>8.2f}{rp.timings_s.get('search', 0):>11.3f}"
            else:
                line += f"{'':>8}{'':>11}"
            line += f"{e[0]:>9.4f}{e[1]:>10.4f}{e[2]:>9.4f}"
            if not args.no_paper:
                line += f"{np.nanmax(np.abs(ep)):>10.4f}"
            print(line, flush=True)
            if i < args.record:
                ratio, mb = recording_ratio(sp, chart, robust, Path(tmp) / "bench.rrd", args.repeats)
                rec_cost.append(ratio)
                rrd_mb.append(mb)
            if i < args.memory:
                peaks.append(peak_rss_mb(sp, chart))
    print()
    for name in ("robust", "paper"):
        t, walls, errs, curved = res[name]
        if not t:
            continue
        label = "default (robust)" if name == "robust" else "paper (literal Algorithm 1)"
        med = {k: statistics.median([x.get(k, 0.0) for x in t]) for k in STAGES}
        print(f"{label}: median per stage (s): " + ", ".join(f"{k} {v:.3f}" for k, v in med.items())
              + f"; end to end {statistics.median(walls):.3f} s (n={len(walls)})")
    if res["paper"][0]:
        rs = [a.get("search", 0) for a in res["robust"][0]]
        ps = [a.get("search", 0) for a in res["paper"][0]]
        ratio_s = statistics.median([p / r for p, r in zip(ps, rs)])
        ratio_e = statistics.median([p / r for p, r in zip(res["paper"][1], res["robust"][1])])
        print(f"paper / default: search stage x{ratio_s:.1f} (median of per-photo ratios), end to end x{ratio_e:.1f}")
    if rec_cost:
        print(overhead_line("default (robust)", rec_cost, rrd_mb, args.repeats))
    if peaks:
        print(f"peak resident memory of one `shoreviz correct` process: {max(peaks):.0f} MB "
              f"(max over {len(peaks)} photos)")
    print()
    if zs:
        z = np.abs(np.array(zs))
        print(f"std calibration over {len(z)} curved scenes: median |error| / std yaw {np.median(z[:, 0]):.2f}, "
              f"pitch {np.median(z[:, 1]):.2f}, roll {np.median(z[:, 2]):.2f} (0.67 for a calibrated std); "
              f"|error| <= std {100 * np.mean(z <= 1):.0f}% (68%), <= 2 std {100 * np.mean(z <= 2):.0f}% (95%)")
    for name in ("robust", "paper"):
        if res[name][0]:
            summary("default (robust)" if name == "robust" else "paper", *res[name][:1], res[name][2], res[name][3])
    return 0


if __name__ == "__main__":
    sys.exit(main())
