"""Benchmark of ``shoreviz locate`` and ``shoreviz correct`` on a second, independent simulator.

    python benchmarks/bench_independent.py --ship --n 6 --seed 1      # about 3-4 minutes on 2 cores
    python benchmarks/bench_independent.py --drone --n 6 --seed 1     # about 4-5 minutes
    python benchmarks/bench_independent.py --n 48 --jobs 2 --json rows.json --out scenes/

The images come from benchmarks/independent/ (render_panorama.py, render_photo.py): renderers two
reviewers wrote from the user docs and the design notes alone, without importing shoreviz, so their
habits (terrain, textures, haze, blur, the water line's height) are not those of shoreviz's own
simulator. This script imports no shoreviz either: it runs the installed ``shoreviz`` command as a
user would (``PYTHONPATH`` picks the code under test), with CLI flags and, for the drone, a camera file.

Scenes, ``--n`` per kind from ``--seed``, alternating the two shared NOAA cells (US5MD1MC, US5WA22M):

- ship (``--ship``): as the reviewer's run.py: on the water inside the cell's coverage (300 m in),
  300 m - 3 km from land and 50 m from structures, camera 10-25 m above the water (water line at
  ellipsoidal height 0: ``--shore-height 0``), random heading reported 1-5 deg off, position 0-5 m
  off (the ``position`` set: 10-30 m, ``--solve heading,position``); terrain 10-40 m high rising
  over 100-500 m, bank 1-2 m, random sun. The sets (appearances) in turn: crisp, crisp-b1.3,
  crisp-b1.0, cliff (land rising over 5 m), clear, hazy, lowcon, position (the reviewer's D, E, G,
  F, A, B, C, P). ``--n 48`` gives six of each, three per cell.
- drone (``--drone``): as the reviewer's pick.py: over a random point of the charted shoreline,
  60-150 m above the water, nadir (pitch within 3 deg), 30 or 45 deg oblique looking landward
  (+-50 deg); 12-85% land in view and >= 40 m of shoreline; the INS angles off by 0.5-3 deg each
  (random sign); the water line at the reviewer's MHW estimate (render_photo.SHORE_H), passed as
  ``--shore-height``. Appearances in turn (run.py, run2.py): normal, haze, waves, urban, lowcon,
  glint, xhaze, tide6, p4 (the Phantom 4 RTK camera, principal point off centre), xwaves, xlowcon,
  xnoise, tide3, p4-waves; views nadir, obl60, obl45 in turn.

One row per scene (kind/appearance, status, exit code, errors against the truth, std, warnings), then
the counts. Ship: ``ok`` with |heading error| <= 0.1 deg, 0.1-0.2, > 0.2 (wrong), and per set ``ok``
within 0.1. Drone: ``ok`` with every angle within 0.05 deg, ``ok`` beyond 0.05, beyond 0.1 (wrong).
``--json rows.json`` writes the rows; ``--out DIR`` keeps the images, configs, camera files and
shoreviz's JSON (default: a temporary folder).
"""

from __future__ import annotations

import argparse
import collections
import json
import math
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pyproj
import shapely

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks" / "independent"))

import render_panorama as rp  # noqa: E402
import render_photo as rph  # noqa: E402

ENC = ROOT.parent / "shared" / "data" / "enc"
CHARTS = (ENC / "US5MD1MC" / "US5MD1MC.000", ENC / "US5WA22M" / "US5WA22M.000")
UTM = {"US5MD1MC": "EPSG:32618", "US5WA22M": "EPSG:32610"}
GEOD = pyproj.Geod(ellps="WGS84")

# (set, appearance, fixed appearance overrides, --solve)
SHIP_SETS = (
    ("crisp", "crisp", {}, "heading"),
    ("crisp-b1.3", "crisp", {"blur": 1.3, "noise": 4.0}, "heading"),
    ("crisp-b1.0", "crisp", {"blur": 1.0, "noise": 3.0}, "heading"),
    ("cliff", "crisp", {"land_L": 5.0}, "heading"),
    ("clear", "clear", {}, "heading"),
    ("hazy", "hazy", {}, "heading"),
    ("lowcon", "lowcon", {}, "heading"),
    ("position", "clear", {}, "heading,position"),
)
# (name, appearance, camera)
DRONE_APPS = (
    ("normal", "normal", {}), ("haze", "haze", {}), ("waves", "waves", {}), ("urban", "urban", {}),
    ("lowcon", "lowcon", {}), ("glint", "glint", {}), ("xhaze", "xhaze", {}), ("tide6", "tide6", {}),
    ("p4", "normal", rph.P4_CAMERA), ("xwaves", "xwaves", {}), ("xlowcon", "xlowcon", {}),
    ("xnoise", "xnoise", {}), ("tide3", "tide3", {}), ("p4-waves", "waves", rph.P4_CAMERA),
)
VIEWS = ("nadir", "obl60", "obl45")
MIRROR = ("--mirror-a", "0.0281", "--mirror-b", "0.0234", "--focal-px", "2252")


