"""Benchmark of ``shoreviz locate`` on simulated panoramas over both shared NOAA charts.

Scenes: ships 150 m - 3 km off the nearest land, on the water inside the cell's coverage,
camera 10-25 m above the water, random heading; the reported heading is off by up to
+-5 deg; clutter (other ships, glint) and the camera mount on (its mask is passed).

1. ``--solve heading``: heading within 0.1 deg on the scenes not flagged (status ok),
   RMSE of the heading, share flagged, median time per image.
2. ``--solve heading,position`` with the reported position also off by up to 30 m: position
   within 5 m where observable (status ok), RMSE of heading and position.

Each row is decided by the one verdict (shoreviz/matcher/trust.py, as `correct`'s). `--json rows.json`
keeps the rows with the trust measurements (valley profiles, runner-up, match share);
`--redecide rows.json` decides them again with `shoreviz.matcher.trust.decide` and the ship's
TrustParams (or those given with --tolerance / --ambiguous-ratio / --min-match-share), and
locate's scene rules (--min-edge-contrast: the weak-edge rule's threshold, 0 to leave it out): the
calibration, without rendering. A wrong answer: |heading error| > 0.1 deg. ``--water-grey``,
``--land-grey`` and ``--noise-sigma`` render harder panoramas (the defaults: the same panoramas).

Run:  python benchmarks/bench_locate.py --n 32        (about 15 minutes on 2 cores)
"""

from __future__ import annotations

import argparse
import dataclasses
import json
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
from shoreviz.synthetic.panorama import (  # noqa: E402
    DEMO_CAMERA,
    PanoRenderParams,
    pick_ship_views,
    simulate_panorama,
)

CHARTS = (ROOT.parent / "shared/data/enc/US5MD1MC/US5MD1MC.000", ROOT.parent / "shared/data/enc/US5WA22M/US5WA22M.000")


def wrap(a: float) -> float:
    return (a + 180.0) % 360.0 - 180.0


def run(n: int, seed: int, folder: Path, solve: str, verbose: bool, polish: bool = True,
        better_basin: bool = True, render: PanoRenderParams | None = None) -> list[dict]:
    render = render or PanoRenderParams()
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
            sim = simulate_panorama(img, chart, truth, 0.0, DEMO_CAMERA, herr, perr, params=render,
                                    seed=int(rng.integers(1 << 30)))
            t0 = time.perf_counter()
            r = locate(img, chart, DEMO_CAMERA, sim.reported,
                       LocateParams(panorama=PanoramaParams(shore_height_m=0.0), solve=solve, mask=sim.mask,
                                    polish=polish, check_better_basin=better_basin))
            dt = time.perf_counter() - t0
            row = {"chart": chart.stem, "scene": j, "status": str(r.status), "time_s": dt, "herr_in": herr,
                   "perr_in_m": math.hypot(*perr), "height_m": truth.height_m, "solve": solve,
                   "warnings": [w.code for w in r.warnings], "horizon_separation_px": r.horizon_separation_px,
                   "edge_contrast": r.edge_contrast,
                   "timings_s": r.timings_s}
            if r.corrected is not None:
                row["heading_err"] = wrap(r.corrected.heading_deg - truth.heading_deg)
                frame = LocalFrame(sim.reported.lat_deg, sim.reported.lon_deg, sim.reported.height_m)
                want = frame.enu_from_geodetic(truth.lat_deg, truth.lon_deg, truth.height_m).reshape(3)
                row["pos_err_m"] = math.hypot(r.offset_m[0] - want[0], r.offset_m[1] - want[1])
            if r.trust is not None:
                answer = [r.corrected.heading_deg, *r.offset_m] if solve != "heading" else [r.corrected.heading_deg]
                row["trust"] = trust_row(r.trust, r.params.search.sigma_max_deg, answer)
            rows.append(row)
            if verbose:
                t = row.get("trust", {})
                print(f"  {chart.stem} #{j}: {r.status:10s} heading err {row.get('heading_err', float('nan')):+.3f} deg"
                      + (f", position err {row['pos_err_m']:.2f} m (in {row['perr_in_m']:.1f} m)"
                         if solve != "heading" and "pos_err_m" in row else "")
                      + f", h {truth.height_m:.1f} m, {dt:.2f} s; valley {t.get('halfwidth_deg')}, runner-up "
                      f"{t.get('runner_up_ratio', float('nan')):.3f}, match {t.get('match_share', float('nan')):.2f}, "
                      f"horizon {r.horizon_separation_px:.1f} px, edge contrast {r.edge_contrast:.1f}", flush=True)
    return rows


def trust_row(t, sigma_max_deg: float, answer: list[float]) -> dict:
    """The trust measurements a re-decision needs (see calibrate_trust.py)."""
    ru = None if t.ambiguity.runner_up is None else list(t.ambiguity.runner_up)
    diff = None if ru is None else [wrap(ru[0] - answer[0])] + [x - y for x, y in zip(ru[1:], answer[1:])]
    return {"halfwidth_deg": [v.halfwidth_deg for v in t.valleys], "match_share": t.match_share,
            "runner_up_ratio": t.ambiguity.runner_up_ratio, "runner_up": ru, "runner_up_diff": diff,
            "runner_up_px": t.ambiguity.displacement_px, "runner_up_source": t.ambiguity.source,
            "linearised_std": t.linearised_std.tolist(), "std": t.std.tolist(), "n_matched": t.n_matched,
            "scale": list(t.pose.scale), "sigma_max_deg": sigma_max_deg, "reasons": list(t.reasons),
            "halves": None if t.halves is None else list(t.halves),
            "valleys": [{"t": v.offsets_deg.tolist(), "s": v.cost.tolist(), "rise": v.rise,
                         "direction": list(v.direction)} for v in t.valleys], "timings_s": t.timings_s}


