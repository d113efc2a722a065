"""Calibrate the trust decision (issue 13): never a wrong answer reported `ok`.

    python benchmarks/calibrate_trust.py [--n N] [--jobs 2] [--seed 0] [--json rows.json]
    python benchmarks/calibrate_trust.py --redecide rows.json      # the decision alone, on stored rows
    python benchmarks/calibrate_trust.py --scene 60 --repeat 2     # one scene, again

Scenes (all rendered with clutter, 5472 x 3648, the paper's camera, 80-120 m, tilt up to
5 deg, INS errors up to 2 deg yaw and 1 deg pitch/roll), then corrected with the defaults:

- curved: 14 views over each shared NOAA cell (the view picker of the end-to-end tests)
  and 12 gently curved synthetic shores (arcs of radius 250-1500 m, some with a 1-4 m
  undulation): >= 40;
- straight: 8 straight quays and 4 straight breakwaters filling the view (12);
- harbour: 4 harbour views over each shared cell with >= 2 line-charted structures in view,
  8 quays with a long structure charted parallel 3-8 m off them and piers beyond it, and
  8 rows of 5-8 equal finger piers at a berth's spacing, 4-10 m (24).

`--n N` runs only the first N scenes of each group (for development). Prints one row per
scene, then: wrong answers (any |error| > 0.05 deg) reported `ok` (must be 0); right answers
flagged (not `ok`, <= 3%); and the share of true errors within 1 and 2 std (per angle),
separately for `ok` and not-`ok` results.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # this checkout's shoreviz, also in the pool's workers
ENC = ROOT.parent / "shared" / "data" / "enc"
TOL = 0.05


def _pose(rng, lat, lon, dx_m: float, dy_m: float):
    from shoreviz.synthetic import Pose

    return Pose(lat + dy_m / 111_000.0, lon + dx_m / 75_000.0, float(rng.uniform(80, 120)),
                float(rng.uniform(-180, 180)), float(rng.uniform(-5, 5)), float(rng.uniform(-5, 5)))


def tasks(seed: int, n: int | None):
    """(index, group, kind, spec) of every scene; spec is what the worker needs to build it."""
    from shoreviz.synthetic import pick_views

    rng = np.random.default_rng(seed)
    cells = sorted(ENC.glob("*/*.000"))
    out: dict[str, list] = {"curved": [], "straight": [], "harbour": []}
    for j, cell in enumerate(cells):
        for pose in pick_views(cell, 14, seed=seed + 500 + 31 * j):
            out["curved"].append(("chart", {"cell": str(cell), "pose": pose}))
    for i in range(12):
        lat, lon = 47.27 + rng.uniform(-0.01, 0.01), -122.42 + rng.uniform(-0.01, 0.01)
        radius = float(rng.choice([-1, 1]) * rng.uniform(250, 1500))
        wave = float(rng.uniform(1.0, 4.0)) if i % 2 else 0.0
        az = float(rng.uniform(0, 360))
        pose = _pose(rng, lat, lon, rng.uniform(-30, 30), rng.uniform(-30, 30))
        out["curved"].append(("curved_shore", {"lat": lat, "lon": lon, "az": az, "radius": radius, "wave": wave,
                                               "wavelength": float(rng.uniform(80, 200)), "pose": pose, "seed": i,
                                               "sjit": 0.15 if i % 4 >= 2 else 0.0}))
    for i in range(12):
        kind = "breakwater" if i % 3 == 2 else "quay"
        lat, lon = 47.27 + rng.uniform(-0.01, 0.01), -122.42 + rng.uniform(-0.01, 0.01)
        spec = {"lat": lat, "lon": lon, "az": float(rng.uniform(0, 180)), "kind": kind,
                "offset": float(rng.uniform(-25, 25)), "width": float(rng.uniform(6, 12)), "seed": i,
                "sjit": 0.15 if i % 2 else 0.0}
        spec["pose"] = _pose(rng, lat, lon, 0.0, 0.0)
        out["straight"].append(("straight", spec))
    for j, cell in enumerate(cells):
        for pose in pick_views(cell, 4, seed=seed + 900 + 97 * j, min_structures=2):
            out["harbour"].append(("chart", {"cell": str(cell), "pose": pose}))
    for i in range(16):
        kind = "parallel" if i % 2 == 0 else "pier_row"
        lat, lon = 47.27 + rng.uniform(-0.01, 0.01), -122.42 + rng.uniform(-0.01, 0.01)
        spec = {"lat": lat, "lon": lon, "az": float(rng.uniform(0, 360)), "kind": kind,
                "gap": float(rng.uniform(3, 8)), "swidth": float(rng.uniform(2, 5)),
                "n_piers": 3 if kind == "parallel" else int(rng.integers(5, 9)),
                # parallel: piers 15-40 m apart beyond the structure; pier_row: finger piers at a berth's
                # spacing (4-10 m: a shift by one spacing is 2-6 deg at these heights, within the search)
                "spacing": float(rng.uniform(15, 40) if kind == "parallel" else rng.uniform(4, 10)),
                "plength": float(rng.uniform(25, 60) if kind == "parallel" else rng.uniform(8, 15)),
                "pwidth": float(rng.uniform(2, 4) if kind == "parallel" else rng.uniform(0.8, 1.5)),
                "seed": 100 + i, "sjit": 0.15 if i % 4 >= 2 else 0.0}
        # the camera over the water in front of the quay, near the structures
        spec["pose"] = _pose(rng, lat, lon, 0.0, 0.0)
        out["harbour"].append((kind, spec))
    def interleave(items):  # the kinds of a group taken in turn, so that --n samples all of them
        kinds: dict[str, list] = {}
        for it in items:
            kinds.setdefault(it[0], []).append(it)
        queues = list(kinds.values())
        res = []
        while any(queues):
            for q in queues:
                if q:
                    res.append(q.pop(0))
        return res

    k = 0
    for group in ("curved", "straight", "harbour"):
        for kind, spec in interleave(out[group])[: n if n else None]:
            yield k, group, kind, spec
            k += 1


def _scene(kind: str, spec: dict, folder: Path):
    """(scene, chart path, camera pose) of one task. ``spec`` is left as it is: a task run twice
    in one process (``--scene K --repeat 2``) must see the same scene and pose."""
    import math

    from shoreviz.synthetic import (
        curved_shore_scene,
        quay_harbour_scene,
        scene_from_chart,
        straight_scene,
        write_geojson,
    )

    if kind == "chart":
        p, d = spec["pose"], 0.01
        scene = scene_from_chart(spec["cell"], (p.lon_deg - 2 * d, p.lat_deg - d, p.lon_deg + 2 * d,
                                                p.lat_deg + d), 0.0, seed=int(abs(p.lat_deg * 1e6)) % 1000)
        return scene, Path(spec["cell"]), p
    if kind == "straight":
        scene, chart = straight_scene(spec["lat"], spec["lon"], spec["az"], spec["kind"], offset_m=spec["offset"],
                                      width_m=spec["width"], seed=spec["seed"], scene_jitter_m=spec["sjit"])
    elif kind == "curved_shore":
        scene, chart = curved_shore_scene(spec["lat"], spec["lon"], spec["az"], radius_m=spec["radius"],
                                          wave_m=spec["wave"], wavelength_m=spec["wavelength"], seed=spec["seed"],
                                          scene_jitter_m=spec["sjit"])
    else:
        scene, chart = quay_harbour_scene(spec["lat"], spec["lon"], spec["az"], kind, gap_m=spec["gap"],
                                          structure_width_m=spec["swidth"], n_piers=spec["n_piers"],
                                          pier_spacing_m=spec["spacing"], pier_length_m=spec["plength"],
                                          pier_width_m=spec["pwidth"], seed=spec["seed"], scene_jitter_m=spec["sjit"])
        # move the camera over the water in front of the structures: 20-40 m off the quay
        a = math.radians(spec["az"])
        n = (math.cos(a), -math.sin(a))
        off = 20.0 + (spec["seed"] % 5) * 5.0
        # (a new pose: the spec's is not moved, or a second run of the task would move it again)
        p = spec["pose"]
        pose = p.__class__(p.lat_deg + off * n[1] / 111_000.0, p.lon_deg + off * n[0] / 75_000.0, p.alt_m,
                           p.yaw_deg, p.pitch_deg, p.roll_deg)
    if kind in ("straight", "curved_shore"):
        pose = spec["pose"]
    cpath = folder / f"chart_{kind}_{spec['seed']}.geojson"
    write_geojson(cpath, chart)
    return scene, cpath, pose


def run_one(args) -> dict:
    """Render, correct and compare one scene (a process pool task)."""
    k, group, kind, spec, folder, seed = args[:6]
    walk_rises = args[6] if len(args) > 6 else 1.0
    import dataclasses

    from shoreviz.drone.pipeline import CorrectParams, correct
    from shoreviz.geo.frames import wrap_deg
    from shoreviz.matcher.trust import TrustParams
    from shoreviz.synthetic import simulate_photo

    folder = Path(folder)
    rng = np.random.default_rng(seed * 1000 + k)
    scene, chart, pose = _scene(kind, spec, folder)
    err = (rng.uniform(-2, 2), rng.uniform(-1, 1), rng.uniform(-1, 1))
    path = folder / f"p{k}.jpg"
    simulate_photo(path, scene, pose, err, seed=k)
    t0 = time.perf_counter()
    params = CorrectParams(shore_height_m=scene.shore_height_m)
    if walk_rises != 1.0:  # longer valley profiles, for --redecide at a higher rise (the same decisions)
        params = dataclasses.replace(params, trust=dataclasses.replace(params.trust, walk_rises=walk_rises))
    r = correct(path, chart, params)
    wall = time.perf_counter() - t0
    path.unlink(missing_ok=True)
    row = {"k": k, "group": group, "kind": kind, "scene_jitter_m": spec.get("sjit", 0.0), "status": str(r.status),
           "seconds": wall, "warnings": [w.code for w in r.warnings]}
    if r.corrected_deg is not None:
        e = np.array(r.corrected_deg) - np.array(pose.angles())
        e[0] = float(wrap_deg(e[0]))
        row["error_deg"] = e.tolist()
    t = r.trust
    if t is not None:
        row.update(std_deg=t.std_deg.tolist(), linearised_std_deg=t.linearised_std_deg.tolist(),
                   halfwidth_deg=[v.halfwidth_deg for v in t.valleys], match_share=t.match_share,
                   runner_up_ratio=t.ambiguity.runner_up_ratio, runner_up_source=t.ambiguity.source,
                   runner_up_px=t.ambiguity.displacement_px,
                   runner_up_error_deg=None if t.ambiguity.runner_up_deg is None else
                   [float(wrap_deg(t.ambiguity.runner_up_deg[0] - pose.yaw_deg)),
                    t.ambiguity.runner_up_deg[1] - pose.pitch_deg, t.ambiguity.runner_up_deg[2] - pose.roll_deg],
                   trust_seconds=r.timings_s.get("trust"), reasons=list(t.reasons),
                   valleys=[{"t": v.offsets_deg.tolist(), "s": v.cost.tolist(), "rise": v.rise,
                             "direction": list(v.direction), "metric": v.metric} for v in t.valleys],
                   valley_rise_px=TrustParams().valley_rise_px, n_matched=t.n_matched,
                   sigma_max_deg=r.params.search.sigma_max_deg,
                   runner_up_diff_deg=None if t.ambiguity.runner_up_deg is None else
                   [float(wrap_deg(t.ambiguity.runner_up_deg[0] - r.corrected_deg[0])),
                    t.ambiguity.runner_up_deg[1] - r.corrected_deg[1],
                    t.ambiguity.runner_up_deg[2] - r.corrected_deg[2]])
    if r.observability is not None:
        row["eigen_ratio"] = r.observability.eigen_ratio
    row["structures"] = [{"support": w.support, "in_view": w.in_view, "source": w.source, "width_m": w.width_m,
                          "nominal_width_m": w.nominal_width_m} for w in r.structures]
    return row


def redecide(rows: list[dict], params) -> list[dict]:
    """The rows with status and std decided again from their stored measurements by
    :func:`shoreviz.matcher.trust.decide` with ``params`` (the valley half-widths re-read from the
    stored profiles at the rise of ``params``): the thresholds' calibration. Exact where the
    new rise is at most ``--walk-rises`` times the run's (the walk stops there: 1 in correct's
    runs, so rows for a calibration come from a run with ``--walk-rises 4``; beyond the stored
    profile a side counts as never crossing, i.e. sigma_max)."""
    from shoreviz.matcher.trust import decide, halfwidth, valley_rise

    out = []
    for r in rows:
        r = dict(r)
        if "valleys" in r:
            n_matched = r.get("n_matched", round(r["valleys"][0]["rise"] / r["valley_rise_px"] ** 2))
            rise = valley_rise(n_matched, r["match_share"], params)
            ms = [v.get("metric", 1.0) for v in r["valleys"]]  # degrees of rotation per search unit
            hws = [halfwidth(v["t"], v["s"], rise, r["sigma_max_deg"] / m)[0] for v, m in zip(r["valleys"], ms)]
            status, reasons, std = decide(hws, [v["direction"] for v in r["valleys"]], r["runner_up_ratio"],
                                          r["runner_up_diff_deg"], r["match_share"], r["linearised_std_deg"], params,
                                          metrics=ms)
            r.update(status=str(status), reasons=list(reasons), std_deg=std.tolist(), halfwidth_deg=hws)
        out.append(r)
    return out


def summary(rows: list[dict]) -> list[str]:
    out = []
    done = [r for r in rows if "error_deg" in r]
    wrong = [r for r in done if np.max(np.abs(r["error_deg"])) > TOL]
    right = [r for r in done if np.max(np.abs(r["error_deg"])) <= TOL]
    wrong_ok = [r for r in wrong if r["status"] == "ok"]
    right_flagged = [r for r in right if r["status"] != "ok"]
    by = {g: sum(r["group"] == g for r in rows) for g in ("curved", "straight", "harbour")}
    out.append(f"scenes: {len(rows)} ({', '.join(f'{n} {g}' for g, n in by.items())}); with an answer {len(done)}; "
               f"wrong (any |error| > {TOL} deg) {len(wrong)}, right {len(right)}")
    out.append(f"wrong answers reported ok: {len(wrong_ok)}"
               + (" (" + ", ".join(f"#{r['k']} {r['kind']}" for r in wrong_ok) + ")" if wrong_ok else ""))
    out.append(f"right answers flagged (not ok): {len(right_flagged)}/{len(right)} = "
               f"{100 * len(right_flagged) / max(len(right), 1):.1f}%"
               + (" (" + ", ".join(f"#{r['k']} {r['kind']} {r['status']}" for r in right_flagged) + ")"
                  if right_flagged else ""))
    for label, sel in (("ok", [r for r in done if r["status"] == "ok"]),
                       ("not ok", [r for r in done if r["status"] != "ok"])):
        z = [abs(e) / s for r in sel if "std_deg" in r for e, s in zip(r["error_deg"], r["std_deg"])
             if s is not None and s > 0]
        if z:
            z = np.array(z)
            out.append(f"{label}: {len(sel)} results, {len(z)} angles; |error| <= 1 std {100 * np.mean(z <= 1):.0f}%, "
                       f"<= 2 std {100 * np.mean(z <= 2):.0f}%; median |error|/std {np.median(z):.2f}")
    for g in ("curved", "straight", "harbour"):
        sel = [r for r in rows if r["group"] == g]
        if sel:
            counts: dict[str, int] = {}
            for r in sel:
                counts[r["status"]] = counts.get(r["status"], 0) + 1
            n_right = sum(1 for r in sel if "error_deg" in r and np.max(np.abs(r["error_deg"])) <= TOL)
            out.append(f"{g}: {len(sel)} scenes, right {n_right}; statuses {counts}")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=None, help="only the first N scenes of each group")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", type=Path, default=None, help="write the per-scene rows here")
    ap.add_argument("--redecide", type=Path, default=None,
                    help="decide the rows of an earlier --json again with the current thresholds (no rendering)")
    ap.add_argument("--scene", type=int, default=None, help="run only scene K (its row printed), --repeat times")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--walk-rises", type=float, default=1.0,
                    help="walk each valley to this many rises (4: profiles that --redecide can re-read at up to 4 "
                         "times the rise; the default 1 is correct's, where the half-width is read)")
    a = ap.parse_args(argv)
    if a.scene is not None:
        with tempfile.TemporaryDirectory(prefix="shoreviz-trust-") as tmp:
            for k, g, kind, spec in tasks(a.seed, None):
                if k == a.scene:
                    for _ in range(a.repeat):
                        row = run_one((k, g, kind, spec, tmp, a.seed, a.walk_rises))
                        print(k, kind, row["status"], np.round(row.get("error_deg", []), 4).tolist(),
                              round(row.get("runner_up_ratio", float("nan")), 3), row.get("reasons"), flush=True)
        return 0
    if a.redecide:
        from shoreviz.drone.params import DRONE_TRUST  # the drone's decision parameters, as correct runs them

        rows = redecide(json.loads(a.redecide.read_text()), DRONE_TRUST)
        for r in rows:
            e = np.abs(r.get("error_deg", [np.nan] * 3))
            hw = r.get("halfwidth_deg", [np.nan, np.nan])
            print(f"{r['k']:>3} {r['group']:<9}{r['kind']:<13}{r['status']:<11}{np.max(e):>9.4f}"
                  f"{np.max(e / np.array(r.get('std_deg', [np.nan] * 3), dtype=float)):>8.2f}{hw[0]:>8.3f}{hw[1]:>8.3f}"
                  f"{r.get('runner_up_ratio', np.nan):>9.3f}{r.get('match_share', np.nan):>6.2f}  {r.get('reasons')}")
        for line in summary(rows):
            print(line)
        return 0
    if not sorted(ENC.glob("*/*.000")):
        sys.exit(f"no shared charts under {ENC}")
    rows = []
    print(f"{'#':>3} {'group':<9}{'kind':<13}{'status':<11}{'max_err':>9}{'err/std':>8}{'halfw0':>8}{'halfw1':>8}"
          f"{'ru_ratio':>9}{'ru_px':>7}{'match':>6}{'eig':>9}{'s':>6}  runner-up", flush=True)
    with tempfile.TemporaryDirectory(prefix="shoreviz-trust-") as tmp:
        todo = [(k, g, kind, spec, tmp, a.seed, a.walk_rises) for k, g, kind, spec in tasks(a.seed, a.n)]
        with ProcessPoolExecutor(max_workers=max(1, min(2, a.jobs))) as pool:
            for row in pool.map(run_one, todo):
                rows.append(row)
                e = np.abs(row.get("error_deg", [np.nan] * 3))
                s = np.array(row.get("std_deg", [np.nan] * 3), dtype=float)
                hw = row.get("halfwidth_deg", [np.nan, np.nan])
                print(f"{row['k']:>3} {row['group']:<9}{row['kind']:<13}{row['status']:<11}{np.max(e):>9.4f}"
                      f"{np.max(e / s):>8.2f}{hw[0]:>8.3f}{hw[1]:>8.3f}{row.get('runner_up_ratio', np.nan):>9.3f}"
                      f"{row.get('runner_up_px', np.nan):>7.0f}{row.get('match_share', np.nan):>6.2f}"
                      f"{row.get('eigen_ratio', np.nan):>9.1e}{row['seconds']:>6.1f}  "
                      f"{row.get('runner_up_source', '')}",
                      flush=True)
    for line in summary(rows):
        print(line)
    if a.json:
        a.json.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