def wrap(a: float) -> float:
    return (a + 180.0) % 360.0 - 180.0


def chart_for(i: int, n_cycle: int) -> Path:
    """Alternate the cells within a cycle of sets, and from one cycle to the next."""
    return CHARTS[(i + i // n_cycle) % 2]


# --------------------------------------------------------------------------- ship scenes (run.py's draw)

class ShipWater:
    """Where run.py puts a ship on one cell: the coverage 300 m in, off land, off structures (UTM)."""

    def __init__(self, chart: Path):
        ch = rp.chart(chart)
        self.tr = pyproj.Transformer.from_crs("EPSG:4326", UTM[chart.stem], always_xy=True)
        self.inv = pyproj.Transformer.from_crs(UTM[chart.stem], "EPSG:4326", always_xy=True)

        def f(g):
            return shapely.transform(g, lambda xy: np.column_stack(self.tr.transform(xy[:, 0], xy[:, 1])))

        self.land = f(ch.land)
        self.cov = f(shapely.segmentize(ch.cov, 0.0005)).buffer(-300)
        self.sl = f(shapely.union_all(np.concatenate([[ch.sl_poly], ch.sl_line])))
        shapely.prepare(self.land)
        shapely.prepare(self.cov)

    def draw(self, rng) -> tuple[float, float, float]:
        x0, y0, x1, y1 = self.cov.bounds
        while True:
            x, y = rng.uniform(x0, x1), rng.uniform(y0, y1)
            p = shapely.Point(x, y)
            if not self.cov.contains(p) or self.land.contains(p):
                continue
            d = self.land.distance(p)
            if not (300 <= d <= 3000) or self.sl.distance(p) < 50:
                continue
            lon, lat = self.inv.transform(x, y)
            return float(lat), float(lon), float(d)


def ship_scenes(n: int, seed: int) -> list[dict]:
    rng = np.random.default_rng(seed)
    water: dict[str, ShipWater] = {}
    out = []
    for i in range(n):
        name, appearance, fixed, solve = SHIP_SETS[i % len(SHIP_SETS)]
        chart = chart_for(i, len(SHIP_SETS))
        if chart.stem not in water:
            water[chart.stem] = ShipWater(chart)
        lat, lon, dist_land = water[chart.stem].draw(rng)
        hcam = float(rng.uniform(10, 25))
        heading = float(rng.uniform(0, 360))
        rep_heading = float((heading + rng.choice([-1, 1]) * rng.uniform(1, 5)) % 360)
        perr = float(rng.uniform(10, 30) if solve != "heading" else rng.uniform(0, 5))
        rep_lon, rep_lat, _ = GEOD.fwd(lon, lat, float(rng.uniform(0, 360)), perr)
        app = {**dict(land_h=float(rng.uniform(10, 40)), land_L=float(rng.uniform(100, 500)),
                      bank_h=float(rng.uniform(1, 2)), land_bumps=float(rng.uniform(2, 6)), struct_h=1.8,
                      sun_az=float(rng.uniform(0, 360))), **fixed}
        cfg = dict(chart=str(chart), lat=lat, lon=lon, hcam=hcam, heading=heading, appearance=appearance,
                   app=app, seed=seed * 1000 + i)
        out.append(dict(kind="ship", index=i, name=f"ship{i:03d}_{name}_{chart.stem}", set=name, solve=solve,
                        chart=str(chart), dist_land_m=round(dist_land), cfg=cfg,
                        reported=dict(lat=float(rep_lat), lon=float(rep_lon), heading=rep_heading, perr_m=perr)))
    return out


# --------------------------------------------------------------------------- drone scenes (pick.py)

def _footprint_metrics(chart: Path, lat, lon, agl, yaw, pitch, roll):
    ch = rph.load_chart(chart)
    hs = rph.SHORE_H[chart.stem]
    sc = rph.Scene(lat, lon, hs + agl, yaw, pitch, roll, hs)
    E, N, _, _ = sc.ground(step=100)
    if not np.isfinite(E).all():
        return None
    bE = np.concatenate([E[0], E[:, -1], E[-1][::-1], E[:, 0][::-1]])
    bN = np.concatenate([N[0], N[:, -1], N[-1][::-1], N[:, 0][::-1]])
    foot = shapely.Polygon(np.stack([bE, bN], -1)).buffer(0)
    d = 0.01
    box = shapely.box(lon - d, lat - d, lon + d, lat + d)
    land = shapely.union_all([sc.geom_to_enu(g.intersection(box)) for g in ch["land"] if g.intersects(box)])
    land_share = land.intersection(foot).area / foot.area
    lines = []
    pier_len = 0.0
    for g, _a in ch["slcons"]:
        if g.intersects(box) and g.geom_type.endswith("LineString"):
            ge = sc.geom_to_enu(g).intersection(foot)
            if not ge.is_empty:
                lines.append(ge)
                pier_len += ge.difference(land.buffer(3)).length  # pier: line part outside land by > 3 m
    for g in ch["coalne"]:
        if g.intersects(box):
            ge = sc.geom_to_enu(g).intersection(foot)
            if not ge.is_empty:
                lines.append(ge)
    if not lines:
        return dict(land_share=land_share, shore_len=0.0, straight=0.0, pier_len=0.0)
    line = shapely.union_all(lines)
    pts = shapely.get_coordinates(shapely.segmentize(line, 1.0))
    c = pts - pts.mean(0)
    ev = np.linalg.eigvalsh(c.T @ c / len(c))
    return dict(land_share=float(land_share), shore_len=float(line.length),
                straight=float(math.sqrt(max(ev[0], 0) / ev[1])), pier_len=float(pier_len))


def _landward(chart: Path, lon, lat):
    ch = rph.load_chart(chart)
    d = 0.003
    box = shapely.box(lon - d, lat - d, lon + d, lat + d)
    land = shapely.union_all([g.intersection(box) for g in ch["land"] if g.intersects(box)])
    for az in range(0, 360, 15):
        lo, la, _ = GEOD.fwd(lon, lat, az, 40)
        if land.contains(shapely.Point(lo, la)):
            lo2, la2, _ = GEOD.fwd(lon, lat, az + 180, 40)
            if not land.contains(shapely.Point(lo2, la2)):
                return az
    return None


def _drone_view(chart: Path, view: str, rng) -> dict:
    ch = rph.load_chart(chart)
    lines = list(ch["coalne"]) + [g for g, _a in ch["slcons"] if g.geom_type.endswith("LineString")]
    lens = np.array([g.length for g in lines])
    p = lens / lens.sum()
    while True:
        g = lines[rng.choice(len(lines), p=p)]
        pt = g.interpolate(rng.uniform(0, g.length))
        lon0, lat0 = pt.x, pt.y
        agl = float(rng.uniform(60, 150))
        pitch = {"nadir": float(rng.uniform(-3, 3)), "obl60": 30.0 + float(rng.uniform(-2, 2)),
                 "obl45": 45.0 + float(rng.uniform(-2, 2))}[view]
        roll = float(rng.uniform(-2, 2))
        if view == "nadir":
            yaw = float(rng.uniform(0, 360))
            back = 0.0
        else:
            lw = _landward(chart, lon0, lat0)
            if lw is None:
                continue
            yaw = float((lw + rng.uniform(-50, 50)) % 360)
            back = agl * math.tan(math.radians(pitch))
        lon, lat, _ = GEOD.fwd(lon0, lat0, yaw + 180, back)
        lon, lat, _ = GEOD.fwd(lon, lat, rng.uniform(0, 360), rng.uniform(0, 0.2 * agl))
        m = _footprint_metrics(chart, lat, lon, agl, yaw, pitch, roll)
        if m is None or not (0.12 < m["land_share"] < 0.85) or m["shore_len"] < 40:
            continue
        shape = ("piers" if m["pier_len"] > 60 else "straight" if m["straight"] < 0.06
                 else "curved" if m["straight"] > 0.3 else "gentle")
        return dict(lat=float(lat), lon=float(lon), agl=agl, yaw=yaw, pitch=pitch, roll=roll, shape=shape, **m)


def drone_scenes(n: int, seed: int) -> list[dict]:
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        name, appearance, cam = DRONE_APPS[i % len(DRONE_APPS)]
        view = VIEWS[i % len(VIEWS)]
        chart = CHARTS[i % 2]
        v = _drone_view(chart, view, rng)
        err = rng.uniform(0.5, 3.0, 3) * rng.choice([-1, 1], 3)
        cfg = dict(chart=str(chart), lat=v["lat"], lon=v["lon"], agl=v["agl"], yaw=v["yaw"], pitch=v["pitch"],
                   roll=v["roll"], seed=seed * 1000 + i, appearance=appearance, camera=dict(cam))
        out.append(dict(kind="drone", index=i, name=f"drone{i:03d}_{name}_{view}_{chart.stem}", set=name, view=view,
                        shape=v["shape"], chart=str(chart), cfg=cfg,
                        reported=dict(yaw=float((v["yaw"] + err[0]) % 360), pitch=float(v["pitch"] + err[1]),
                                      roll=float(v["roll"] + err[2]))))
    return out


# --------------------------------------------------------------------------- one scene: render, run

def _run(cmd: list[str], out: Path) -> tuple[dict | None, int, str, float]:
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    dt = time.perf_counter() - t0
    j = json.loads(out.read_text()) if out.exists() else None
    return j, p.returncode, p.stderr[-400:], dt


def run_scene(sc: dict, folder: str) -> dict:
    folder_p = Path(folder)
    img = folder_p / f"{sc['name']}.jpg"
    out = folder_p / f"{sc['name']}.shoreviz.json"
    (folder_p / f"{sc['name']}.cfg.json").write_text(json.dumps(sc["cfg"], indent=1))
    row = {k: sc[k] for k in ("kind", "index", "name", "set", "chart") if k in sc}
    row["chart"] = Path(sc["chart"]).stem
    t0 = time.perf_counter()
    rep = sc["reported"]
    try:
        if sc["kind"] == "ship":
            image, truth = rp.render_scene(sc["cfg"])
            rp.write_jpeg(img, image, truth["jpeg"])
            cmd = ["shoreviz", "locate", str(img), "--chart", sc["chart"], "--height", f"{truth['hcam']:.3f}",
                   "--shore-height", "0", *MIRROR, "--no-recording", "-q", "--lat", f"{rep['lat']:.9f}",
                   "--lon", f"{rep['lon']:.9f}", "--heading", f"{rep['heading']:.4f}", "--solve", sc["solve"],
                   "--json", str(out)]
        else:
            image, truth = rph.render_scene(sc["cfg"])
            rph.write_jpeg(img, image, truth["jpeg"])
            camf = folder_p / f"{sc['name']}.camera.json"
            rph.write_camera(camf, sc["cfg"].get("camera"))
            cmd = ["shoreviz", "correct", str(img), "--chart", sc["chart"],
                   "--shore-height", repr(truth["shore_height"]), "--camera", str(camf),
                   "--lat", repr(truth["lat"]), "--lon", repr(truth["lon"]),
                   "--alt", repr(truth["alt"]), "--yaw", repr(rep["yaw"]), "--pitch", repr(rep["pitch"]),
                   "--roll", repr(rep["roll"]), "--no-recording", "-q", "--json", str(out)]
    except ValueError as exc:  # the renderer refuses the scene (ship on land, horizon in view)
        row.update(status="not rendered", rc=None, error=str(exc))
        return row
    row["render_s"] = time.perf_counter() - t0
    row["cmd"] = " ".join(cmd)
    j, rc, stderr, dt = _run(cmd, out)
    row.update(rc=rc, time_s=dt, status=(j or {}).get("status", "no json"))
    if j is None:
        row["stderr"] = stderr
        return row
    row["warnings"] = list(dict.fromkeys(w["code"] for w in j.get("warnings", [])))
    c = j.get("corrected")
    if sc["kind"] == "ship":
        row.update(solve=sc["solve"], dist_land_m=sc["dist_land_m"], hcam=truth["hcam"],
                   herr_in=wrap(rep["heading"] - truth["heading"]), perr_in_m=rep["perr_m"],
                   std=(j.get("std") or {}).get("heading_deg"), edge_contrast=j.get("edge_contrast"))
        if c:
            row["herr"] = wrap(c["heading_deg"] - truth["heading"])
            row["perr_m"] = float(GEOD.inv(truth["lon"], truth["lat"], c["lon"], c["lat"])[2])
    else:
        row.update(view=sc["view"], shape=sc["shape"], agl=truth["agl"],
                   err_in=[wrap(rep["yaw"] - truth["yaw"]), rep["pitch"] - truth["pitch"], rep["roll"] - truth["roll"]])
        std = j.get("std_deg")
        row["std"] = [std[k] for k in ("yaw_deg", "pitch_deg", "roll_deg")] if std else None
        row["match_share"] = (j.get("trust") or {}).get("match_share")
        if c:
            row["err"] = [wrap(c["yaw_deg"] - truth["yaw"]), c["pitch_deg"] - truth["pitch"],
                          c["roll_deg"] - truth["roll"]]
    return row


# --------------------------------------------------------------------------- report

def _f(x, fmt="%+.3f"):
    return fmt % x if isinstance(x, (int, float)) else "-"


def print_row(r: dict) -> None:
    head = f"{r['name']:<44} {str(r['status']) + '/' + str(r.get('rc')):<16}"
    if r["kind"] == "ship":
        pos = f" pos {_f(r.get('perr_m'), '%.1f')} m" if r.get("solve", "heading") != "heading" else ""
        body = (f"herr {_f(r.get('herr'))}{pos} std {_f(r.get('std'), '%.3f')} (start {_f(r.get('herr_in'), '%+.2f')}"
                f", {_f(r.get('dist_land_m'), '%.0f')} m off land, h {_f(r.get('hcam'), '%.1f')})")
    else:
        e, s = r.get("err"), r.get("std")
        body = (f"err {' '.join(_f(x) for x in e) if e else '-'} std {' '.join(_f(x, '%.3f') for x in s) if s else '-'}"
                f" ({r.get('shape', '-')}, share {_f(r.get('match_share'), '%.2f')})")
    print(f"{head} {body} [{','.join(r.get('warnings') or [])}]{' ' + r['error'] if r.get('error') else ''}",
          flush=True)


def ship_class(r: dict) -> str:
    if r["status"] != "ok":
        return str(r["status"])
    e = abs(r["herr"])
    return "ok<=0.1" if e <= 0.1 else "ok0.1-0.2" if e <= 0.2 else "ok>0.2 (wrong)"


def drone_class(r: dict) -> str:
    if r["status"] != "ok":
        return str(r["status"])
    m = max(abs(x) for x in r["err"])
    return "ok<=0.05" if m <= 0.05 else "ok0.05-0.1" if m <= 0.1 else "ok>0.1 (wrong)"


def print_counts(rows: list[dict]) -> None:
    ship = [r for r in rows if r["kind"] == "ship"]
    drone = [r for r in rows if r["kind"] == "drone"]
    if ship:
        c = collections.Counter(ship_class(r) for r in ship)
        print(f"ship ({len(ship)}): ok within 0.1 deg {c['ok<=0.1']}, ok 0.1-0.2 {c['ok0.1-0.2']}, "
              f"ok beyond 0.2 (wrong) {c['ok>0.2 (wrong)']}; not ok: "
              + ", ".join(f"{k} {v}" for k, v in sorted(c.items()) if not k.startswith("ok")))
        per = collections.defaultdict(collections.Counter)
        for r in ship:
            per[r["set"]][ship_class(r)] += 1
        print("ship per set, ok within 0.1 / scenes: "
              + ", ".join(f"{s} {per[s]['ok<=0.1']}/{sum(per[s].values())}" for s in [x[0] for x in SHIP_SETS]
                          if s in per))
    if drone:
        c = collections.Counter(drone_class(r) for r in drone)
        print(f"drone ({len(drone)}): ok every angle within 0.05 deg {c['ok<=0.05']}, ok beyond 0.05 "
              f"{c['ok0.05-0.1'] + c['ok>0.1 (wrong)']}, of them beyond 0.1 (wrong) {c['ok>0.1 (wrong)']}; not ok: "
              + ", ".join(f"{k} {v}" for k, v in sorted(c.items()) if not k.startswith("ok")))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=8, help="scenes per kind (ship, drone)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--ship", action="store_true", help="the ship scenes (shoreviz locate)")
    ap.add_argument("--drone", action="store_true", help="the drone scenes (shoreviz correct)")
    ap.add_argument("--jobs", type=int, default=1, help="scenes at once (a panorama takes ~5 GB to render)")
    ap.add_argument("--json", type=Path, help="write the rows to this file")
    ap.add_argument("--out", type=Path, help="keep the scenes in this folder (default: a temporary one)")
    a = ap.parse_args(argv)
    kinds = [k for k in ("ship", "drone") if getattr(a, k)] or ["ship", "drone"]
    scenes = []
    if "ship" in kinds:
        scenes += ship_scenes(a.n, a.seed)
    if "drone" in kinds:
        scenes += drone_scenes(a.n, a.seed)
    with tempfile.TemporaryDirectory(prefix="bench-independent-") as tmp:
        folder = a.out or Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        rows = []
        if a.jobs > 1:
            with ProcessPoolExecutor(a.jobs) as ex:
                for r in ex.map(run_scene, scenes, [str(folder)] * len(scenes)):
                    print_row(r)
                    rows.append(r)
        else:
            for sc in scenes:
                r = run_scene(sc, str(folder))
                print_row(r)
                rows.append(r)
    print_counts(rows)
    if a.json:
        a.json.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