def redecide(rows: list[dict], params, min_edge_contrast: float = LocateParams().min_edge_contrast) -> list[dict]:
    """The rows decided again from their trust measurements with ``params`` and locate's scene rules
    (near the horizon; edges under ``min_edge_contrast``) (exact where the new valley rise is at most 4
    times the run's: the walk stops at 4 rises)."""
    from shoreviz.matcher.trust import decide, halfwidth, valley_rise
    from shoreviz.ship.locate import scene_flags

    scene = LocateParams(min_edge_contrast=min_edge_contrast)

    out = []
    for r in rows:
        r = dict(r)
        t = r.get("trust")
        if t is not None:
            rise = valley_rise(t["n_matched"], t["match_share"], params)
            hws = [halfwidth(v["t"], v["s"], rise, t["sigma_max_deg"])[0] for v in t["valleys"]]
            diff = t.get("runner_up_diff")
            status, _, _ = decide(hws, [v["direction"] for v in t["valleys"]], t["runner_up_ratio"], diff,
                                  t["match_share"], t["linearised_std"], params, tuple(t["scale"]), None,
                                  t.get("halves"))  # (rows before session 16: no halves)
            sep, contrast = r.get("horizon_separation_px"), r.get("edge_contrast")
            if status in ("ok", "degenerate") and scene_flags(math.nan if sep is None else sep,
                                                              math.nan if contrast is None else contrast, scene):
                status = "ambiguous"  # locate's scene rules
            r["status"] = str(status)
        out.append(r)
    return out


def table(rows: list[dict]) -> None:
    """Per chart: ok / flagged, wrong ok (|err| > 0.1 deg), ok within 0.1 deg, ok beyond 0.2 deg."""
    for solve in sorted({r.get("solve", "heading") for r in rows}):
        sel = [r for r in rows if r.get("solve", "heading") == solve]
        ok = [r for r in sel if r["status"] == "ok"]
        wrong = [r for r in ok if abs(r.get("heading_err", math.inf)) > 0.1]
        far = [r for r in ok if abs(r.get("heading_err", math.inf)) > 0.2]
        print(f"[{solve}] ok {len(ok)}, flagged {len(sel) - len(ok)}; ok within 0.1 deg {len(ok) - len(wrong)}; "
              f"wrong ok (> 0.1 deg) {len(wrong)}"
              + (" (" + ", ".join(f"{r['chart']} #{r['scene']} {r['heading_err']:+.3f}" for r in wrong) + ")"
                 if wrong else "") + f"; ok beyond 0.2 deg {len(far)}")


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
    ap.add_argument("--water-grey", type=float, default=PanoRenderParams.water_grey,
                    help="the water's mean brightness in the rendered panoramas")
    ap.add_argument("--land-grey", type=float, default=PanoRenderParams.land_grey, help="... the land's")
    ap.add_argument("--noise-sigma", type=float, default=PanoRenderParams.noise_sigma,
                    help="... the sensor noise's std (grey levels)")
    ap.add_argument("--json", type=Path, default=None, help="write the rows (with the trust measurements) here")
    ap.add_argument("--no-polish", action="store_true",
                    help="leave the answer where the refinement put it (LocateParams.polish off: the code before it)")
    ap.add_argument("--no-better-basin", action="store_true",
                    help="keep the basin the search found (LocateParams.check_better_basin off: the code before it)")
    ap.add_argument("--redecide", type=Path, nargs="+", default=None,
                    help="decide the rows of earlier --json runs again (no rendering)")
    ap.add_argument("--tolerance", type=float, default=None, help="with --redecide: TrustParams.tolerance_deg")
    ap.add_argument("--ambiguous-ratio", type=float, default=None, help="with --redecide: ambiguous_ratio")
    ap.add_argument("--min-match-share", type=float, default=None, help="with --redecide: min_match_share")
    ap.add_argument("--valley-rise", type=float, default=None, help="with --redecide: valley_rise_px")
    ap.add_argument("--min-edge-contrast", type=float, default=None,
                    help="with --redecide: LocateParams.min_edge_contrast (0: the weak-edge rule off)")
    a = ap.parse_args()
    if a.redecide:
        tp = LocateParams().trust
        for k, v in (("tolerance_deg", a.tolerance), ("ambiguous_ratio", a.ambiguous_ratio),
                     ("min_match_share", a.min_match_share), ("valley_rise_px", a.valley_rise)):
            if v is not None:
                tp = dataclasses.replace(tp, **{k: v})
        print(f"re-decided with {tp}")
        for path in a.redecide:
            rows = redecide(json.loads(path.read_text()), tp,
                            LocateParams().min_edge_contrast if a.min_edge_contrast is None else a.min_edge_contrast)
            print(f"{path}:")
            for m in sorted({r.get("solve", "heading") for r in rows}):
                report([r for r in rows if r.get("solve", "heading") == m], m)
            table(rows)
        return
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
        results[m] = run(a.n, a.seed, folder, m, a.verbose, polish=not a.no_polish,
                         better_basin=not a.no_better_basin,
                         render=PanoRenderParams(water_grey=a.water_grey, land_grey=a.land_grey,
                                                 noise_sigma=a.noise_sigma))
    for m in modes:
        report(results[m], m)
    table([r for m in modes for r in results[m]])
    if a.json:
        a.json.write_text(json.dumps([r for m in modes for r in results[m]], indent=1))
    if tmp is not None:
        tmp.cleanup()


if __name__ == "__main__":
    main()
